difflock_add_test(NAME test_study_pareto SOURCES test_pareto.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_grid SOURCES test_grid.cpp LIBS difflock::study)
difflock_add_test(NAME test_study_sweep SOURCES test_sweep.cpp LIBS difflock::study)
