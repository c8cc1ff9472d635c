# control: the design side of the supervisor, LQR/MPC/SMC and the ECU object (their run-time
# steps are in difflock::ecu, see the top-level CMakeLists.txt). Never links plant/ or
# sim/ (DESIGN.md section 1): the boundary is ecu_io.hpp.
difflock_add_module(NAME control
  SOURCES tuning.cpp supervisor_design.cpp controller_design.cpp lqr_design.cpp mpc_design.cpp
          smc_design.cpp mpc_act_design.cpp smc_exp_design.cpp alloc_design.cpp
          ecu_design.cpp actuator_monitor_design.cpp
  DEPS difflock::ecu difflock::common difflock::linalg difflock::estimation)
