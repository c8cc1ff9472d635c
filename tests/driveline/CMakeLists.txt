difflock_add_test(NAME test_driveline SOURCES test_topology.cpp test_model.cpp test_analysis.cpp
                  LIBS difflock::driveline)
