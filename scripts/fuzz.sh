#!/usr/bin/env bash
# Builds the libFuzzer targets in the check build (build-check/: clang-14, ASan+UBSan,
# invariants on; scripts/lib/check_build.sh, shared with scripts/sanitize.sh) and runs each
# for SECONDS (default 20) on its committed corpus fuzz/corpus/<target>/.
#   bash scripts/fuzz.sh            # 20 s per target (CI)
#   bash scripts/fuzz.sh 300        # 5 min per target
#   TARGETS="fuzz_mu_map" bash scripts/fuzz.sh 60
# New interesting inputs go to build-check/corpus-new/<target>/ (not the committed corpus);
# a crash leaves build-check/artifacts/<target>/crash-* and fails the script. To keep an
# input as a regression case, copy it into fuzz/corpus/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-20}
source scripts/lib/check_build.sh
build_dir=$check_build_dir
jobs=${JOBS:-$(nproc)}

if [ "${SKIP_SETUP:-0}" != 1 ]; then
  SETUP_PACKAGES_ONLY=1 bash scripts/setup.sh
fi
check_build_configure

all_targets=(fuzz_config fuzz_mu_map fuzz_ecu_tick fuzz_grid fuzz_calibration)
known=$(ninja -C "$build_dir" -t targets all)
targets=()
for t in ${TARGETS:-${all_targets[@]}}; do
  # A target exists only once its module is in the tree (fuzz/CMakeLists.txt).
  if grep -q "^$t: phony" <<<"$known"; then targets+=("$t"); fi
done
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no fuzz targets configured" >&2; exit 1; }
cmake --build "$build_dir" --parallel "$jobs" --target "${targets[@]}"

# One fuzzer per core at a time (each libFuzzer process is single-threaded), so the stage
# takes about targets/cores x seconds; results are printed per target in the fixed order.
fuzz_one() {
  local t=$1
  local corpus=fuzz/corpus/$t new=$build_dir/corpus-new/$t art=$build_dir/artifacts/$t
  mkdir -p "$corpus" "$new" "$art"
  # -rss_limit_mb/-malloc_limit_mb: a loader that allocates gigabytes on a small input is
  # a finding too. -timeout: one input taking longer than 10 s is a finding.
  "$build_dir/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -max_len=8192 -print_final_stats=1 \
    -artifact_prefix="$art/" "$new" "$corpus" 2>"$build_dir/$t.log"
}
status=0
pids=()
for i in "${!targets[@]}"; do
  t=${targets[$i]}
  echo "fuzz: $t for ${seconds}s"
  fuzz_one "$t" &
  pids[$i]=$!
  # Wait for the oldest running fuzzer once `jobs` are in flight.
  if [ $((i + 1 - jobs)) -ge 0 ]; then wait "${pids[$((i + 1 - jobs))]}" && rc=0 || rc=$?; rcs[$((i + 1 - jobs))]=$rc; fi
done
for i in "${!targets[@]}"; do
  if [ -z "${rcs[$i]+set}" ]; then wait "${pids[$i]}" && rc=0 || rc=$?; rcs[$i]=$rc; fi
done
for i in "${!targets[@]}"; do
  t=${targets[$i]}
  if [ "${rcs[$i]}" != 0 ]; then
    echo "fuzz: $t FOUND A PROBLEM (see $build_dir/$t.log, $build_dir/artifacts/$t/)" >&2
    tail -40 "$build_dir/$t.log" >&2
    status=1
  else
    grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$build_dir/$t.log" | sed "s/^/fuzz: $t /"
  fi
done
exit $status
