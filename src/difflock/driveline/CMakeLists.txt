difflock_add_module(NAME driveline SOURCES topology.cpp
                    DEPS difflock::common)
