# control: supervisor, references, LQR/MPC/SMC and the ECU object. Never links plant/ or
# sim/ (DESIGN.md section 1): the boundary is ecu_io.hpp.
difflock_add_module(NAME control
  SOURCES tuning.cpp supervisor.cpp controller.cpp lqr.cpp mpc.cpp smc.cpp ecu.cpp
  actuator_monitor.cpp
  DEPS difflock::common difflock::linalg difflock::estimation)
