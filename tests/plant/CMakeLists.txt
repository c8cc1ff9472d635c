difflock_add_test(NAME test_plant
  SOURCES test_params.cpp test_road.cpp test_clutch.cpp test_dynamics.cpp test_scenarios.cpp test_sensors_driver.cpp test_physics.cpp
  LIBS difflock::plant difflock::test_support)
