difflock_add_test(NAME test_estimation_model SOURCES test_model.cpp LIBS difflock::estimation)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/difflock/linalg/care.hpp)
  difflock_add_test(NAME test_tire_force_kf SOURCES test_tire_force_kf.cpp
                    LIBS difflock::estimation difflock::linalg)
endif()
