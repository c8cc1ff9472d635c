difflock_add_module(NAME driveline SOURCES topology.cpp model.cpp analysis.cpp
                    DEPS difflock::common)
