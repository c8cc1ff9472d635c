difflock_add_test(NAME test_estimation_model SOURCES test_model.cpp LIBS difflock::estimation)
difflock_add_test(NAME test_tire_force_kf SOURCES test_tire_force_kf.cpp
                  LIBS difflock::estimation difflock::linalg)
difflock_add_test(NAME test_kf_invariants SOURCES test_kf_invariants.cpp
                  LIBS difflock::estimation difflock::linalg difflock::test_support)
