# estimation: the controller core's tire-force estimator and its transformed model.
# Never links plant/ (DESIGN.md section 1).
# The Kalman filter needs linalg's CARE and ZOH (branch numerics); until linalg is present
# only the model builds.
set(_estimation_sources model.cpp estimator_tuning.cpp)
set(_estimation_deps difflock::common difflock::driveline)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/difflock/linalg/care.hpp)
  list(APPEND _estimation_sources tire_force_kf.cpp)
  list(APPEND _estimation_deps difflock::linalg)
endif()
difflock_add_module(NAME estimation SOURCES ${_estimation_sources} DEPS ${_estimation_deps})
