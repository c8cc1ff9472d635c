#!/usr/bin/env bash
# Builds the whole test suite with AddressSanitizer + UndefinedBehaviorSanitizer (GCC) and
# run-time invariant checks on, then runs it with CTest. Any sanitizer report stops the
# offending test with a non-zero status, so the script fails.
#   bash scripts/sanitize.sh                 # build-asan/, all tests
#   BUILD_DIR=... CTEST_ARGS="-R plant" bash scripts/sanitize.sh
# Allocation-counting tests keep working: under ASan the counter uses the sanitizer's
# allocation hooks instead of replacing malloc (tests/support/alloc_counter.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=${BUILD_DIR:-build-asan}
jobs=${JOBS:-$(nproc)}

# Packages (compilers, libraries) are the same as for the normal build.
if [ "${SKIP_SETUP:-0}" != 1 ]; then
  SETUP_PACKAGES_ONLY=1 bash scripts/setup.sh
fi

cmake -S . -B "$build_dir" -G Ninja \
  -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DDIFFLOCK_SANITIZE=address,undefined \
  -DDIFFLOCK_CHECK_INVARIANTS=ON \
  -DDIFFLOCK_BUILD_BENCH=OFF \
  ${CMAKE_ARGS:-}
cmake --build "$build_dir" --parallel "$jobs"

# halt_on_error + abort_on_error: the first report ends the test process (CTest sees a
# failure). detect_leaks=1: LeakSanitizer runs at exit. UBSan prints a stack trace.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
# The soak (label soak) is a Release-speed workload; it is not rerun under the sanitizers.
ctest --test-dir "$build_dir" --output-on-failure --parallel "$jobs" -LE soak ${CTEST_ARGS:-}
