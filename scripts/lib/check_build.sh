# Sourced by scripts/sanitize.sh and scripts/fuzz.sh: one "check" build serves both.
# clang-14 with AddressSanitizer + UndefinedBehaviorSanitizer, the run-time invariants on,
# and libFuzzer coverage instrumentation in every library, so the same objects link the
# GoogleTest suite and the fuzz targets (one build instead of two: CI's 15-minute budget
# on 2 cores has room for only one build besides the Release one).
# -O1: the usual sanitizer optimization level (readable reports, tests still fast enough);
# -gline-tables-only: file:line in every report at a fraction of -g's compile time.
# lld: the sanitizer runtimes make every test executable a large link; lld does it in a
# fraction of GNU ld's time.

check_build_dir=${BUILD_DIR:-build-check}

check_build_configure() {
  cmake -S . -B "$check_build_dir" -G Ninja \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=lld -DCMAKE_SHARED_LINKER_FLAGS=-fuse-ld=lld \
    -DDIFFLOCK_SANITIZE=address,undefined \
    -DDIFFLOCK_CHECK_INVARIANTS=ON \
    -DDIFFLOCK_BUILD_FUZZERS=ON \
    -DDIFFLOCK_BUILD_TESTS=ON \
    -DDIFFLOCK_BUILD_BENCH=OFF \
    ${CMAKE_ARGS:-} >/dev/null
}

# halt_on_error + abort_on_error: the first report ends the process with a failure status.
# detect_leaks=1: LeakSanitizer at exit. UBSan prints a stack trace.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
