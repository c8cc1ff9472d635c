#!/usr/bin/env bash
# Soak run (issue 7 item 6): >= 2000 seeded random gravel roads and tunings per controller
# through the sim single-run API, on all cores. Prints the failure rate per controller and
# writes BUILD_DIR/soak_report.json. Uses the Release build in build/ (configured if absent).
#   bash scripts/soak.sh                       # 2000 runs per controller
#   DIFFLOCK_SOAK_RUNS=200 bash scripts/soak.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
[ -f "$build_dir/CMakeCache.txt" ] || cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" --parallel "$(nproc)" --target test_soak
export DIFFLOCK_SOAK_RUNS=${DIFFLOCK_SOAK_RUNS:-2000}
export DIFFLOCK_SOAK_JOBS=${DIFFLOCK_SOAK_JOBS:-$(nproc)}
"$build_dir/tests/soak/test_soak" --gtest_brief=0
cat "$build_dir/soak_report.json"
