difflock_add_test(NAME test_sim_core
  SOURCES test_metrics.cpp test_runner.cpp
  LIBS difflock::sim difflock::test_support nlohmann_json::nlohmann_json)
