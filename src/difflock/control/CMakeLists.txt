# control: supervisor, references, LQR/MPC/SMC and the ECU object. Never links plant/ or
# sim/ (DESIGN.md section 1): the boundary is ecu_io.hpp.
# The controllers and the ECU need linalg's CARE and box QP (branch numerics); until linalg
# is present only the tunings and the supervisor build.
set(_control_sources tuning.cpp supervisor.cpp)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/difflock/linalg/care.hpp)
  list(APPEND _control_sources controller.cpp lqr.cpp mpc.cpp smc.cpp ecu.cpp)
endif()
difflock_add_module(NAME control SOURCES ${_control_sources}
                    DEPS difflock::common difflock::estimation)
