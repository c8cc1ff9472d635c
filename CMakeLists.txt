cmake_minimum_required(VERSION 3.22)
project(difflock VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Active differential-lock synchronization for heavy trucks")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DIFFLOCK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DIFFLOCK_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(DIFFLOCK_WERROR "Treat warnings in project code as errors" ON)
set(DIFFLOCK_SANITIZE "" CACHE STRING
    "Comma-separated -fsanitize= list for the whole build, e.g. address,undefined")
option(DIFFLOCK_CHECK_INVARIANTS
       "Check run-time invariants on every tick even when NDEBUG is set" OFF)
option(DIFFLOCK_PCH "Precompile Eigen and GoogleTest headers (cuts the build time)" ON)
option(DIFFLOCK_UNITY "Compile each library module as one unity translation unit (cuts the build time)" ON)
option(DIFFLOCK_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(DifflockModule)

if(DIFFLOCK_SANITIZE)
  # Sanitized builds keep frame pointers and stop at the first report so CTest fails.
  add_compile_options(-fsanitize=${DIFFLOCK_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${DIFFLOCK_SANITIZE})
  # Lets a test scale a purely numerical sweep down (tests/linalg/test_box_qp.cpp).
  add_compile_definitions(DIFFLOCK_SANITIZED=1)
endif()
if(DIFFLOCK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DIFFLOCK_BUILD_FUZZERS needs clang (libFuzzer); use scripts/fuzz.sh")
  endif()
  # Coverage instrumentation for every library; the fuzz executables link the driver.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DIFFLOCK_CHECK_INVARIANTS)
  add_compile_definitions(DIFFLOCK_CHECK_INVARIANTS=1)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(LAPACK REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # the FMU's zip archive (difflock export-fmu)
# trace.mat (difflock::trace_mat): Debian's libmatio-dev ships a pkg-config file only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)

# difflock::ecu, the run-time core: what runs on the ECU every tick (estimator update,
# supervisor, LQR/MPC/SMC steps, box QP, actuator monitor, Ecu::tick). Its sources may
# include only the standard library (no iostreams), Eigen and each other's headers; they
# never throw and never allocate after construction, and the library links neither
# toml++, LAPACK nor CLI11. The design side (config reading, CARE/LQR/Kalman gains,
# discretization, validation that throws) is in the *_design.cpp files and the rest of
# difflock::estimation / difflock::control, which link difflock::ecu. tests/ecu checks the
# rules (include graph, -fno-exceptions compile, the archive's undefined symbols).
set(DIFFLOCK_ECU_SOURCES
  src/difflock/estimation/tire_force_kf.cpp
  src/difflock/control/tuning_types.cpp
  src/difflock/control/supervisor.cpp
  src/difflock/control/controller.cpp
  src/difflock/control/lqr.cpp
  src/difflock/control/mpc.cpp
  src/difflock/control/smc.cpp
  src/difflock/control/mpc_act.cpp
  src/difflock/control/smc_exp.cpp
  src/difflock/control/alloc.cpp
  src/difflock/control/actuator_monitor.cpp
  src/difflock/control/ecu.cpp)
# The only project headers the core sources may reach (checked by tests/ecu).
set(DIFFLOCK_ECU_HEADERS
  src/difflock/common/invariant.hpp
  src/difflock/linalg/box_qp.hpp
  src/difflock/linalg/factored_box_qp.hpp
  src/difflock/estimation/model.hpp
  src/difflock/estimation/tire_force_kf.hpp
  src/difflock/control/ecu_io.hpp
  src/difflock/control/calibration.hpp
  src/difflock/control/tuning_types.hpp
  src/difflock/control/actuator_monitor.hpp
  src/difflock/control/supervisor.hpp
  src/difflock/control/controller.hpp
  src/difflock/control/feedforward.hpp
  src/difflock/control/lqr.hpp
  src/difflock/control/mpc.hpp
  src/difflock/control/smc.hpp
  src/difflock/control/mpc_act.hpp
  src/difflock/control/smc_exp.hpp
  src/difflock/control/alloc.hpp
  src/difflock/control/ecu.hpp)
list(TRANSFORM DIFFLOCK_ECU_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
list(TRANSFORM DIFFLOCK_ECU_HEADERS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
difflock_add_module(NAME ecu NO_HEADERS SOURCES ${DIFFLOCK_ECU_SOURCES})

# One static library per module, in dependency order (DESIGN.md section 1). The link
# graph enforces the rules: control/ and estimation/ never see plant/, plant/ never sees
# control/; only sim/ composes both.
foreach(module common linalg driveline estimation control plant sim study)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/difflock/${module}/CMakeLists.txt)
    add_subdirectory(src/difflock/${module})
  endif()
endforeach()

# difflock::calibration: the JSON form of the calibration and its validation
# (control/calibration_json.hpp). Design time, but only nlohmann-json and InputError on top
# of difflock::ecu, so the C API and the FMU read calibrations without toml++ or LAPACK.
difflock_add_module(NAME calibration NO_HEADERS
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/difflock/control/calibration_json.cpp
  DEPS difflock::ecu difflock::errors nlohmann_json::nlohmann_json)

# difflock::ecu_c: the C API of the ECU (src/difflock/ecu.h, C11), over difflock::ecu and the
# calibration reader. A C program links it with the C++ linker (CMake does so for the
# imported target).
difflock_add_module(NAME ecu_c NO_HEADERS
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/difflock/capi/ecu_c.cpp
  DEPS difflock::ecu difflock::calibration)
install(FILES src/difflock/ecu.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/difflock)

# difflock::fmu: the FMU's variable table and modelDescription.xml, shared by the FMU
# binary and `difflock export-fmu` so the two cannot disagree.
set(_fmu_dir ${CMAKE_CURRENT_SOURCE_DIR}/src/difflock/fmu)
difflock_add_module(NAME fmu NO_HEADERS
  SOURCES ${_fmu_dir}/variables.cpp ${_fmu_dir}/model_description.cpp
  DEPS difflock::calibration)
# The FMI 2.0 co-simulation binary (binaries/linux64/difflock_ecu.so of the FMU): only the
# fmi2* functions are exported; the static libraries inside stay hidden.
add_library(difflock_ecu_fmu SHARED ${_fmu_dir}/fmu.cpp)
set_target_properties(difflock_ecu_fmu PROPERTIES OUTPUT_NAME difflock_ecu PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(difflock_ecu_fmu PRIVATE difflock::fmu difflock::calibration difflock::ecu)
target_link_options(difflock_ecu_fmu PRIVATE -Wl,--exclude-libs,ALL)
if(NOT DIFFLOCK_SANITIZE AND NOT DIFFLOCK_BUILD_FUZZERS)
  target_link_options(difflock_ecu_fmu PRIVATE -Wl,--no-undefined)
endif()
difflock_warnings(difflock_ecu_fmu)
install(TARGETS difflock_ecu_fmu LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/difflock)

# Umbrella target for consumers: difflock::difflock.
add_library(difflock INTERFACE)
add_library(difflock::difflock ALIAS difflock)
get_property(_difflock_modules GLOBAL PROPERTY DIFFLOCK_MODULES)
target_link_libraries(difflock INTERFACE ${_difflock_modules})
install(TARGETS difflock EXPORT difflockTargets)

add_subdirectory(src/difflock/cli)
# The recorder of the processor-in-the-loop replay (embedded/, scripts/embedded.sh).
add_subdirectory(embedded/host)

# The Python package (`import difflock`, python/difflock/ and src/difflock/python/): on by
# default where pybind11 and the Python headers are found, off in sanitized and fuzzing builds
# (an ASan-instrumented module cannot be loaded into an uninstrumented interpreter). Debian's
# own interpreter is preferred to the first python3 on PATH (which may lack numpy).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the difflock package")
endif()
find_package(Python3 3.8 QUIET COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
set(_difflock_python_default OFF)
if(Python3_FOUND AND pybind11_FOUND AND NOT DIFFLOCK_SANITIZE AND NOT DIFFLOCK_BUILD_FUZZERS)
  set(_difflock_python_default ON)
endif()
option(DIFFLOCK_BUILD_PYTHON "Build the Python package (pybind11 module difflock._core)"
       ${_difflock_python_default})
if(DIFFLOCK_BUILD_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "DIFFLOCK_BUILD_PYTHON needs Python 3 development files and pybind11 "
                        "(Debian: python3-dev pybind11-dev)")
  endif()
endif()

if(DIFFLOCK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DIFFLOCK_BUILD_PYTHON)  # after enable_testing(): it registers the pytest suite
  add_subdirectory(src/difflock/python)
endif()
if(DIFFLOCK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DIFFLOCK_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(CMakePackageConfigHelpers)
install(EXPORT difflockTargets NAMESPACE difflock::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/difflock)
configure_package_config_file(cmake/difflockConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/difflockConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/difflock)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/difflockConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/difflockConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/difflockConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/difflock)
# configs/ and python/ arrive with the study module; install them once they exist.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/configs)
  install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/difflock/configs)
endif()
