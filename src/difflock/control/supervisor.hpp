#pragma once
// Lock supervisor (thesis §3.1.1, §3.1.4; DESIGN.md §4): activation, lock sequence, lock
// requests, references and abort. Run time: step() is noexcept and allocation-free.
//
// Differences (open layout): ia = (ω1 + ω2 − ω3 − ω4)/2, iw_front = ω1 − ω2,
// iw_rear = ω3 − ω4 (rad/s).
//  - inactive: activates when any measured difference of an unlocked differential exceeds
//    omega_controller in magnitude. Goes to sync_ia, or straight to sync_iw when the IA is
//    already locked. The driver's request of the tick before activation is latched for the
//    driver-hold engine mode.
//  - sync_ia: IA lock requested while |estimated ia difference| is inside the window
//    (ω_lb, ω_ub); when the IA switch reports engaged -> sync_iw.
//  - sync_iw: each not yet engaged IW lock requested while its difference is inside the
//    window; both engaged -> done. An IW that engages first gets reference 0 (its model
//    state is then held at 0 by the lock).
//  - done / aborted: latched until reset(); brakes released, engine back to the driver.
//    Lock requests of differentials that are engaged stay set (never unlock under load);
//    pending ones are withdrawn.
// Abort reasons: timeout (t − t_start > timeout_s while synchronizing), wheel_speed_fault /
// speed_fault (non-finite or |value| above the plausibility bound; checked every tick, also
// while inactive; and the plausibility checks between signals of SupervisorConfig: a wheel
// far slower than the truck, a stuck wheel reading, a speed above every driven wheel),
// lock_switch_fault (a request held for lock_switch_timeout_s without the switch
// reporting, or a differential turning together for lock_switch_timeout_s after a request
// was held lock_engage_time_s, long enough for the clutch to engage, with the switch
// silent), actuator_fault (from the ECU's actuator monitor), controller_fault (reported by the
// caller through abort()). Driver supervision (SupervisorConfig, off in the thesis): spin_gone
// (the spin-out ended; the locks are not forced; not latched: back to inactive with this
// reason until the next activation), not_synchronized (the lock-switch check fired but the
// measured difference never held the window).
//
// References (3.1)/(3.71): ω_avg_ref = (1 + κ_ref) v̂ / r with rate (1 + κ_ref) a / r (3.72);
// each difference reference is ±omega_ref on the side chosen by the policy at activation:
// keep_sign (the sign of the estimated difference then; + for an exact zero) or yaw_cancel
// (IA keeps its sign; the larger IW difference keeps its sign, the other IW takes the
// opposite one, so the two axles' yaw moments oppose).

#include <Eigen/Core>
#include <array>

#include "difflock/control/ecu_io.hpp"
#include "difflock/control/tuning_types.hpp"

namespace difflock::control {

struct SupervisorInput {
  double t_s = 0.0;
  std::array<double, kDrivenWheels> wheel_speed_radps{};
  double speed_mps = 0.0;
  std::array<bool, kDifferentials> lock_engaged{};
  double driver_engine_request_Nm = 0.0;
  Eigen::Vector4d est_omega = Eigen::Vector4d::Zero();  ///< [avg, ia, iwf, iwr]
  double est_speed_mps = 0.0;
  double est_accel_mps2 = 0.0;
  /// Brake requests the ECU commanded at the previous tick (spin_gone_time_s).
  std::array<double, kDrivenWheels> brake_command_Nm{};
};

struct SupervisorOutput {
  Phase phase = Phase::inactive;
  AbortReason abort_reason = AbortReason::none;
  bool controlling = false;  ///< sync_ia or sync_iw: the controller commands this tick
  std::array<bool, kDifferentials> lock_request{};
  Eigen::Vector4d ref = Eigen::Vector4d::Zero();  ///< [avg, ia, iwf, iwr]
  double ref_avg_rate = 0.0;
  double t_active_s = 0.0;
  double driver_hold_Nm = 0.0;    ///< driver's request latched just before activation
  double driver_speed_mps = 0.0;  ///< estimated speed at activation (driver_speed_bound_mps)
};

/// supervisor.driver_speed_bound_mps: the ECU's speed governor on its engine limit (a
/// departure, off in the thesis). The constants come from the calibration the ECU already
/// holds (the monitor's model row of the average wheel speed, the engine's nominal dead time
/// and lag, the truck's mass, gravity and wheel radius), so it has no key of its own.
/// With the wheels rolling at a constant slip (ω̇_avg = v̇ / r), ω̇_avg = b_e T_e + b_b ΣT_b
/// + g_avg F_avg and m v̇ = 4 F_avg − m g sin α give the rolling model
///     a_roll = (b_e T_e + b_b ΣT_b + (g_avg m / 4) g sin α) / (1 / r − g_avg m / 4).
struct SpeedGovernor {
  double accel_per_engine_Nm = 0.0;  ///< k_e = b_e / den, m/s² per N m (> 0)
  double accel_per_brake_Nm = 0.0;   ///< k_b = b_b / den, m/s² per N m (< 0)
  double accel_per_sin_grade = 0.0;  ///< (g_avg m / 4) g / den, m/s² (< 0)
  /// τ' = engine dead time + engine lag + one ECU period (the request of this tick is held
  /// over the next one), s: a torque request cut to the holding torque now still lets the
  /// speed rise by a · τ' (exactly a (d + τ) for a dead time d then a first-order lag τ).
  double lead_s = 0.0;
  /// Speed-loop time constant T_g = 4 τ': the loop k_e / (s (1 + τ' s)) closed by
  /// 1 / (k_e T_g) is critically damped (s² τ' + s + 1 / T_g, double root −1 / (2 τ')).
  double time_constant_s = 0.0;
};

/// The governor's upper engine limit this tick, N m (≥ 0), for v_excess = v̂ − v_d (v_d the
/// estimated speed at activation, SupervisorOutput::driver_speed_mps), the estimator's
/// acceleration a_est (est_accel_mps2), the delivered engine torque T_e, the brake torques
/// commanded at the previous tick ΣT_b and the grade α:
///     a      = max(a_est, a_roll)                         (the faster of the two)
///     T_hold = min(T_e − a_est / k_e, T_e − a_roll / k_e)  (the torque that holds the speed)
///     v_pred = v_excess + max(a, 0) τ'                     (where the speed ends if cut now)
///     cap    = T_hold + (b − v_pred) / (k_e T_g)           (proportional in the margin)
/// so the ECU's request does not carry the estimated speed above v_d + b through the
/// engine, also when the driver's own request would (the driver's integrator winds up
/// against the controller's brakes). The estimator's acceleration lags a tire force that
/// comes back (its forces are random walks), the rolling model overstates it while wheels
/// spin: taking the faster of the two errs toward less torque. It cannot slow a truck that
/// accelerates with the engine at 0 (a downhill steeper than the drag): that needs the
/// brakes, which the controller owns. A non-finite input gives 0 (engine released).
double driver_speed_cap_Nm(const SpeedGovernor& g, double bound_mps, double v_excess_mps,
                           double accel_mps2, double engine_torque_Nm, double brake_sum_Nm,
                           double grade_rad) noexcept;

class Supervisor {
 public:
  /// Throws InputError for an inconsistent config, std::invalid_argument for r <= 0.
  Supervisor(const SupervisorConfig& config, double wheel_radius_m);
  /// Run time (difflock::ecu): from calibration data, trusted as they are (never throws;
  /// control::validate_calibration checks data from outside).
  struct Trusted {};
  Supervisor(const SupervisorConfig& config, double wheel_radius_m, Trusted) noexcept;

