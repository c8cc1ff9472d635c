#!/usr/bin/env bash
# The ECU core on a Cortex-M7, checked processor-in-the-loop (README "The ECU on a
# Cortex-M7"). Installs the cross toolchain and QEMU (Debian packages, idempotent), then:
#   1. records the ECU's inputs and outputs tick by tick from host closed loops (split-mu and
#      gravel x each controller; build/difflock_pil_record, which also writes each
#      calibration as C++ for the image);
#   2. cross-builds one image per calibration for QEMU's mps2-an500 (-mcpu=cortex-m7
#      -mfpu=fpv5-d16 -mfloat-abi=hard, no exceptions, no RTTI, no heap) and the same replay
#      program for the host, both with -ffp-contract=off;
#   3. provokes the no-heap guard: linking malloc, operator new or a throw must fail;
#   4. footprint: flash (.text + .rodata + .ARM.exidx + .data's initial values), RAM (.data +
#      .bss) and the tick's stack depth (stack painting on the target), against the budgets;
#   5. replays every recording on the host and under qemu-system-arm, and compares every
#      tick's outputs and diagnostics: target = host replay bit for bit (both built with
#      -ffp-contract=off and Eigen's scalar code); host replay vs the closed loop of the
#      Release build (Eigen's SSE2 kernels round differently): the same discrete decisions,
#      the doubles' largest difference reported;
#   6. prints the instructions per tick (QEMU -icount and SysTick, checked on a loop of known
#      length) and newlib's libm against glibc's over the arguments the core can see.
# Exits non-zero on any difference or budget breach.
#   bash scripts/embedded.sh                    # uses the Release build in build/
#   BUILD_DIR=... PIL_CONTROLLERS="lqr smc" bash scripts/embedded.sh
#   PIL_CONTROLLERS="mpc_act smc_exp alloc" bash scripts/embedded.sh   # issue 16's (not in
#                                               # the default set: CI's time)
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS

packages=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
          qemu-system-arm cmake ninja-build python3)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "embedded: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Budgets, chosen from the values measured when they were set (README), with about 30-40 %
# headroom so that a real growth fails and a small change does not.
FLASH_BUDGET=${FLASH_BUDGET:-114688}  # 112 KiB; measured 72 780..74 268 B (lqr, mpc, smc),
                                      # 72 972..72 980 (smc_exp), 84 348 (alloc), 101 908..
                                      # 101 916 (mpc_act: its condensed horizon matrices).
                                      # 96 KiB until est's observers for the force-rate model
                                      # (+6 kB in every image: the Calibration holds both
                                      # force models) put mpc_act at 101.9 kB; 44 260..45 684 B
                                      # before issue 16
RAM_BUDGET=${RAM_BUDGET:-147456}      # 144 KiB; measured 130 728 B, mostly the Ecu object: it
                                      # holds mpc_act's horizon storage and both force models'
                                      # estimator states whichever controller runs (114 104 B
                                      # before the estimator option, 23 840 B before issue 16)
STACK_BUDGET=${STACK_BUDGET:-4096}    # 4 KiB; measured per tick 1 472 B (lqr, mpc, smc),
                                      # 1 552 B (smc_exp, alloc), 3 064 B (mpc_act: its
                                      # horizon's free response lives on the stack)
ICOUNT_SHIFT=6                        # one instruction = 64 ns of virtual time

build=${BUILD_DIR:-build}
work=${EMBEDDED_DIR:-$build/embedded}
mkdir -p "$work"
work=$(cd "$work" && pwd)  # absolute: the image builds and QEMU run in other directories
read -r -a controllers <<<"${PIL_CONTROLLERS:-lqr mpc smc}"
scenarios=(split-mu gravel)
toolchain=$PWD/cmake/arm-none-eabi.cmake
failed=0
fail() { echo "embedded: FAIL: $*"; failed=1; }

# ---- 1. record --------------------------------------------------------------------------
[ -f "$build/build.ninja" ] ||
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-} >/dev/null
cmake --build "$build" --target difflock_pil_record | tail -1
cases=()
for s in "${scenarios[@]}"; do
  for c in "${controllers[@]}"; do
    name=${s}_$c
    mkdir -p "$work/cases/$name"
    "$build/difflock_pil_record" "$s" "$c" "$work/cases/$name"
    cases+=("$name")
  done
done
case_list=$(IFS=';'; echo "${cases[*]}")

# ---- 2. cross build and host replay build -----------------------------------------------
cmake -S embedded -B "$work/arm" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$toolchain" \
  -DDIFFLOCK_PIL_DIR="$work/cases" -DDIFFLOCK_PIL_CASES="$case_list" >/dev/null
cmake --build "$work/arm" | tail -1
cmake -S embedded -B "$work/host" -G Ninja -DDIFFLOCK_MAIN_BUILD="$(cd "$build" && pwd)" \
  -DDIFFLOCK_PIL_DIR="$work/cases" -DDIFFLOCK_PIL_CASES="$case_list" >/dev/null
cmake --build "$work/host" | tail -1
echo "embedded: builds finished at $((SECONDS - t0)) s"

