difflock_add_test(NAME test_sim_core
  SOURCES test_metrics.cpp test_runner.cpp
  LIBS difflock::sim difflock::test_support nlohmann_json::nlohmann_json)
difflock_add_test(NAME test_sim_scenarios
  SOURCES test_scenarios.cpp
  LIBS difflock::sim difflock::test_support Threads::Threads)
difflock_add_test(NAME test_simulate_cli SOURCES test_simulate_cli.cpp LIBS difflock::test_support)
add_dependencies(test_simulate_cli difflock_cli)
difflock_add_test(NAME test_sim_faults SOURCES test_faults.cpp LIBS difflock::sim)
difflock_add_test(NAME test_sim_control SOURCES test_closed_loop_control.cpp LIBS difflock::sim)
difflock_add_test(NAME test_sim_acceptance SOURCES test_closed_loop_acceptance.cpp LIBS difflock::sim)
difflock_add_test(NAME test_sim_fault_handling SOURCES test_fault_handling.cpp
  LIBS difflock::sim difflock::study difflock::test_support nlohmann_json::nlohmann_json)
add_dependencies(test_sim_fault_handling difflock_cli)
# The calibration (issue 15 section 1): JSON round trip, validation, the closed loop from a
# calibration read back, `difflock calibrate`.
difflock_add_test(NAME test_sim_calibration SOURCES test_calibration.cpp
  LIBS difflock::sim difflock::calibration difflock::test_support nlohmann_json::nlohmann_json)
add_dependencies(test_sim_calibration difflock_cli)
# trace.mat (issue 17 item 3): the MATLAB name rule and a round trip through libmatio.
difflock_add_test(NAME test_sim_trace_mat SOURCES test_trace_mat.cpp
  LIBS difflock::trace_mat PkgConfig::MATIO nlohmann_json::nlohmann_json)
# trace.mat through another tool: scipy.io.loadmat against trace.csv and metrics.json of the
# same run (python/tests/test_trace_mat.py, run by pytest). Debian's own python3 first: it has scipy.
find_program(DIFFLOCK_SCIPY_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(DIFFLOCK_SCIPY_PYTHON)
  add_test(NAME trace_mat_scipy
           COMMAND ${DIFFLOCK_SCIPY_PYTHON} -m pytest -q -p no:cacheprovider test_trace_mat.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(trace_mat_scipy PROPERTIES TIMEOUT 120
                       ENVIRONMENT "DIFFLOCK_EXE=$<TARGET_FILE:difflock_cli>;PYTHONDONTWRITEBYTECODE=1")
endif()
# Driver supervision in closed loop (issue 16 item 3): the speed bound on every tick, the
# release after a short patch, every registered controller.
difflock_add_test(NAME test_sim_driver_supervision SOURCES test_driver_supervision.cpp
  LIBS difflock::sim difflock::test_support)
# Issue 16's controllers in the closed loop: limits and the engagement window.
difflock_add_test(NAME test_sim_new_controllers SOURCES test_new_controllers_closed_loop.cpp
  LIBS difflock::sim)
# The overspeed metric (issue 16 goal: the driver bound) in closed loop, every controller.
difflock_add_test(NAME test_sim_overspeed SOURCES test_overspeed_metric.cpp LIBS difflock::sim)
