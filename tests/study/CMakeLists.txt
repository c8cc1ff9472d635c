difflock_add_test(NAME test_study_pareto SOURCES test_pareto.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_grid SOURCES test_grid.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_sweep SOURCES test_sweep.cpp LIBS difflock::study)

# The report (python/difflock_report.py) on a synthetic study directory, including the
# headless-Chromium check. Debian's own python3 first: it has numpy/scipy/matplotlib.
find_program(DIFFLOCK_REPORT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DIFFLOCK_REPORT_PYTHON)
  find_program(DIFFLOCK_REPORT_PYTHON NAMES python3)
endif()
if(DIFFLOCK_REPORT_PYTHON)
  add_test(NAME report_python
           COMMAND ${DIFFLOCK_REPORT_PYTHON} -m unittest discover -v -s ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(report_python PROPERTIES TIMEOUT 600 LABELS "report;slow"
                       ENVIRONMENT "DIFFLOCK_REQUIRE_CHROMIUM=1;MPLBACKEND=Agg")
endif()
difflock_add_test(NAME test_study_plan SOURCES test_study.cpp LIBS difflock::study)

# Through the executable: sweep vs simulate bit for bit, thread counts, Ctrl-C.
difflock_add_test(NAME test_study_cli SOURCES test_sweep_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_study_cli difflock_cli)
difflock_add_test(NAME test_study_sim_run SOURCES test_sim_run.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_reproduction SOURCES test_reproduction.cpp LIBS difflock::study difflock::linalg)
# Robustness campaign and authority map (issue 16): Wilson interval, plan, thread counts.
difflock_add_test(NAME test_study_robustness SOURCES test_robustness.cpp LIBS difflock::study)
