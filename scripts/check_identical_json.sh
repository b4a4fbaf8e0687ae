#!/usr/bin/env bash
# Shows that `graspability detect` prints byte-identical JSON with two builds
# (e.g. before and after a refactor) on clouds/*.pcd and on a PhoXi capture of
# ../shared/data, for every method: exact, eigen-grid, eigen-linear, eigen-fit
# and eigen-fit --refine; then with the default flags (and once with
# --approach auto, the support plane's RANSAC) on every PhoXi capture there.
# Coarse steps (--width-step-mm 10 --angle-step-deg 10) keep it to minutes.
#
# usage: scripts/check_identical_json.sh [--ref-bin BIN | --ref-rev REV] [--new-bin BIN]
#   --ref-bin BIN  reference binary (e.g. a build of main)
#   --ref-rev REV  build git revision REV (Release, CLI only) in a temporary folder
#   --new-bin BIN  binary under test (default: build/graspability)
# Exit status: 0 if every output (JSON and exit code) is identical, 1 otherwise.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
ref_bin="" ref_rev="" new_bin="build/graspability"
while [ $# -gt 0 ]; do
  case "$1" in
    --ref-bin) ref_bin="$2"; shift 2 ;;
    --ref-rev) ref_rev="$2"; shift 2 ;;
    --new-bin) new_bin="$2"; shift 2 ;;
    *) sed -n '2,14p' "$0" >&2; exit 2 ;;
  esac
done
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

if [ -n "$ref_rev" ]; then
  echo "building $ref_rev in $work/ref-src (CLI only)" >&2
  mkdir -p "$work/ref-src"
  git archive "$ref_rev" | tar -x -C "$work/ref-src"
  launcher=()
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  cmake -S "$work/ref-src" -B "$work/ref-build" -DCMAKE_BUILD_TYPE=Release \
    -DGRASPABILITY_BUILD_TESTS=OFF -DBUILD_SHARED_LIBS=OFF "${launcher[@]}" >/dev/null
  cmake --build "$work/ref-build" -j2 --target graspability_cli >/dev/null
  ref_bin="$work/ref-build/graspability"
fi
if [ -z "$ref_bin" ]; then echo "give --ref-bin BIN or --ref-rev REV" >&2; exit 2; fi
for b in "$ref_bin" "$new_bin"; do
  if [ ! -x "$b" ]; then echo "not an executable: $b" >&2; exit 2; fi
done

coarse=(--width-step-mm 10 --angle-step-deg 10)
methods=("exact" "eigen-grid" "eigen-linear" "eigen-fit" "eigen-fit --refine")
inputs=()
for f in clouds/*.pcd; do inputs+=("$f|"); done
phoxi=../shared/data/gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_0.npy
if [ -f "$phoxi" ]; then
  inputs+=("$phoxi|--intrinsics ../shared/data/gqcnn/calib/phoxi.intr --unknown free")
else
  echo "note: $phoxi not found (no ../shared): the PhoXi case is skipped" >&2
fi

same=0 differ=0 n=0
for entry in "${inputs[@]}"; do
  input="${entry%%|*}"
  read -r -a extra <<< "${entry#*|}"
  for m in "${methods[@]}"; do
    read -r -a mflags <<< "--method $m"
    n=$((n + 1))
    args=(detect "$input" "${mflags[@]}" "${coarse[@]}" "${extra[@]}" --json - -q)
    set +e
    "$ref_bin" "${args[@]}" >"$work/ref.json" 2>"$work/ref.err"; ref_rc=$?
    "$new_bin" "${args[@]}" >"$work/new.json" 2>"$work/new.err"; new_rc=$?
    set -e
    grasps=$(grep -c '"rank"' "$work/new.json" || true)
    if [ "$ref_rc" -eq "$new_rc" ] && cmp -s "$work/ref.json" "$work/new.json"; then
      same=$((same + 1))
      printf 'same    %-60s exit %d, %6d bytes, %2d grasps\n' "$input --method $m" "$new_rc" \
        "$(wc -c <"$work/new.json")" "$grasps"
    else
      differ=$((differ + 1))
      printf 'DIFFER  %-60s exit %d vs %d\n' "$input --method $m" "$ref_rc" "$new_rc"
      diff <(head -c 4000 "$work/ref.json") <(head -c 4000 "$work/new.json") | head -20 || true
      head -5 "$work/ref.err" "$work/new.err" || true
    fi
  done
done
# The default flags (as a user runs detect) on every PhoXi capture, and the
# support-plane approach on two of them.
defaults=()
phoxi_dir=../shared/data/gqcnn/examples/clutter/phoxi
for f in "$phoxi_dir"/dex-net_4.0/depth_0.npy "$phoxi_dir"/dex-net_4.0/depth_1.npy \
  "$phoxi_dir"/fcgqcnn/depth_0.npy "$phoxi_dir"/fcgqcnn/depth_1.npy; do
  [ -f "$f" ] && defaults+=("$f|")
done
[ -f "$phoxi" ] && defaults+=("$phoxi|--approach auto") && defaults+=("clouds/bin_01.pcd|--approach auto")
for entry in "${defaults[@]}"; do
  input="${entry%%|*}"
  read -r -a extra <<< "${entry#*|}"
  case "$input" in *.npy) extra+=(--intrinsics ../shared/data/gqcnn/calib/phoxi.intr) ;; esac
  n=$((n + 1))
  args=(detect "$input" "${extra[@]}" --json - -q)
  set +e
  "$ref_bin" "${args[@]}" >"$work/ref.json" 2>"$work/ref.err"; ref_rc=$?
  "$new_bin" "${args[@]}" >"$work/new.json" 2>"$work/new.err"; new_rc=$?
  set -e
  if [ "$ref_rc" -eq "$new_rc" ] && cmp -s "$work/ref.json" "$work/new.json"; then
    same=$((same + 1))
    printf 'same    %-60s exit %d, %6d bytes\n' "$input ${extra[*]}" "$new_rc" "$(wc -c <"$work/new.json")"
  else
    differ=$((differ + 1))
    printf 'DIFFER  %-60s exit %d vs %d\n' "$input ${extra[*]}" "$ref_rc" "$new_rc"
    diff <(head -c 4000 "$work/ref.json") <(head -c 4000 "$work/new.json") | head -20 || true
  fi
done
echo "$same of $n identical, $differ different"
[ "$differ" -eq 0 ]
