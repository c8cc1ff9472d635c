#!/usr/bin/env bash
# Installs what the tests need, builds, and runs the whole test suite with CTest.
#   bash scripts/test.sh                     # what CI runs (.ci/run)
#   CTEST_ARGS="-R Plant" bash scripts/test.sh
# The seeded soak (label soak, ~1 min on 2 cores) is scripts/soak.sh. The sanitizer suite
# and the fuzzers (scripts/sanitize.sh, scripts/fuzz.sh) are a second build, which CI runs
# after this one (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${CI:-}" = true ]; then
  # CI builds from a clean clone: benchmarks are not tests, so CI skips compiling them.
  export CMAKE_ARGS="${CMAKE_ARGS:-} -DDIFFLOCK_BUILD_BENCH=OFF"
fi
bash scripts/setup.sh
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure --parallel "$(nproc)" \
  --label-exclude soak ${CTEST_ARGS:-}