# ---- 3. the no-heap guard, provoked -----------------------------------------------------
for probe in malloc operator_new cxa_allocate_exception; do
  log=$work/arm/heap_probe_$probe.log
  if cmake --build "$work/arm" --target "heap_probe_$probe" >"$log" 2>&1; then
    fail "an image that calls $probe linked (the no-heap guard is not working)"
  elif ! grep -q "undefined reference to \`difflock_no_heap_${probe}_was_linked'" "$log"; then
    fail "the $probe probe failed to link, but not through the guard (see $log)"
  else
    echo "embedded: no-heap guard: an image calling $probe does not link"
  fi
done
# And the images hold no allocator at all.
for name in "${cases[@]}"; do
  if arm-none-eabi-nm "$work/arm/ecu_$name.elf" |
     grep -E ' (malloc|_malloc_r|_sbrk|__cxa_allocate_exception|_Znwj|_Znaj|_ZnwjSt11align_val_t)$'; then
    fail "ecu_$name.elf contains an allocator"
  fi
done

# ---- 4. footprint -----------------------------------------------------------------------
printf 'embedded: %-16s %10s %10s\n' image "flash B" "RAM B"
for name in "${cases[@]}"; do
  read -r flash ram < <(arm-none-eabi-size -A "$work/arm/ecu_$name.elf" | awk '
    $1 == ".text" || $1 == ".rodata" || $1 == ".ARM.exidx" { flash += $2 }
    $1 == ".data" { flash += $2; ram += $2 }
    $1 == ".bss" { ram += $2 }
    END { print flash, ram }')
  printf 'embedded: %-16s %10d %10d\n' "$name" "$flash" "$ram"
  [ "$flash" -le "$FLASH_BUDGET" ] || fail "$name: flash $flash B > budget $FLASH_BUDGET B"
  [ "$ram" -le "$RAM_BUDGET" ] || fail "$name: RAM $ram B > budget $RAM_BUDGET B"
done

# ---- 5. replays and comparisons; 6. cost ------------------------------------------------
for name in "${cases[@]}"; do
  dir=$work/cases/$name
  "$work/host/cal_check_$name" "$dir/calibration.json" ||
    fail "$name: the image's calibration is not calibration.json"
  "$work/host/replay_$name" "$dir/inputs.bin" "$dir/outputs_host.bin" >/dev/null
  # The closed loop ran the Release build (Eigen's SSE2 kernels); the replays run Eigen's
  # scalar code on both sides. Same decisions required, the rounding difference reported.
  python3 embedded/pil_compare.py bounded "$dir/outputs_loop.bin" "$dir/outputs_host.bin" \
    "$name host replay (scalar Eigen) vs closed loop (Release)" ||
    fail "$name: the host replay's decisions differ from the loop's"
  elf=$work/arm/ecu_$name.elf
  rm -f "$dir/outputs_target.bin" "$dir/cost_target.bin"
  (cd "$dir" && timeout 300 qemu-system-arm -machine mps2-an500 -nographic -monitor none \
     -semihosting-config enable=on,target=native -icount shift=$ICOUNT_SHIFT \
     -kernel "$elf") >"$dir/qemu.log" 2>&1 || fail "$name: the target program failed ($dir/qemu.log)"
  summary=$(grep '^difflock-ecu:' "$dir/qemu.log" || true)
  stack=$(sed -n 's/.* stack_bytes \([0-9]*\).*/\1/p' <<<"$summary")
  overhead=$(sed -n 's/.* clock_overhead \([0-9]*\).*/\1/p' <<<"$summary")
  if [ -z "$stack" ] || [ ! -f "$dir/outputs_target.bin" ]; then
    fail "$name: no result from the target"
    continue
  fi
  python3 embedded/pil_compare.py compare "$dir/outputs_host.bin" "$dir/outputs_target.bin" \
    "$name target vs host" || fail "$name: the target's outputs differ from the host's"
  check=$(sed -n 's/.* clock_check_2002_instructions \([0-9]*\).*/\1/p' <<<"$summary")
  python3 - "$check" "$overhead" "$ICOUNT_SHIFT" "$name" <<'PY' || fail "$name: the clock does not count instructions as assumed"
import sys
counts, overhead, shift, name = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
measured = (counts - overhead) * 40 / 2 ** shift
print(f"embedded: {name}: clock check: a 2002-instruction loop measures {measured:.1f}")
sys.exit(0 if abs(measured - 2002) <= 2 else 1)
PY
  echo "embedded: $name: tick stack $stack B"
  [ "$stack" -le "$STACK_BUDGET" ] || fail "$name: tick stack $stack B > budget $STACK_BUDGET B"
  python3 embedded/pil_compare.py cost "$dir/outputs_target.bin" "$dir/cost_target.bin" \
    "$overhead" "$ICOUNT_SHIFT" "$name" || fail "$name: no cost"
done

# newlib's against glibc's libm over the arguments the core can see (a report).
(cd "$work" && timeout 120 qemu-system-arm -machine mps2-an500 -nographic -monitor none \
   -semihosting-config enable=on,target=native -kernel arm/libm_probe.elf) >/dev/null 2>&1 &&
  "$work/host/libm_probe" "$work/libm_host.bin" &&
  python3 embedded/pil_compare.py libm "$work/libm_host.bin" "$work/libm_target.bin" ||
  fail "the libm sweep did not run"

echo "embedded: finished at $((SECONDS - t0)) s"
if [ "$failed" -ne 0 ]; then
  echo "embedded: FAILED"
  exit 1
fi
echo "embedded: all checks passed"
