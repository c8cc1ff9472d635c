difflock_add_test(NAME test_control_supervisor SOURCES test_supervisor.cpp LIBS difflock::control)
difflock_add_test(NAME test_control_tuning SOURCES test_tuning.cpp LIBS difflock::control)
difflock_add_test(NAME test_control_supervisor_robust SOURCES test_supervisor_robust.cpp
                  LIBS difflock::control)
difflock_add_test(NAME test_control_controllers SOURCES test_controllers.cpp LIBS difflock::control)
difflock_add_test(NAME test_control_ecu SOURCES test_ecu.cpp
                  LIBS difflock::control difflock::test_support)
difflock_add_test(NAME test_control_invariants SOURCES test_invariants.cpp
                  LIBS difflock::control difflock::test_support)
difflock_add_test(NAME test_control_actuator_monitor SOURCES test_actuator_monitor.cpp
                  LIBS difflock::control)
difflock_add_test(NAME test_control_supervisor_driver SOURCES test_supervisor_driver.cpp LIBS difflock::control)
# Issue 16: mpc_act, smc_exp, alloc and the factored box QP.
difflock_add_test(NAME test_control_new_controllers SOURCES test_new_controllers.cpp
                  LIBS difflock::control difflock::calibration difflock::test_support)