  void step(const SupervisorInput& in, SupervisorOutput& out) noexcept;
  /// Latches Phase::aborted with `reason` (e.g. a controller fault found after step()).
  void abort(AbortReason reason, const SupervisorInput& in, SupervisorOutput& out) noexcept;
  void reset() noexcept;

  Phase phase() const noexcept { return phase_; }
  const SupervisorConfig& config() const noexcept { return cfg_; }

 private:
  void latch_signs(const Eigen::Vector4d& est) noexcept;
  /// Plausibility between signals; returns the fault found this tick (or none).
  AbortReason check_plausibility(const SupervisorInput& in) noexcept;
  /// Lock-switch supervision after the outputs of this tick are known: lock_switch_fault,
  /// not_synchronized (window_entry_faults, never in the measured window) or none.
  AbortReason lock_switch_silent(const SupervisorInput& in, const SupervisorOutput& out,
                                 const std::array<double, kDifferentials>& diff) noexcept;
  /// spin_gone_time_s: true once the spin-out has been gone for that long.
  bool spin_gone(const SupervisorInput& in,
                 const std::array<double, kDifferentials>& diff) noexcept;
  /// The spin_gone release: back to inactive (reason spin_gone until the next activation),
  /// the per-synchronization timers cleared.
  void rearm() noexcept;
  void fill_outputs(const SupervisorInput& in, SupervisorOutput& out) const noexcept;
  bool in_window(double diff) const noexcept;

  SupervisorConfig cfg_;
  double r_m_;
  Phase phase_ = Phase::inactive;
  AbortReason reason_ = AbortReason::none;
  double t_start_s_ = 0.0;
  double last_driver_request_Nm_ = 0.0;
  double driver_hold_Nm_ = 0.0;
  bool have_last_driver_ = false;
  std::array<double, kDifferentials> sign_{1.0, 1.0, 1.0};
  // Plausibility timers: start time of the current run of implausible ticks, or NaN.
  std::array<double, kDrivenWheels> wheel_low_since_s_{};
  std::array<double, kDrivenWheels> wheel_last_{};
  std::array<double, kDrivenWheels> wheel_same_since_s_{};
  std::array<double, kDrivenWheels> others_at_same_{};
  double speed_high_since_s_ = 0.0;
  std::array<double, kDifferentials> requested_since_s_{};
  std::array<double, kDifferentials> coupled_since_s_{};
  std::array<bool, kDifferentials> could_have_engaged_{};
  // Driver supervision (issue 16 item 3).
  std::array<double, kDifferentials> spin_sign_{1.0, 1.0, 1.0};  ///< est. sign at activation
  double spin_gone_since_s_ = 0.0;
  std::array<double, kDifferentials> diff_lp_{};  ///< measured differences, averaged (spin_gone)
  double diff_lp_t_s_ = 0.0;                      ///< time of diff_lp_ (NaN: not started)
  double driver_speed_mps_ = 0.0;
  std::array<double, kDifferentials> meas_window_since_s_{};  ///< requested, measured in window
  std::array<bool, kDifferentials> meas_window_held_{};       ///< ... for lock_engage_time_s
  std::array<bool, kDifferentials> entered_{};  ///< measured in the window in this phase
  double phase_start_s_ = 0.0;
  Phase last_phase_ = Phase::inactive;
  bool have_last_wheels_ = false;
};

}  // namespace difflock::control
