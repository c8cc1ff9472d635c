# estimation: the controller core's tire-force estimator and its transformed model.
# Never links plant/ (DESIGN.md section 1).
difflock_add_module(NAME estimation SOURCES model.cpp estimator_tuning.cpp tire_force_kf_design.cpp
                    force_tracking.cpp
                    DEPS difflock::ecu difflock::common difflock::driveline difflock::linalg)
