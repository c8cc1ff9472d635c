difflock_add_test(NAME test_estimation_model SOURCES test_model.cpp LIBS difflock::estimation)
difflock_add_test(NAME test_tire_force_kf SOURCES test_tire_force_kf.cpp
                  LIBS difflock::estimation difflock::linalg)
difflock_add_test(NAME test_kf_invariants SOURCES test_kf_invariants.cpp
                  LIBS difflock::estimation difflock::linalg difflock::test_support)
difflock_add_test(NAME test_force_model SOURCES test_force_model.cpp
                  LIBS difflock::estimation difflock::linalg difflock::test_support)
# Closed loop on the plant: the force models' RMS error and lag (issue 16 item 2).
difflock_add_test(NAME test_estimator_comparison SOURCES test_estimator_comparison.cpp
                  LIBS difflock::sim difflock::estimation)
difflock_add_test(NAME test_estimator_calibration SOURCES test_estimator_calibration.cpp
                  LIBS difflock::sim difflock::calibration nlohmann_json::nlohmann_json)
difflock_add_test(NAME test_brake_input SOURCES test_brake_input.cpp
                  LIBS difflock::estimation difflock::plant difflock::test_support)
