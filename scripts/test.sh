#!/usr/bin/env bash
# Quick start 2: install what is missing, build everything and run the whole
# test suite. `.ci/run` calls this script. Stages:
#   1. Release build (GCC) and every test with CTest;
#   2. `cmake --install` to a temporary prefix, then tests/consumer builds
#      against the installed package (find_package(graspability)) and runs a
#      detection, and the installed Python module (if built) runs one too;
#   3. a clang build with AddressSanitizer + UndefinedBehaviorSanitizer (and
#      libFuzzer instrumentation) running every test again, plus the replay of
#      the fuzz seeds and regressions;
#   4. a bounded fuzz run of each libFuzzer target (scripts/fuzz.sh).
# By default (this is what `.ci/run` runs) all four stages; `--quick` runs
# stages 1 and 2 only (no clang build, no fuzzing). `--full` is accepted as a
# synonym of the default. GRASPABILITY_FUZZ_SECONDS sets the time per fuzz
# target (default 20). On 2 cores the whole run takes 25-60 minutes (stage 3,
# the sanitizer build and tests, about 60 % of it; stage 4 about 2; see
# fuzz/README.md).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
quick=0
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    --full) quick=0 ;;
    *) echo "usage: $0 [--quick|--full]" >&2; exit 2 ;;
  esac
done
jobs="$(nproc)"
stage() { echo; echo "=== test.sh: $* ($(date +%T))"; }

bash scripts/install-deps.sh

stage "0/4 layout (clang-format, file and function lengths)"
/usr/bin/python3 scripts/check_layout.py

stage "1/4 Release build and tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGRASPABILITY_BUILD_TESTS=ON >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 600

stage "2/4 install and consumer project"
prefix="$(mktemp -d)"
trap 'rm -rf "$prefix"' EXIT
cmake --install build --prefix "$prefix" >/dev/null
test -f "$prefix/share/doc/graspability/LICENSE" || { echo "test.sh: LICENSE not installed" >&2; exit 1; }
# tests/consumer/core: LANGUAGES CXX, the core only (PointXYZI with PCL_NO_PRECOMPILE);
# tests/consumer/io: COMPONENTS io, a PassThrough -> setIndices pipeline on box.pcd.
for consumer in core io; do
  cmake -S tests/consumer/$consumer -B build/consumer-$consumer -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
  cmake --build build/consumer-$consumer -j"$jobs"
done
build/consumer-core/graspability_consumer_core
build/consumer-io/graspability_consumer clouds/box.pcd
"$prefix/bin/graspability" --help >/dev/null
# Image outputs through the installed image-codecs plugin (opened on first use).
"$prefix/bin/graspability" -q detect clouds/box.pcd --resolution-mm 4 --max-levels 3 --top 1 \
  --image "$prefix/overlay.png" >/dev/null
test -s "$prefix/overlay.png" || { echo "test.sh: the installed CLI wrote no overlay" >&2; exit 1; }
# The Python module, when the build made one: imported from the prefix, a tiny detection.
python="$(sed -n 's/^Python3_EXECUTABLE:FILEPATH=//p' build/CMakeCache.txt)"
if [ -d build/python ] && [ -n "$python" ]; then
  PYTHONPATH="$prefix/lib/python3/dist-packages" "$python" - "$prefix" <<'PY'
import sys
import graspability as gr
assert gr.__file__.startswith(sys.argv[1]), gr.__file__
points = gr.load_pcd("clouds/box.pcd")
result = gr.detect(points, gr.Hand.from_file(sys.argv[1] + "/share/graspability/hands/parallel.yaml"), top=1)
assert len(result) == 1 and result.positions.shape == (1, 3), result
print("test.sh: installed Python module", gr.__file__, "->", result[0])
PY
fi

if [ "$quick" -eq 1 ]; then
  echo "test.sh: sanitizer and fuzz stages skipped (--quick; run scripts/test.sh for all four)"
  exit 0
fi

stage "3/4 AddressSanitizer + UndefinedBehaviorSanitizer build and tests (clang)"
# -O1 -g: usable stack traces at a moderate slowdown; assertions stay on.
CC=clang CXX=clang++ cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DGRASPABILITY_BUILD_TESTS=ON -DGRASPABILITY_BUILD_FUZZERS=ON >/dev/null
cmake --build build-sanitize -j"$jobs"
# The wire bins of bin-picking-robot (depth6, depth10: four full searches at
# 1 mm cells, 2-3 minutes each here) repeat depth.png's code path under the
# sanitizers; stage 1 runs them all.
ctest --test-dir build-sanitize --output-on-failure -j"$jobs" --timeout 900 \
  -E 'Issue14/WireBins\.ValidGraspsOnThePeersOwnScenes/depth(6|10)_'

stage "4/4 fuzz smoke"
bash scripts/fuzz.sh build-sanitize "${GRASPABILITY_FUZZ_SECONDS:-20}"
stage "done"
