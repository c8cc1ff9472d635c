# difflock._core, the pybind11 module behind `import difflock` (python/difflock/).
#
# The build tree holds an importable package: build/python/difflock/ has _core and a
# symbolic link to every entry of python/difflock/ (edits to the .py files take effect
# without a rebuild; a new top-level file is linked at the next configure). Tests and the
# .pth that scripts/setup.sh writes point Python at build/python.
pybind11_add_module(difflock_python MODULE NO_EXTRAS module.cpp python_controller.cpp)
set(DIFFLOCK_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
set_target_properties(difflock_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${DIFFLOCK_PYTHON_BUILD_DIR}/difflock
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(difflock_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(difflock_python PRIVATE difflock::study difflock::sim difflock::driveline
                      nlohmann_json::nlohmann_json)
target_compile_definitions(difflock_python PRIVATE DIFFLOCK_VERSION="${PROJECT_VERSION}")
difflock_warnings(difflock_python)

file(GLOB _py_entries CONFIGURE_DEPENDS LIST_DIRECTORIES true
     ${PROJECT_SOURCE_DIR}/python/difflock/*)
file(MAKE_DIRECTORY ${DIFFLOCK_PYTHON_BUILD_DIR}/difflock)
foreach(entry ${_py_entries})
  get_filename_component(_name ${entry} NAME)
  if(_name STREQUAL "__pycache__")
    continue()
  endif()
  file(CREATE_LINK ${entry} ${DIFFLOCK_PYTHON_BUILD_DIR}/difflock/${_name} SYMBOLIC)
endforeach()

# Installed next to the C++ package, where the interpreter it was built for looks
# (<prefix>/lib/python3.X/dist-packages on Debian, site-packages elsewhere).
if(Python3_SITEARCH MATCHES "dist-packages")
  set(_py_site dist-packages)
else()
  set(_py_site site-packages)
endif()
set(DIFFLOCK_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${_py_site}"
    CACHE STRING "Where cmake --install puts the difflock Python package (relative: to the prefix)")
install(TARGETS difflock_python LIBRARY DESTINATION ${DIFFLOCK_PYTHON_INSTALL_DIR}/difflock)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/difflock/
        DESTINATION ${DIFFLOCK_PYTHON_INSTALL_DIR}/difflock
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

# The API's pytest suite (python/tests/api), against the CLI of this build. Label python:
# the sanitizer stage skips it (its build has no module; an instrumented one could not be
# loaded into Debian's interpreter). Two processors: the Dask tests start two workers.
if(DIFFLOCK_BUILD_TESTS)
  add_test(NAME python_api
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/python/tests/api)
  set_tests_properties(python_api PROPERTIES
    LABELS python TIMEOUT 300 PROCESSORS 2
    ENVIRONMENT "PYTHONPATH=${DIFFLOCK_PYTHON_BUILD_DIR};DIFFLOCK_EXE=$<TARGET_FILE:difflock_cli>;PYTHONDONTWRITEBYTECODE=1")
endif()
# The whole study through difflock.dask against `difflock study` (minutes): label soak.
if(DIFFLOCK_BUILD_TESTS)
  add_test(NAME python_dask_study
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/python/tests/api/test_dask_study.py)
  set_tests_properties(python_dask_study PROPERTIES
    LABELS "python;soak" TIMEOUT 1800 PROCESSORS 2
    ENVIRONMENT "PYTHONPATH=${DIFFLOCK_PYTHON_BUILD_DIR};DIFFLOCK_EXE=$<TARGET_FILE:difflock_cli>;PYTHONDONTWRITEBYTECODE=1;DIFFLOCK_SLOW=1")
endif()
