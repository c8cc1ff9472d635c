# CMake toolchain file for the bare-metal Cortex-M7 build of the ECU core (embedded/,
# scripts/embedded.sh): Debian's gcc-arm-none-eabi with newlib, hard-float double FPU.
#   cmake -S embedded -B build-arm -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "objcopy")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size")
set(CMAKE_NM arm-none-eabi-nm CACHE FILEPATH "nm")

# No host executables can run here: CMake's compiler check links a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# The target: Cortex-M7 with the double-precision FPv5 unit (the MPS2-AN500 image), Thumb-2,
# hard-float ABI. No exceptions, no RTTI (the core never throws; run time is noexcept).
# -ffp-contract=off: no fused multiply-add, so every product is rounded as on the host build
# the replay compares with (the PIL replay is bit for bit).
set(DIFFLOCK_TARGET_FLAGS
    "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -ffp-contract=off")
set(CMAKE_C_FLAGS_INIT "${DIFFLOCK_TARGET_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${DIFFLOCK_TARGET_FLAGS} -ffunction-sections -fdata-sections \
-fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${DIFFLOCK_TARGET_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${DIFFLOCK_TARGET_FLAGS} -nostartfiles -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
