difflock_add_test(NAME test_driveline SOURCES test_topology.cpp
                  LIBS difflock::driveline)
