#pragma once
// The ECU boundary: what the controller core reads each tick and what it commands.
//
// These plain structs are the only types shared by the controller core (control/,
// estimation/) and the simulator (plant/, sim/). The simulator fills EcuInput from its
// sensor models and applies EcuOutput through its actuator models; the core never sees a
// plant type. Sized for the thesis's 6x4 (four driven wheels, three differentials).
// SI units; engine torques are at the transmission output in the engaged gear
// (crank torque * i_g * efficiency), matching T_e of the controller model (DESIGN.md §2).

#include <array>
#include <cstdint>
#include <limits>

namespace difflock::control {

inline constexpr int kDrivenWheels = 4;   ///< 1 FL, 2 FR, 3 RL, 4 RR of the tandem
inline constexpr int kDifferentials = 3;  ///< ia, iw_front, iw_rear

/// Differential index into the lock arrays.
enum class Diff : std::uint8_t { ia = 0, iw_front = 1, iw_rear = 2 };

/// Measurements available to the ECU at one tick.
struct EcuInput {
  double t_s = 0.0;                                       ///< time of the sample
  std::array<double, kDrivenWheels> wheel_speed_radps{};  ///< measured; may be NaN on fault
  double speed_mps = 0.0;  ///< from the undriven steer-axle wheel-speed sensors
  std::array<bool, kDifferentials> lock_engaged{};  ///< lock-engaged switches
  double grade_rad = 0.0;                           ///< known road grade (positive uphill)
  double driver_engine_request_Nm = 0.0;  ///< driver's torque request, transmission output
  double engine_max_torque_Nm = 0.0;      ///< engine's available torque at its current speed
  double engine_torque_Nm = 0.0;          ///< current delivered engine torque (known to ECU)
  /// Crank speed from the engine controller (SAE J1939 EEC1 "engine speed"), rpm. NaN when
  /// not provided: the actuator monitor then falls back to the wheel speeds alone and does
  /// not model the idle governor (actuator_monitor.hpp).
  double engine_speed_rpm = std::numeric_limits<double>::quiet_NaN();
};

/// Supervisor phase, reported every tick.
enum class Phase : std::uint8_t {
  inactive,  ///< no spin-out detected; the driver owns the engine, brakes released
  sync_ia,   ///< synchronizing the inter-axle differential
  sync_iw,   ///< IA locked; synchronizing both inter-wheel differentials
  done,      ///< all three locked
  aborted,   ///< timeout or fault: brakes released, engine back to the driver
};

/// Why a synchronization was aborted (Phase::aborted), or none.
enum class AbortReason : std::uint8_t {
  none,
  timeout,
  wheel_speed_fault,  ///< a wheel-speed signal is non-finite or implausible
  speed_fault,        ///< the vehicle-speed signal is non-finite or implausible
  lock_switch_fault,  ///< a lock did not report engaged when it should have
  actuator_fault,     ///< the wheels do not respond to the commanded torques
  controller_fault,   ///< the controller's solver failed
  /// Not a fault: the spin-out ended, the locks were not forced
  /// (supervisor.spin_gone_time_s); brakes released, engine back to the driver. Reported
  /// with Phase::inactive: the supervisor re-arms for the next spin-out, which clears it.
  spin_gone,
  /// The difference never held the engagement window on the measured wheel speeds, so a
  /// silent lock switch cannot be told (supervisor.window_entry_faults).
  not_synchronized,
};

/// Commands for one tick.
struct EcuOutput {
  /// True while the controller, not the driver, sets the engine torque.
  bool engine_override = false;
  double engine_request_Nm = 0.0;                        ///< transmission-output torque, >= 0
  std::array<double, kDrivenWheels> brake_request_Nm{};  ///< per wheel end, >= 0
  std::array<bool, kDifferentials> lock_request{};
  Phase phase = Phase::inactive;
  AbortReason abort_reason = AbortReason::none;
};

/// Outcome of the controller's step at one tick (EcuDiagnostics::controller_status).
enum class ControllerStatus : std::uint8_t {
  idle,               ///< not asked to command this tick (inactive, done or aborted)
  ok,                 ///< solved; every request strictly inside or exactly at its limits
  saturated,          ///< LQR: the unconstrained law was clipped to the limits
  qp_max_iterations,  ///< QP hit its iteration cap; the (feasible) iterate was used
  qp_failed,          ///< QP not convex or bad data: safe output (brakes 0, engine at its floor)
  bad_input,          ///< non-finite estimate/reference or an empty box: safe output
};

/// What the ECU knew and decided at one tick, for logging (trace.csv est_*, ref_*, req_*).
/// Transformed quantities use the open layout [avg, ia, iw_front, iw_rear]; the ia entries
/// are 0 while the IA is locked.
struct EcuDiagnostics {
  std::array<double, 4> est_omega_radps{};  ///< estimated transformed wheel speeds
  std::array<double, 4> est_force_N{};      ///< estimated transformed tire forces
  double est_speed_mps = 0.0;               ///< estimated vehicle speed
  double est_accel_mps2 = 0.0;              ///< model acceleration 4 F_avg/m − g sin α
  std::array<double, 4> ref_omega_radps{};  ///< references (0 where not controlled)
  double ref_avg_rate_radps2 = 0.0;         ///< d/dt of the average-speed reference (3.72)
  std::array<double, 5> u_min{};            ///< limits given to the controller [u_e, u_b1..4]
  std::array<double, 5> u_max{};
  std::array<double, 5> u_request{};  ///< the controller's answer (0 when idle)
  ControllerStatus controller_status = ControllerStatus::idle;
  int qp_iterations = 0;                ///< QP iterations this tick (MPC/SMC/LQR ff)
  bool estimate_held = false;           ///< estimator skipped a non-finite sample
  bool ia_locked_model = false;         ///< the IA-locked model is in use
  double t_active_s = 0.0;              ///< time since activation (0 while inactive)
  double act_engine_residual_Nm = 0.0;  ///< actuator monitor: delivered − predicted T_e
  double act_brake_residual_Nm = 0.0;   ///< actuator monitor: ΔT − baseline (brakes)
};

}  // namespace difflock::control
