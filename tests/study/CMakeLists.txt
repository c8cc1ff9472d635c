difflock_add_test(NAME test_study_pareto SOURCES test_pareto.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_grid SOURCES test_grid.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_sweep SOURCES test_sweep.cpp LIBS difflock::study)

# The report (difflock.plot, python/difflock_report.py) on a synthetic study directory,
# including the headless-Chromium check. Debian's own python3 first: it has
# numpy/scipy/matplotlib. The report is drawn once (report_fixture, a CTest fixture) and the
# tests that read it run in parallel: report_python (figures, verdicts, a partial study,
# the API, the findings rules), report_workers_traces and report_workers_others (each
# figure drawn by one worker against the parallel drawing), report_chromium (the page).
find_program(DIFFLOCK_REPORT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DIFFLOCK_REPORT_PYTHON)
  find_program(DIFFLOCK_REPORT_PYTHON NAMES python3)
endif()
if(DIFFLOCK_REPORT_PYTHON)
  set(_report_tests ${PROJECT_SOURCE_DIR}/python/tests)
  set(_report_fixture ${PROJECT_BINARY_DIR}/report_fixture)
  add_test(NAME report_fixture
           COMMAND ${DIFFLOCK_REPORT_PYTHON} report_fixture.py ${_report_fixture}
           WORKING_DIRECTORY ${_report_tests})
  set_tests_properties(report_fixture PROPERTIES TIMEOUT 300 LABELS "report;slow"
                       FIXTURES_SETUP report_study ENVIRONMENT "MPLBACKEND=Agg")
  function(difflock_report_test name)
    add_test(NAME ${name} COMMAND ${DIFFLOCK_REPORT_PYTHON} -m unittest -v ${ARGN}
             WORKING_DIRECTORY ${_report_tests})
    set_tests_properties(${name} PROPERTIES TIMEOUT 300 LABELS "report;slow"
      FIXTURES_REQUIRED report_study
      ENVIRONMENT "DIFFLOCK_REQUIRE_CHROMIUM=1;MPLBACKEND=Agg;DIFFLOCK_REPORT_FIXTURE=${_report_fixture}")
  endfunction()
  difflock_report_test(report_python test_report.ReportTest test_findings)
  difflock_report_test(report_workers_traces
    test_report.WorkersTest.test_trace_figures_one_worker_equals_parallel)
  difflock_report_test(report_workers_others
    test_report.WorkersTest.test_other_figures_one_worker_equals_parallel)
  difflock_report_test(report_chromium test_report.ChromiumTest)
endif()
difflock_add_test(NAME test_study_plan SOURCES test_study.cpp LIBS difflock::study)

# Through the executable: sweep vs simulate bit for bit, thread counts, Ctrl-C.
difflock_add_test(NAME test_study_cli SOURCES test_sweep_cli.cpp LIBS difflock::study nlohmann_json::nlohmann_json)
add_dependencies(test_study_cli difflock_cli)
difflock_add_test(NAME test_study_sim_run SOURCES test_sim_run.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_reproduction SOURCES test_reproduction.cpp LIBS difflock::study difflock::linalg)
# Robustness campaign and authority map (issue 16): Wilson interval, plan, thread counts.
difflock_add_test(NAME test_study_robustness SOURCES test_robustness.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_whole SOURCES test_whole_study.cpp LIBS difflock::study)
