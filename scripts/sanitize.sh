#!/usr/bin/env bash
# Builds the whole test suite with AddressSanitizer + UndefinedBehaviorSanitizer (clang-14)
# and the run-time invariant checks on, then runs it with CTest. Any sanitizer report stops
# the offending test with a non-zero status, so the script fails. The same build holds the
# fuzz targets (scripts/lib/check_build.sh); scripts/fuzz.sh reuses it.
#   bash scripts/sanitize.sh                 # build-check/, all tests (CI, .ci/run)
#   BUILD_DIR=... CTEST_ARGS="-R Plant" bash scripts/sanitize.sh
#   SANITIZE_TARGETS="test_plant fuzz_mu_map" bash scripts/sanitize.sh   # only these targets
# Allocation-counting tests keep working: under ASan the counter uses the sanitizer's
# allocation hooks instead of replacing malloc (tests/support/alloc_counter.cpp).
# Not rerun here: the soak (label soak: a Release-speed workload, scripts/soak.sh), the
# install test (label install: it builds an unsanitized consumer against these libraries),
# the Python report tests (label report: no C++ in them), the Python API tests (label python:
# a sanitized build has no Python module) and the whole 1 877-run study through
# the CLI (StudyCli.WholeStudy*: 4 minutes under ASan; the same code runs here in the smaller
# sweep, study-plan and CLI tests, and the whole study runs in the Release suite).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/check_build.sh

if [ "${SKIP_SETUP:-0}" != 1 ]; then
  SETUP_PACKAGES_ONLY=1 bash scripts/setup.sh
fi
jobs=${JOBS:-$(nproc)}
check_build_configure
exclude="StudyCli\.WholeStudy"
if [ -n "${SANITIZE_TARGETS:-}" ]; then
  # shellcheck disable=SC2086
  cmake --build "$check_build_dir" --parallel "$jobs" --target $SANITIZE_TARGETS
  exclude="$exclude|_NOT_BUILT"  # executables outside the list register a placeholder test
else
  cmake --build "$check_build_dir" --parallel "$jobs"
fi
ctest --test-dir "$check_build_dir" --output-on-failure --parallel "$jobs" \
  --label-exclude "soak|install|report|python" --exclude-regex "$exclude" ${CTEST_ARGS:-}
