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

# The Python package (DIFFLOCK_BUILD_PYTHON): Debian's python3 imports difflock from the
# build tree through a .pth file in the user's site-packages (`python3 -m site --user-site`),
# so `import difflock` works from any directory. Rewritten on every run (it always points at
# this build); a file of that name that difflock did not write is left alone.
# SETUP_PYTHON_PTH=0 skips it; `cmake --install` installs the package instead.
py_build="$(cd "$build_dir" && pwd)/python"
if [ "${SETUP_PYTHON_PTH:-1}" = 1 ] && compgen -G "$py_build/difflock/_core*.so" >/dev/null; then
  site=$(/usr/bin/python3 -m site --user-site)
  pth="$site/difflock-build.pth"
  marker="# written by difflock scripts/setup.sh: the build tree's Python package"
  if [ ! -e "$pth" ] || [ "$(head -n1 "$pth")" = "$marker" ]; then
    mkdir -p "$site"
    printf '%s\n%s\n' "$marker" "$py_build" >"$pth.tmp.$$"
    mv "$pth.tmp.$$" "$pth"
    echo "setup: /usr/bin/python3 imports difflock from $py_build (via $pth)"
  else
    echo "setup: $pth was not written by difflock; left as it is (import difflock needs" \
      "PYTHONPATH=$py_build)" >&2
  fi
fi
