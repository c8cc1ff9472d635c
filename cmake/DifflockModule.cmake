# Helpers shared by every module, test and benchmark.

# Warnings for project code only (third-party headers are included as SYSTEM).
function(difflock_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
    # GCC 12 reports false -Wrestrict hits inside libstdc++'s std::string operator+
    # (GCC bug 105329); the code it flags is the standard library's, not ours.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
  if(DIFFLOCK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Precompiled header for tests (option DIFFLOCK_PCH). Parsing Eigen and GoogleTest costs
# about 3 s in every test translation unit, a third of a clean build on 2 cores. One carrier
# target owns the PCH and every test reuses it (same code-generation flags: no -fPIC).
# Not used for the library modules: with a PCH, GCC 12 reports its known false positives
# inside inlined libstdc++ string code (-Wstringop-overflow, -Warray-bounds; GCC bug 105329
# family) as if they were project code, and -Werror turns them into errors.
# A source that includes difflock/test/eigen_no_malloc.hpp must see Eigen after its
# EIGEN_RUNTIME_NO_MALLOC, so it is compiled without the PCH (detected here).
set(DIFFLOCK_PCH_TEST_HEADERS <Eigen/Dense> <gtest/gtest.h>)
function(difflock_use_test_pch target)
  if(NOT DIFFLOCK_PCH)
    return()
  endif()
  if(NOT TARGET difflock_pch_test)
    set(src ${PROJECT_BINARY_DIR}/pch/difflock_pch_test.cpp)
    if(NOT EXISTS ${src})
      file(WRITE ${src} "// Carrier of the tests' precompiled header; intentionally empty.\n")
    endif()
    add_library(difflock_pch_test OBJECT ${src})
    target_link_libraries(difflock_pch_test PRIVATE Eigen3::Eigen GTest::gtest)
    target_compile_features(difflock_pch_test PRIVATE cxx_std_20)
    difflock_warnings(difflock_pch_test)
    target_precompile_headers(difflock_pch_test PRIVATE ${DIFFLOCK_PCH_TEST_HEADERS})
  endif()
  target_precompile_headers(${target} REUSE_FROM difflock_pch_test)
  foreach(source ${ARGN})
    get_filename_component(path ${source} ABSOLUTE)
    file(STRINGS ${path} no_malloc REGEX "eigen_no_malloc\\.hpp")
    if(no_malloc)
      set_source_files_properties(${source} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endif()
  endforeach()
endfunction()

# difflock_add_module(NAME <name> SOURCES <cpp...> [DEPS <targets...>] [NO_HEADERS])
# Creates the static library difflock_<name> (alias difflock::<name>) with the project's
# src/ folder as include root, so headers read as "difflock/<name>/x.hpp". Headers live
# beside the sources and are installed under include/difflock/<name>/.
function(difflock_add_module)
  cmake_parse_arguments(M "NO_HEADERS" "NAME" "SOURCES;DEPS" ${ARGN})
  set(target difflock_${M_NAME})
  add_library(${target} STATIC ${M_SOURCES})
  add_library(difflock::${M_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON
                                             EXPORT_NAME ${M_NAME})
  # One unity translation unit per module (option DIFFLOCK_UNITY): a module's sources share
  # most of their Eigen instantiations, and compiling them once instead of once per source cut
  # the library build's CPU time by about 40 % (measured on GCC 12 -O3). Each source keeps
  # its internal names distinct so that it compiles either way.
  if(DIFFLOCK_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC Eigen3::Eigen ${M_DEPS})
  target_compile_features(${target} PUBLIC cxx_std_20)
  difflock_warnings(${target})
  install(TARGETS ${target} EXPORT difflockTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(NOT M_NO_HEADERS)  # NO_HEADERS: a target whose headers other modules install
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/difflock/${M_NAME}
            FILES_MATCHING PATTERN "*.hpp")
  endif()
  set_property(GLOBAL APPEND PROPERTY DIFFLOCK_MODULES ${target})
endfunction()

# difflock_add_test(NAME <name> SOURCES <cpp...> [LIBS <targets...>] [LABELS <labels...>])
# A GoogleTest executable whose tests are registered with CTest one by one.
function(difflock_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${T_NAME} PRIVATE
    DIFFLOCK_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DIFFLOCK_BINARY_DIR="${PROJECT_BINARY_DIR}")
  difflock_warnings(${T_NAME})
  difflock_use_test_pch(${T_NAME} ${T_SOURCES})
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

# difflock_add_bench(NAME <name> SOURCES <cpp...> [LIBS <targets...>])
function(difflock_add_bench)
  cmake_parse_arguments(B "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${B_NAME} ${B_SOURCES})
  target_link_libraries(${B_NAME} PRIVATE ${B_LIBS} benchmark::benchmark benchmark::benchmark_main)
  difflock_warnings(${B_NAME})
endfunction()
