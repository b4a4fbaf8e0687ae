#!/usr/bin/env bash
# Runs the libFuzzer targets of a fuzz build for a bounded time each:
#   scripts/fuzz.sh <build dir> [seconds per target, default 20] [target ...]
# The build dir is configured with CC=clang CXX=clang++ -DGRASPABILITY_BUILD_FUZZERS=ON
# (scripts/test.sh makes one). Each target starts from its seeds in
# fuzz/corpus/<target>/ (read only) and collects new inputs in a temporary
# directory; a crash, leak, timeout or out-of-memory fails the run, and the
# reproducer is copied to <build dir>/fuzz-artifacts/ for fuzz/regressions/.
# fuzz/regressions/KNOWN_OPEN may give extra libFuzzer flags for a target
# whose finding is reported but not fixed yet (see that file).
# The runs are seeded (GRASPABILITY_FUZZ_SEED, default 1) so that a smoke run
# that passed here explores the same inputs in CI; set another seed (or 0 for
# libFuzzer's random one) to explore further.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ $# -lt 1 ]; then
  echo "usage: $0 <build dir> [seconds per target] [target ...]" >&2
  exit 2
fi
build="$(cd "$1" && pwd)"
seconds="${2:-20}"
seed="${GRASPABILITY_FUZZ_SEED:-1}"
shift $(( $# >= 2 ? 2 : 1 ))
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_hand_yaml fuzz_bank_load fuzz_pcd fuzz_depth_npy fuzz_depth_png)
fi
artifacts="$build/fuzz-artifacts"
mkdir -p "$artifacts"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failed=()
skipped=()
for t in "${targets[@]}"; do
  bin="$build/fuzz/$t"
  if [ ! -x "$bin" ]; then
    echo "fuzz: $bin is missing (configure with -DGRASPABILITY_BUILD_FUZZERS=ON and build)" >&2
    exit 2
  fi
  extra=()
  env_extra=()
  skip=0
  if [ -f "$here/fuzz/regressions/KNOWN_OPEN" ]; then
    while read -r target _file flags; do
      [ "$target" = "$t" ] || continue
      flags="${flags%%#*}"
      for flag in $flags; do
        case "$flag" in
          skip-smoke) skip=1 ;;
          *_OPTIONS=*) env_extra+=("$flag") ;;
          *) extra+=("$flag") ;;
        esac
      done
    done < <(grep -v '^[[:space:]]*\(#\|$\)' "$here/fuzz/regressions/KNOWN_OPEN")
  fi
  if [ "$skip" -eq 1 ] && [ "${GRASPABILITY_FUZZ_KNOWN_OPEN:-}" != "run" ]; then
    echo "fuzz: $t SKIPPED: open findings in fuzz/regressions/KNOWN_OPEN crash it within seconds" \
         "(GRASPABILITY_FUZZ_KNOWN_OPEN=run runs it anyway)"
    skipped+=("$t")
    continue
  fi
  mkdir -p "$work/$t"
  log="$work/$t.log"
  echo "fuzz: $t for ${seconds}s, seed $seed ${env_extra[*]:-} ${extra[*]:-}"
  set +e
  (cd "$work" && env "${env_extra[@]}" "$bin" -seed="$seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -malloc_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/$t-" \
      "${extra[@]}" "$work/$t" "$here/fuzz/corpus/$t") >"$log" 2>&1
  rc=$?
  set -e
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  cov="$(grep -o 'cov: [0-9]*' "$log" | tail -1)"
  if [ $rc -ne 0 ]; then
    echo "fuzz: $t FAILED (exit $rc) after ${runs:-?} executions; last lines:"
    grep -v '^#[0-9]' "$log" | tail -40
    ls -1 "$artifacts" | sed -n "s|^\($t-.*\)|fuzz: reproducer $artifacts/\1|p"
    failed+=("$t")
  else
    echo "fuzz: $t ok: ${runs:-?} executions in ${seconds}s, ${cov:-cov: ?} edges"
  fi
done
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: failed: ${failed[*]}"
  exit 1
fi
if [ ${#skipped[@]} -ne 0 ]; then
  echo "fuzz: skipped (known open findings): ${skipped[*]}"
fi
echo "fuzz: $(( ${#targets[@]} - ${#skipped[@]} )) passed, 0 failed"
