difflock_add_test(NAME test_driveline SOURCES test_topology.cpp test_model.cpp test_analysis.cpp
                  LIBS difflock::driveline)

# The analyze command end to end (runs the built executable).
difflock_add_test(NAME test_analyze_cli SOURCES test_analyze_cli.cpp
                  LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_analyze_cli difflock_cli)
