#pragma once
// Tunings and settings of the controller core as the run-time core (difflock::ecu) sees
// them: plain data, no TOML. control/tuning.hpp reads and writes them from the tables
// [supervisor], [lqr], [mpc], [smc], [engine], [monitor] (design time; bad values throw
// difflock::InputError with file, line and key).
//
// Units: wheel speeds rad/s, torques N m (transmission output for the engine).
//
// Weight scaling for this truck (the thesis scaled its grids for confidentiality, §5).
// All weights are relative to R = I on torques in N m and wheel speeds in rad/s. What a
// weight does is set by the model gains b = 1/J_w = 0.02 (rad/s²)/(N m) on a difference and
// the ECU period Ts = 10 ms:
//  - LQR: the feedback bandwidth on a difference is about ‖b‖·√q = 0.028·√q rad/s
//    (‖b‖² = 2/J_w², two opposed brakes). The thesis grid 10⁴..10⁸ gives 2.8..280 rad/s,
//    far beyond what 10 ms sampling plus ~50 ms of brake dead time and lag allow. The grid
//    and the fixed integral weights are therefore scaled by 10⁻² (10²..10⁶, q4 = 10²,
//    q5 = 10⁵, q6 = 10²): mid-grid q = 10⁴ is ~3 rad/s with a well damped integral pair.
//  - MPC (one step, discrete): R weighs the absolute torque, so holding a torque u_hold
//    against the tire forces costs a standing error e ≈ −u_hold/(q·Ts·b) (e.g. 2 kN m of
//    brake on a difference: 10 rad/s at q = 10⁶, 0.1 rad/s at 10⁸); the per-step
//    contraction of an error is Ts²q‖b‖²/(1 + Ts²q‖b‖²), near dead-beat from q ≈ 10⁸ on.
//    The thesis grid 10⁴..10⁸ therefore leaves this truck with offsets of many rad/s (the
//    truck stalls at mid-grid in a development check); the grid is scaled by 10³
//    (10⁷..10¹¹), mid-grid q = 10⁹.
//  - SMC: inside the boundary layer the reaching law (3.75) is a proportional law with
//    bandwidth k/φ. With the thesis's φ = 0.25 rad/s the k grid 5..50 rad/s² would mean
//    20..200 rad/s (unstable at Ts = 10 ms with the brake lag); φ is rescaled to 2.5 rad/s
//    so the same k grid gives 2..20 rad/s in the layer and k rad/s² reaching outside it.
//    Q_SMC = diag(1, 10³, 1) as in Table 4.3. φ = 2.5 is a departure (issue 14 A3):
//    the study's reproduction profile runs Table 4.3's φ = 0.25 (grids printed_smc and
//    bandwidth_smc). effort_eps (DESIGN.md §2) makes the QP strictly convex: cost ε‖u‖² in
//    (rad/s²)²/(N m)² against the residual; 10⁻⁹ means 1 kN m of torque costs as much as a 0.03
//    rad/s² residual on a unit-weight surface.

#include <array>
#include <cstdint>
#include <string_view>

#include "difflock/control/actuator_monitor.hpp"

