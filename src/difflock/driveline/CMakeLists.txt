difflock_add_module(NAME driveline SOURCES topology.cpp model.cpp analysis.cpp model_json.cpp
                    DEPS difflock::common nlohmann_json::nlohmann_json)
