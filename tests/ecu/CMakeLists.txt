# The rules of difflock::ecu, the run-time core (top-level CMakeLists.txt): its sources
# compile with -fno-exceptions and reach neither toml++, CLI11, LAPACK nor iostreams; its
# archive needs no throw, no allocation and nothing from the design side; the target links
# only Eigen.
find_program(DIFFLOCK_ECU_CHECK_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DIFFLOCK_ECU_CHECK_PYTHON)
  find_program(DIFFLOCK_ECU_CHECK_PYTHON NAMES python3 REQUIRED)
endif()
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_ecu_core.py)
get_target_property(_eigen_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(_flags "")
foreach(dir ${_eigen_dirs})
  list(APPEND _flags -isystem ${dir})
endforeach()
# With the run-time invariants compiled in: their code is part of the core as well.
list(APPEND _flags -DNDEBUG -DDIFFLOCK_CHECK_INVARIANTS=1)
add_test(NAME ecu_core_includes_and_nothrow
  COMMAND ${DIFFLOCK_ECU_CHECK_PYTHON} ${_check} includes --cxx ${CMAKE_CXX_COMPILER}
          --src ${PROJECT_SOURCE_DIR}/src --allowed ${DIFFLOCK_ECU_HEADERS}
          --sources ${DIFFLOCK_ECU_SOURCES} -- ${_flags})
add_test(NAME ecu_core_archive_symbols
  COMMAND ${DIFFLOCK_ECU_CHECK_PYTHON} ${_check} symbols --nm ${CMAKE_NM}
          --archive $<TARGET_FILE:difflock_ecu>
          "--link-libraries=$<TARGET_PROPERTY:difflock_ecu,LINK_LIBRARIES>")
set_tests_properties(ecu_core_includes_and_nothrow ecu_core_archive_symbols
                     PROPERTIES LABELS "ecu")