namespace difflock::control {

/// The thesis's three (lqr, mpc, smc) and the extensions of issue 16, each a name of its own:
/// mpc_act (horizon MPC with the actuator dynamics, mpc_act.hpp), smc_exp (SMC with the
/// exponential reaching law, smc_exp.hpp), alloc (control allocation without online
/// optimization, alloc.hpp). New kinds are appended: the values of the first four are kept.
enum class ControllerKind : std::uint8_t { none, lqr, mpc, smc, mpc_act, smc_exp, alloc };
/// Engine-torque modes (thesis §5.7, DESIGN.md §4).
enum class EngineMode : std::uint8_t {
  zero,         ///< u_e = 0 (pedal released)
  driver_hold,  ///< u_e held at the driver's request just before activation (known, fixed)
  free,         ///< 0 ≤ u_e ≤ engine maximum (the thesis's default)
  limit_only,   ///< 0 ≤ u_e ≤ the driver's current request (the thesis's conclusion)
};
/// Upper engine limit of EngineMode::limit_only. The thesis's conclusion (ch. 6: "the
/// controller usually does not need to increase engine torque beyond the driver's
/// pre-synchronization request") means the request held from before activation; capping
/// at the live request, which the driver model raises during synchronization, is our
/// departure (issue 14 A4).
enum class LimitReference : std::uint8_t {
  held,  ///< the driver's request latched the tick before activation (the thesis's meaning)
  live,  ///< the driver's current request (departure; the library default)
};
/// LQR feedforward (issue 14 A1).
enum class LqrFeedforward : std::uint8_t {
  pinv_saturate,  ///< u_ff = K_FF ṽ, K_FF = −B̃⁺G̃ (3.48), then the whole u clipped (3.50)
  allocated,      ///< the box-constrained cancellation of feedforward.hpp (departure: it
                  ///< makes the LQR constraint-aware, exactly what the thesis says it lacks)
};
/// Which side of the engagement window the difference references take (§3.1.4).
enum class RefSidePolicy : std::uint8_t {
  keep_sign,   ///< each difference keeps the sign it had at activation
  yaw_cancel,  ///< opposite IW signs (the larger IW difference keeps its sign)
};

std::string_view to_string(ControllerKind k) noexcept;
std::string_view to_string(EngineMode m) noexcept;
std::string_view to_string(RefSidePolicy p) noexcept;
std::string_view to_string(LimitReference r) noexcept;
std::string_view to_string(LqrFeedforward f) noexcept;
/// "none" | "lqr" | "mpc" | "smc"; throws InputError at `where` otherwise.
struct SupervisorConfig {
  double omega_controller_radps = 3.0;  ///< activation threshold on any difference
  double omega_lb_radps = 0.2;          ///< engagement window lower bound
  double omega_ub_radps = 1.5;          ///< engagement window upper bound
  double omega_ref_radps = 0.85;        ///< |difference reference|, lb < ref < ub
  double kappa_ref = 0.2;               ///< slip reference of the average speed (3.1)
  double timeout_s = 15.0;              ///< abort when not all locked after this
  RefSidePolicy policy = RefSidePolicy::keep_sign;
  double max_wheel_speed_radps = 250.0;  ///< plausibility bound (|ω| above = fault)
  double max_speed_mps = 60.0;           ///< plausibility bound on the speed signal
  // Plausibility between signals (issue 7 item 2), each held for plausibility_time_s
  // before it aborts, so one noisy sample never does:
  //  - a driven wheel slower than half the vehicle speed minus the margin (ω r < v/2 − m):
  //    a dropped-out sensor (the controller never brakes a wheel towards standstill);
  //  - the vehicle speed above every driven wheel plus the margin (v > max ω r + m): the
  //    driven wheels cannot all be slower than the truck while it is driven (speed bias).
  double plausibility_time_s = 1.0;
  double plausibility_margin_mps = 0.5;
  /// A wheel-speed reading bitwise unchanged this long while the other wheels' mean moved
  /// by more than 1 rad/s is stuck.
  double wheel_stuck_time_s = 0.5;
  /// A lock request held this long without the switch reporting, or a differential whose
  /// estimated difference stays below ω_lb (the wheels turn together) this long without
  /// the switch reporting after its lock could have engaged: the lock switch is faulty.
  double lock_switch_timeout_s = 4.0;
  /// The dog clutch engages only after its request was held this long (the clutch's
  /// t_engage; the simulator sets [clutch]'s unless given). Turning together counts as a
  /// silent lock only after a request was held that long: before, the lock cannot have
  /// engaged, and an open differential whose wheels roll together is no fault.
  double lock_engage_time_s = 0.2;
  // Driver supervision (issue 16 item 3). Departures from the thesis, each off (0 / false)
  // by default and in the study's reproduction profile; the study's departure
  // "driver_supervision" switches all three on (spin_gone_time_s = 1 s, bound 0.5 m/s).
  /// supervisor.spin_gone_time_s: end a synchronization without forcing the locks
  /// (AbortReason::spin_gone) once, for this long without a break, every open
  /// differential's measured difference is below omega_controller_radps, the brakes
  /// do not hold back the side that spun at activation (sign of the estimated difference
  /// then times the brake-torque difference commanded at the previous tick <= 0), and the
  /// measured difference averaged over the clutch's engagement time (first order, time
  /// constant lock_engage_time_s) is below the window (< omega_lb_radps): the wheels no
  /// longer spin out and turn together, so a lock could only be forced. A difference that
  /// keeps coming into the window (loose gravel) is one the clutch can still lock: no
  /// release. The release re-arms: the phase goes back to inactive (reason spin_gone
  /// until the next activation) and the next spin-out starts a new synchronization.
  /// 0: off (the thesis forces all three locks).
  double spin_gone_time_s = 0.0;
  /// supervisor.driver_speed_bound_mps = b: while synchronizing, the ECU keeps its estimated
  /// speed v̂ <= v_d + b through the engine (v_d the estimated speed at activation: the ECU
  /// knows no set speed, and the driver was holding v_d; after a spin_gone release the
  /// smaller of it and the speed at the new activation): a speed governor caps the
  /// engine's upper limit, also below the driver's own request, at the torque that holds
  /// the speed minus a proportional term in the margin to v_d + b predicted over the
  /// engine's dead time and lag (supervisor.hpp, driver_speed_cap_Nm). On the true speed
  /// against the driver's set speed this is v − v_set <= b + 3 σ_v (σ_v the speed sensor's
  /// noise) while the truck at activation is no faster than its set speed; it cannot brake
  /// a truck that speeds up with the engine at 0 (downhill). 0: off (the thesis's limits).
  double driver_speed_bound_mps = 0.0;
  /// supervisor.window_entry_faults: a silent lock switch (lock_switch_fault) needs a
  /// request held while the MEASURED difference stayed inside the window for
  /// lock_engage_time_s (the clutch sees the wheels, not the estimate); without that the
  /// same check ends in AbortReason::not_synchronized. So does a differential that the
  /// current phase synchronizes whose measured difference has not once been inside the
  /// window for lock_switch_timeout_s (it will not lock; the thesis waits for timeout_s).
  /// false: issue 7's check on the estimate alone (a lagging estimate in the window counts).
  bool window_entry_faults = false;
};

struct LqrTuning {
  /// q1 avg, q2 primary difference, q3 secondary differences; q4..q6 their integrals.
  std::array<double, 6> q{1e4, 1e4, 1e4, 1e2, 1e5, 1e2};
  std::array<double, 5> r{1.0, 1.0, 1.0, 1.0, 1.0};  ///< u_e, u_b1..u_b4
  /// Feedforward law; the thesis's is pinv_saturate (key lqr.feedforward).
  LqrFeedforward feedforward = LqrFeedforward::allocated;
  /// Anti-windup clamp of each integral state to ±integral_limit_rads (key
  /// lqr.integral_clamp). Not in the thesis (departure, issue 14 A2): off, the integrals
  /// are unbounded as in (3.42).
  bool integral_clamp = true;
  double integral_limit_rads = 2.0;  ///< the clamp, rad (used only with integral_clamp)
};

struct MpcTuning {
  std::array<double, 3> q{1e9, 1e9, 1e9};  ///< q1 avg, q2 primary, q3 secondary
  std::array<double, 5> r{1.0, 1.0, 1.0, 1.0, 1.0};
};

struct SmcTuning {
  std::array<double, 3> k{27.5, 27.5, 27.5};  ///< reaching gains, rad/s²
  std::array<double, 3> q{1.0, 1e3, 1.0};     ///< Q_SMC
  double phi_radps = 2.5;                     ///< boundary layer
  double effort_eps = 1e-9;                   ///< ε of ε‖u‖²
};

/// SMC with an exponential reaching law (smc_exp.hpp). Shares K, Q, φ and ε of [smc]'s
/// meaning; its own table is [smc_exp].
struct SmcExpTuning {
  std::array<double, 3> k{27.5, 27.5, 27.5};  ///< reaching gains K near the surface, rad/s²
  std::array<double, 3> q{1.0, 1e3, 1.0};     ///< Q_SMC
  double phi_radps = 2.5;                     ///< boundary layer
  double effort_eps = 1e-9;                   ///< ε of ε‖u‖²
  /// Fallaha et al.'s N(s) = δ0 + (1 − δ0) exp(−α |s|^p): the gain K/N(s) grows from K at
  /// the surface to K/δ0 far from it.
  double delta0 = 0.25;
  double alpha_per_radps = 0.4;  ///< α (with p = 1: 1/α = 2.5 rad/s is the transition)
  double p = 1.0;
  /// Proportional term −λ s of the reaching law (Gao & Hung's exponential law; thesis
  /// §5.5.1's "term proportional to the sliding surface"), 1/s.
  double lambda_per_s = 0.0;
};

/// Control allocation (alloc.hpp): a desired rate of every transformed speed from a
/// proportional law, distributed to engine and brakes by a fixed weighted pseudo-inverse
/// with saturation redistribution.
struct AllocTuning {
  /// Closed-loop bandwidth of the average, the primary and the secondary differences, rad/s.
  std::array<double, 3> bandwidth_radps{2.0, 10.0, 10.0};
  /// Allocation weights W of ‖u‖²_W: engine, brakes (a brake torque costs as much as
  /// w_brake/w_engine times the engine torque).
  double w_engine = 1.0;
  double w_brake = 1.0;
  /// Priority of the rates where the free inputs cannot reach them all (saturation): the
  /// allocation minimizes ‖Q^{1/2} (B̃_F u_F − v)‖² before ‖u_F‖²_W, Q = diag(map(q)) over
  /// [avg, primary, secondary] (keys alloc.q1..q3). The thesis's priority of Table 4.3
  /// (Q_SMC = diag(1, 10³, 1)): the primary difference before the average. Where v is
  /// reachable Q changes nothing (the exact minimum-norm solution).
  std::array<double, 3> q{1.0, 1e3, 1.0};
};

/// Horizon MPC on the model with the actuator dynamics (mpc_act.hpp).
struct MpcActTuning {
  std::array<double, 3> q{10.0, 1e4, 1e4};  ///< q1 avg, q2 primary, q3 secondary (mpc_act.hpp)
  std::array<double, 5> r_move{1e-2, 1e-2, 1e-2, 1e-2, 1e-2};  ///< on request moves ΔU
  double effort_eps = 1e-6;             ///< ε on ‖U‖² (least effort, uniqueness)
  int horizon = 20;                     ///< prediction horizon, ECU ticks
  std::array<int, 3> blocks{1, 3, 16};  ///< move blocks, ticks (sum = horizon)
};

/// What the ECU knows of its actuators, per channel (engine, brakes): dead time, first-order
/// lag and rate limit. Set by the integrator (the simulator: from [truck]), like the
/// actuator monitor's nominal response; used by the actuator-aware controllers.
struct ActuatorModel {
  double engine_dead_time_s = 0.020;
  double engine_lag_s = 0.120;
  double engine_rate_limit_Nm_per_s = 0.0;  ///< 0: none
  double brake_dead_time_s = 0.010;
  double brake_lag_s = 0.030;
  double brake_rate_limit_Nm_per_s = 200000.0;  ///< 0: none
};

struct EngineConfig {
  EngineMode mode = EngineMode::free;
  /// The cap of limit_only (key engine.limit_reference); the thesis's meaning is held.
  LimitReference limit_reference = LimitReference::live;
};

/// Everything of the controller core that a config file tunes.
struct ControlConfig {
  ControllerKind controller = ControllerKind::smc;
  SupervisorConfig supervisor;
  LqrTuning lqr;
  MpcTuning mpc;
  SmcTuning smc;
  MpcActTuning mpc_act;
  SmcExpTuning smc_exp;
  AllocTuning alloc;
  ActuatorModel actuators;  ///< not a tuning: the integrator sets it (see ActuatorModel)
  EngineConfig engine;
  /// Actuator-monitor thresholds from [monitor]. Its nominal actuator response (dead times,
  /// lags) is not a tuning: the integrator sets it from what the ECU knows of its actuators.
  ActuatorMonitorConfig monitor;
};

}  // namespace difflock::control
