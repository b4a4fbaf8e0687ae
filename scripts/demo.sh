#!/usr/bin/env bash
# Quick start 1: install what is missing, build, and detect grasps on the
# bundled synthetic bin capture with default flags (the bin is found from the
# scene; no empty-bin capture needed). Prints the top grasps, writes
# build/demo/grasps.json and build/demo/overlay.png.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGRASPABILITY_BUILD_TESTS=OFF >/dev/null
cmake --build build -j"$(nproc)" --target graspability_cli
mkdir -p build/demo
./build/graspability detect clouds/bin_01.pcd --top 5 \
  --json build/demo/grasps.json --image build/demo/overlay.png "$@"
echo "wrote build/demo/grasps.json and build/demo/overlay.png"
