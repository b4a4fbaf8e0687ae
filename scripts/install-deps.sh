#!/usr/bin/env bash
# Installs the Debian 12 packages graspability needs to build and test.
# Idempotent: packages already present are skipped by apt. Run as root.
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config git
  libpcl-dev libeigen3-dev libopencv-dev libfftw3-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libblis-serial-dev
  libgtest-dev libgmock-dev libbenchmark-dev libvalijson-dev
  clang clang-format libclang-rt-14-dev llvm
  pybind11-dev python3-dev python3-numpy python3-pytest
)
# clang + libclang-rt-14-dev: the sanitizer/libFuzzer build of scripts/test.sh;
# llvm: llvm-symbolizer, for symbolized sanitizer reports; clang-format: the layout
# check of scripts/check_layout.py.
# pybind11-dev python3-dev python3-numpy: the Python module (python/), built for
# /usr/bin/python3; python3-pytest runs its tests (tests/python).
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
