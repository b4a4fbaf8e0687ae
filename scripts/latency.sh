#!/usr/bin/env bash
# End-to-end latency of `graspability detect` (load -> JSON on stdout), the
# command users run, side by side in one run:
#   scripts/latency.sh [path/to/graspability] [repeats, default 5]
# For every input (clouds/bin_01.pcd, clouds/box.pcd and the PhoXi bins of
# ../shared/data when present) and every configuration below, the binary is
# run `repeats` times in turn (configurations interleaved, so machine load
# hits them alike) and the median wall time and the median `-v` stage times
# of the grid search and of the refinement are printed as a Markdown table,
# with the CPU and thread count.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-$here/build/graspability}"
repeats="${2:-5}"
if [ ! -x "$bin" ]; then
  echo "latency.sh: $bin is not an executable (build first: cmake --build build)" >&2
  exit 2
fi
phoxi="$here/../shared/data/gqcnn/examples/clutter/phoxi/dex-net_4.0"
intr="$here/../shared/data/gqcnn/calib/phoxi.intr"

inputs=("$here/clouds/bin_01.pcd|" "$here/clouds/box.pcd|")
for f in depth_0.npy depth_1.npy; do
  if [ -f "$phoxi/$f" ]; then inputs+=("$phoxi/$f|--intrinsics $intr"); fi
done
configs=(
  "default (10 mm/10 deg grid + refine to 1 mm/1 deg)|"
  "default, FFT engine (--method exact-fft)|--method exact-fft"
  "grid 10 mm/10 deg, no refine|--no-refine"
  "exhaustive 5 mm/5 deg, no refine (the paper's grid; default before)|--no-refine --width-step-mm 5 --angle-step-deg 5"
  "exhaustive 5 mm/5 deg, no refine, FFT engine|--method exact-fft --no-refine --width-step-mm 5 --angle-step-deg 5"
)

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
median() { sort -g | awk '{a[NR]=$1} END {if (NR == 0) print "-"; else if (NR % 2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }

cpu="$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)"
echo "CPU: ${cpu:-unknown}, $(nproc) threads; $repeats runs each, medians; $(date -u +%F)"
echo
echo "| input | configuration | wall ms | search ms | refine ms | grasps |"
echo "|---|---|---:|---:|---:|---:|"
for input in "${inputs[@]}"; do
  file="${input%%|*}"
  input_args="${input#*|}"
  for r in $(seq "$repeats"); do
    for c in "${!configs[@]}"; do
      args="${configs[$c]#*|}"
      # shellcheck disable=SC2086
      start=$(date +%s%N)
      "$bin" detect "$file" $input_args $args --json - -v >"$tmp/out.json" 2>"$tmp/err.txt"
      end=$(date +%s%N)
      echo $(( (end - start) / 1000000 )) >>"$tmp/$c.wall"
      sed -n 's/^  evaluate: //p' "$tmp/err.txt" | awk '{print $1 * 1000}' >>"$tmp/$c.search"
      (sed -n 's/^  refine: //p' "$tmp/err.txt" | awk '{print $1 * 1000}'; true) >>"$tmp/$c.refine"
      sed -n 's/^ *"grasp_count": *\([0-9]*\).*/\1/p' "$tmp/out.json" | head -1 >"$tmp/$c.grasps"
    done
  done
  for c in "${!configs[@]}"; do
    name="${configs[$c]%%|*}"
    refine_ms="$(median <"$tmp/$c.refine")"
    printf '| %s | %s | %s | %.0f | %s | %s |\n' "$(basename "$file")" "$name" \
      "$(median <"$tmp/$c.wall")" "$(median <"$tmp/$c.search")" \
      "$( [ "$refine_ms" = "-" ] && echo "-" || printf '%.0f' "$refine_ms")" "$(cat "$tmp/$c.grasps")"
    rm -f "$tmp/$c".*
  done
done
