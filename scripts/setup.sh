#!/usr/bin/env bash
# Installs every Debian package difflock needs (Debian 12), then configures and builds.
# Idempotent: packages already present are not fetched again.
#   bash scripts/setup.sh            # Release build in build/
#   BUILD_DIR=... BUILD_TYPE=... bash scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev liblapack-dev libblas-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  zlib1g-dev unzip
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy python3-scipy python3-matplotlib
  python3-dev pybind11-dev python3-pytest python3-distributed python3-dask python3-pandas
  libmatio-dev
  clang-format
  chromium
  clang-14 libclang-rt-14-dev lld
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# SETUP_PACKAGES_ONLY=1: install the packages and stop (used by sanitize.sh, fuzz.sh).
[ "${SETUP_PACKAGES_ONLY:-0}" = 1 ] && exit 0

build_dir=${BUILD_DIR:-build}
build_type=${BUILD_TYPE:-Release}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" ${CMAKE_ARGS:-}
cmake --build "$build_dir" --parallel "$(nproc)"
