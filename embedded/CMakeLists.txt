# The ECU core on the target, and the same replay program on the host (scripts/embedded.sh).
# A project of its own, configured twice:
#   cross:  cmake -S embedded -B build-arm -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake
#           builds the Cortex-M7 images ecu_<case>.elf for QEMU's mps2-an500;
#   host:   cmake -S embedded -B build-pil-host builds replay_<case> and cal_check_<case>.
# Both compile difflock::ecu's sources (the list of the top-level CMakeLists.txt) with -O2 and
# -ffp-contract=off, so the target and the host round every operation alike. Each case is a
# directory of DIFFLOCK_PIL_DIR with the calibration.cpp that difflock_pil_record wrote; one
# image per calibration, as an ECU has one.
cmake_minimum_required(VERSION 3.22)
project(difflock_embedded LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

set(DIFFLOCK_PIL_DIR "" CACHE PATH "Directory of the replay cases (one subdirectory each)")
set(DIFFLOCK_PIL_CASES "" CACHE STRING "The cases, e.g. split-mu_smc;gravel_lqr")
set(EIGEN3_INCLUDE_DIR /usr/include/eigen3 CACHE PATH "Eigen's headers (header-only)")

get_filename_component(_root ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

# The core's sources: read from the top-level CMakeLists.txt, so a source added to
# difflock::ecu is built for the target as well.
file(READ ${_root}/CMakeLists.txt _top)
string(REGEX MATCH "set\\(DIFFLOCK_ECU_SOURCES([^)]*)\\)" _match "${_top}")
if(NOT _match)
  message(FATAL_ERROR "no set(DIFFLOCK_ECU_SOURCES ...) in ${_root}/CMakeLists.txt")
endif()
string(REGEX REPLACE "[ \t\r\n]+" ";" _sources "${CMAKE_MATCH_1}")
list(FILTER _sources INCLUDE REGEX "\\.cpp$")
list(TRANSFORM _sources PREPEND ${_root}/)

set(_warnings -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Werror)
set(_app ${CMAKE_CURRENT_SOURCE_DIR}/app)

add_library(ecu_core STATIC ${_sources})
target_include_directories(ecu_core PUBLIC ${_root}/src)
target_include_directories(ecu_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR})
# The same operation order on both: no fused multiply-add, and Eigen's scalar code paths
# (the Cortex-M7 has no SIMD for doubles; on x86-64 Eigen's SSE2 kernels would sum the
# products of a matrix-vector product in another order).
target_compile_options(ecu_core PUBLIC -ffp-contract=off PRIVATE ${_warnings})
target_compile_definitions(ecu_core PUBLIC EIGEN_DONT_VECTORIZE)
# One translation unit, as the main build compiles each module (the sources keep their
# internal names distinct): the shared Eigen instantiations are compiled once.
set_target_properties(ecu_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)

if(CMAKE_CROSSCOMPILING)
  # The image: start-up, semihosting, the no-heap guard, the replay and one calibration.
  add_library(ecu_runtime STATIC ${_app}/startup.cpp ${_app}/semihost.cpp ${_app}/no_heap.cpp)
  target_compile_options(ecu_runtime PRIVATE ${_warnings})
  set(_ld ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
  function(difflock_image target)
    target_link_options(${target} PRIVATE -T ${_ld} -Wl,-Map=${target}.map
                        -Wl,--no-warn-rwx-segments)
    set_target_properties(${target} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${_ld})
    # no_heap.cpp must win over newlib's allocator: its objects come first, whole.
    target_link_libraries(${target} PRIVATE -Wl,--whole-archive ecu_runtime
                          -Wl,--no-whole-archive m c gcc)
  endfunction()
  foreach(case ${DIFFLOCK_PIL_CASES})
    add_executable(ecu_${case} ${_app}/main.cpp ${_app}/platform_target.cpp
                   ${DIFFLOCK_PIL_DIR}/${case}/calibration.cpp)
    target_include_directories(ecu_${case} PRIVATE ${_app} ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(ecu_${case} PRIVATE DIFFLOCK_EMBEDDED_TARGET=1)
    target_compile_options(ecu_${case} PRIVATE ${_warnings})
    target_link_libraries(ecu_${case} PRIVATE ecu_core)
    difflock_image(ecu_${case})
  endforeach()
  add_executable(libm_probe ${_app}/libm_probe.cpp)
  target_include_directories(libm_probe PRIVATE ${_app})
  target_compile_definitions(libm_probe PRIVATE DIFFLOCK_EMBEDDED_TARGET=1)
  target_compile_options(libm_probe PRIVATE ${_warnings})
  difflock_image(libm_probe)
  # The guard, provoked (scripts/embedded.sh builds each and expects the link to fail).
  foreach(probe malloc operator_new cxa_allocate_exception)
    add_executable(heap_probe_${probe} EXCLUDE_FROM_ALL ${_app}/heap_probe.cpp)
    target_compile_definitions(heap_probe_${probe} PRIVATE PROBE_${probe}=1)
    target_compile_options(heap_probe_${probe} PRIVATE -fexceptions)
    difflock_image(heap_probe_${probe})
  endforeach()
else()
  # cal_check reads the calibration back with the project's own JSON writer: the main
  # build's difflock::calibration when DIFFLOCK_MAIN_BUILD names it (scripts/embedded.sh;
  # saves compiling nlohmann-json again), else compiled here. Either way it is compiled like
  # the main build (no EIGEN_DONT_VECTORIZE): it shares the Calibration type with that code.
  set(DIFFLOCK_MAIN_BUILD "" CACHE PATH "The main host build (for its calibration reader)")
  set(_cal_libs ${DIFFLOCK_MAIN_BUILD}/libdifflock_calibration.a
                ${DIFFLOCK_MAIN_BUILD}/libdifflock_ecu.a
                ${DIFFLOCK_MAIN_BUILD}/src/difflock/common/libdifflock_errors.a)
  if(DIFFLOCK_MAIN_BUILD)
    add_library(cal_json INTERFACE)
    target_link_libraries(cal_json INTERFACE ${_cal_libs})
    set(_scope INTERFACE)
  else()
    find_package(nlohmann_json 3 REQUIRED)
    add_library(cal_json STATIC ${_root}/src/difflock/control/calibration_json.cpp
                                ${_root}/src/difflock/common/error.cpp ${_sources})
    target_link_libraries(cal_json PUBLIC nlohmann_json::nlohmann_json)
    set(_scope PUBLIC)
  endif()
  target_include_directories(cal_json ${_scope} ${_root}/src)
  target_include_directories(cal_json SYSTEM ${_scope} ${EIGEN3_INCLUDE_DIR})
  add_executable(libm_probe ${_app}/libm_probe.cpp)
  target_compile_options(libm_probe PRIVATE -ffp-contract=off ${_warnings})
  foreach(case ${DIFFLOCK_PIL_CASES})
    set(_cal ${DIFFLOCK_PIL_DIR}/${case}/calibration.cpp)
    add_executable(replay_${case} ${_app}/main.cpp ${_app}/platform_host.cpp ${_cal})
    target_include_directories(replay_${case} PRIVATE ${_app} ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_options(replay_${case} PRIVATE ${_warnings})
    target_link_libraries(replay_${case} PRIVATE ecu_core)
    add_executable(cal_check_${case} ${_app}/cal_check.cpp ${_cal})
    target_include_directories(cal_check_${case} PRIVATE ${_app})
    target_compile_options(cal_check_${case} PRIVATE ${_warnings})
    target_link_libraries(cal_check_${case} PRIVATE cal_json)
  endforeach()
endif()
