# sim/: the closed-loop runner, where plant and control meet (DESIGN.md section 1).
difflock_add_module(NAME sim
  SOURCES sim_config.cpp metrics.cpp trace.cpp runner.cpp
  DEPS difflock::common nlohmann_json::nlohmann_json)
