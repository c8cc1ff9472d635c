#pragma once
// Tire-force estimator (thesis §3.2): a steady-state Kalman filter on the transformed
// wheel speeds, the vehicle speed and random-walk transformed tire forces, with one model
// per IA configuration and warm switching between them (§3.2.2.5).
//
// States (3.22) open, n = 4:   x = [ω_avg, ω_ia, ω_iwf, ω_iwr, v, F_avg, F_ia, F_iwf, F_iwr]
//        (3.27) IA locked, n = 3: x = [ω_avg, ω_iwf, ω_iwr, v, F_avg, F_iwf, F_iwr]
// Model:  d/dt ω̃ = B_t u + G_t F̃,   m dv/dt = 4 F_avg − m g sin α,   d/dt F̃ = 0 (+ noise)
// Measurements (3.26): y = [ω_1..ω_4, v] = [W ω̃; v].
// Known inputs: u = [T_e, T_b1..T_b4] (N m, the torques applied over the last period) and
// the grade α. The grade enters only as the known acceleration g·sin α, so the model stays
// linear in the states with the exact sine; the small-angle form of (3.24) buys nothing
// (and is 0.17 % off at 10 % grade). Resistive forces are neglected as in (3.24).
//
// Gains: the continuous steady-state gain L = P Cᵀ R⁻¹ from the filter CARE (3.6)
// (linalg::kalman_gain) with the Table 4.1 noise intensities, one per configuration.
// Discrete implementation at the ECU period Ts: the continuous observer
//     d/dt x̂ = (A − L C) x̂ + B u + L y
// is discretized exactly with u held over the period (ZOH, as the actuators hold it) and y
// interpolated linearly between the samples y_{k−1} and y_k (first-order hold), both read
// off linalg::c2d of an augmented system:
//     x̂_k = Φ x̂_{k−1} + Γ_u [u_{k−1}; g sin α_k] + Γ_0 y_{k−1} + Γ_1 y_k,  Φ = e^{(A − L C) Ts}.
// Φ's eigenvalues are e^{λ Ts} of the stable continuous observer, so the discrete error
// dynamics are stable for every Ts (the constructor checks the spectral radius < 1); an
// Euler/predictor-corrector use of the continuous L would instead go unstable once
// ‖L C‖·Ts is large, which the 10⁸ force intensities of Table 4.1 make likely. With the
// model's Ã = 0 and held torques the true wheel speeds are piecewise linear, so the
// first-order hold is exact: on the model the discrete filter reproduces the continuous
// Kalman–Bucy filter at the samples (no lag or lead of Ts/2 as a held y would give). The
// estimate returned at tick k contains y_k and refers to t_k.
//
// Switching on the IA lock-engaged switch (§3.2.2.5): open → locked drops ω_ia and F_ia and
// carries every other state; locked → open appends both at zero. With steady-state gains
// there is no covariance to carry.
//
// Covariance: the gains are steady-state, so the filter's error covariance is the constant
// P of the filter CARE (A P + P Aᵀ − P Cᵀ Rn⁻¹ C P + Qn = 0), not a quantity propagated per
// tick. The constructor checks that P (per configuration) is finite, symmetric to
// kCovarianceSymmetryTolerance and positive definite (fixed-size Cholesky), and throws
// otherwise; with invariants enabled (common/invariant.hpp) update() re-checks the P of
// the active configuration and that the state stays finite, every tick.
//
// Force model option (issue 16; OFF by default, EstimatorTuning::force_model):
//  - random_walk (the thesis): d/dt F̃ = w_F, above.
//  - integrated_random_walk: every transformed force gets a rate state, d/dt F̃ = Ḟ̃ + w_F,
//    d/dt Ḟ̃ = w_Ḟ (intensity q_force_rate, N²/s³). Why: the plant's tire force is the
//    output of the contact patch's first-order relaxation (plant/tire.hpp), so it is a
//    continuous signal with a rate; a random walk has no rate, so the filter meets a force
//    ramp F = a t with the steady error a·√2/ω_n (≈ 95 ms · a for the iw channels of Table
//    4.1: ω_n = (g² q_force / R)^¼ ≈ 15 rad/s with g = r/J_w, R = 2 r_wheel). With a rate
//    state the ramp error is zero (one more integrator in the error loop), which is where
//    the lag on gravel comes from. It nests the thesis model: q_force_rate → 0 gives the
//    random-walk filter back. States: open 13 = [ω̃(4), v, F̃(4), Ḟ̃(4)], IA locked
//    10 = [ω̃(3), v, F̃(3), Ḟ̃(3)]; the first 2n + 1 have the thesis layout, the warm switch
//    drops/appends F_ia's rate with F_ia. The same CARE, gain and FOH discretization.
//    Rejected: forces driven by a linear slip/relaxation model, dF/dt = C_x (r ω − v) −
//    (v/σ) F: exact only below the force peak, while synchronization happens with a wheel
//    spinning past it (there the model would predict forces µ F_z cannot give), and σ, v
//    make it speed- and µ-scheduled.
//
// Brake input option (issue 16; OFF by default, EstimatorTuning::brake_input):
//  - request (the thesis): the known brake torques are the ECU's requests of the last tick,
//    taken as applied at once.
//  - actuator_model: the requests pass through the ECU's nominal brake actuator (dead time,
//    first-order lag, rate limit: the [actuators] response mpc_act and the actuator monitor
//    also use) simulated at Ts/kBrakeSubsteps, and the estimator takes the model's mean
//    torque over the period. Why: a request the brake has not delivered yet acts on the
//    wheel like a tire force of (request − delivered)/r that the estimator has to explain;
//    a slow filter smooths it, a faster one (integrated_random_walk) follows it, and a
//    controller compensating the estimate closes a loop through the actuator lag.
//
// Run time: update() is noexcept and allocation-free (fixed-size storage). A non-finite
// measurement or input skips the update and reports EstimatorStatus::held, and so does a
// finite one beyond kEstimatorMaxMagnitude (e.g. a wheel speed of 1e308: accepted, it would
// push the state so close to the double range that every later update overflows), and as
// a backstop any update whose result is not finite: the estimate always stays finite.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "difflock/estimation/model.hpp"

namespace difflock::estimation {

/// Largest |sample| (rad/s, m/s, N m) update() accepts; anything above is no physical
/// signal of a truck (10¹² rad/s, N m) and is held like NaN, so the state stays many
/// orders of magnitude inside the double range (the gains are far below 10¹⁰⁰).
inline constexpr double kEstimatorMaxMagnitude = 1e12;

/// Relative symmetry tolerance of the covariance: max|P − Pᵀ| ≤ tol · max|P|. The CARE
/// returns a symmetrized P, so anything beyond rounding means corrupted storage.
inline constexpr double kCovarianceSymmetryTolerance = 1e-12;

/// True when P is finite, symmetric to `rel_tol` (see kCovarianceSymmetryTolerance) and
/// positive definite (Cholesky of its symmetric part succeeds). Fixed sizes: no allocation.
template <int NS>
bool covariance_ok(const Eigen::Matrix<double, NS, NS>& P, double rel_tol) noexcept {
  if (!P.allFinite()) return false;
  const double scale = P.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > rel_tol * scale) return false;
  const Eigen::Matrix<double, NS, NS> S = 0.5 * (P + P.transpose());
  const Eigen::LLT<Eigen::Matrix<double, NS, NS>> llt(S);
  return llt.info() == Eigen::Success;
}

/// The tire-force model of the estimator (see the header comment).
enum class ForceModel : std::uint8_t {
  random_walk,             ///< the thesis (3.22): d/dt F̃ = noise
  integrated_random_walk,  ///< force and force-rate states: d/dt Ḟ̃ = noise
};

/// What the estimator takes as the applied brake torques (see the header comment).
enum class BrakeInput : std::uint8_t {
  request,         ///< the thesis: the last requests, applied at once
  actuator_model,  ///< the requests through the nominal brake actuator
};

/// Sub-steps per ECU period of the nominal brake actuator model; dead times are rounded to
/// Ts/kBrakeSubsteps. Most dead time: 16 ECU periods (the actuator monitor's limit).
inline constexpr int kBrakeSubsteps = 10;
inline constexpr int kBrakeMaxDelayTicks = 16;

/// Noise intensities (Table 4.1): process Q_KF per state, measurement R_KF per sensor.
/// Units: (rad/s)²/s, (m/s)²/s, N²/s for Q; (rad/s)², (m/s)² for R. The ia entries are
/// unused when the IA is locked.
struct EstimatorTuning {
  std::array<double, 4> q_omega{1.0, 1.0, 1.0, 0.1};  ///< avg, ia, iw_front, iw_rear
  double q_speed = 0.1;
  std::array<double, 4> q_force{1e6, 1e8, 1e8, 1e8};  ///< avg, ia, iw_front, iw_rear
  std::array<double, 4> r_wheel{0.1, 0.1, 0.1, 0.1};  ///< wheels 1..4
  double r_speed = 1e-3;
  /// Option (not the thesis): the force model; random_walk reproduces the thesis.
  ForceModel force_model = ForceModel::random_walk;
  /// Force-rate intensities (N²/s³) of integrated_random_walk, avg, ia, iw_front, iw_rear
  /// (unused by random_walk). Defaults: the rate noise alone would give the force channel
  /// the thesis filter's bandwidth, ω_n³ = ω_n(RW)³ with ω_n⁶ = g² q_rate / R for the triple
  /// integrator ω̃ ← F̃ ← Ḟ̃, i.e. q_rate = q_force^{3/2} |g| / √R: avg g = 4r/(J_e N² + 4J_w),
  /// R = r_wheel/4; ia g = r/J_w, R = r_wheel; iw g = r/J_w, R = 2 r_wheel (default truck,
  /// Table 4.1). Not tuned on any run.
  std::array<double, 4> q_force_rate{2.7e7, 3.2e10, 2.2e10, 2.2e10};
  /// Option (not the thesis): the brake input; request reproduces the thesis.
  BrakeInput brake_input = BrakeInput::request;
  /// The nominal brake actuator of actuator_model (not [estimator] keys: the ECU design
  /// copies ControlConfig::actuators, the truck's response in the simulator). Dead time in
  /// [0, kBrakeMaxDelayTicks·Ts], lag > 0 s, rate limit ≥ 0 N m/s (0: none).
  double brake_dead_time_s = 0.010;
  double brake_lag_s = 0.030;
  double brake_rate_limit_Nm_per_s = 200000.0;
};

enum class EstimatorStatus : std::uint8_t {
  ok,           ///< updated with the new measurement
  initialized,  ///< first sample: states set from the measurement, forces at equilibrium
  switched,     ///< the IA configuration changed this tick (warm switch), then updated
  held,         ///< non-finite measurement or input: estimate held, not updated
};

/// The estimate in the open 4-state layout (the ia entries are 0 while the IA is locked).
struct TireForceEstimate {
  Eigen::Vector4d omega = Eigen::Vector4d::Zero();  ///< ω̃ [avg, ia, iw_front, iw_rear], rad/s
  Eigen::Vector4d force = Eigen::Vector4d::Zero();  ///< F̃ [avg, ia, iw_front, iw_rear], N
  /// d/dt F̃ (N/s): the rate states of integrated_random_walk, 0 with random_walk.
  Eigen::Vector4d force_rate_Nps = Eigen::Vector4d::Zero();
  double speed_mps = 0.0;   ///< v
  double accel_mps2 = 0.0;  ///< model acceleration 4 F_avg / m − g sin α (for (3.72))
  bool ia_locked = false;
};

/// Discrete observer of one configuration with NS = 2n + 1 states.
template <int NS>
struct DiscreteObserver {
  static constexpr int kKnown = kInputs + 1;  // torques + g·sin α
  static constexpr int kMeas = kWheels + 1;   // wheel speeds + v
  Eigen::Matrix<double, NS, NS> Phi = Eigen::Matrix<double, NS, NS>::Zero();
  Eigen::Matrix<double, NS, kKnown> Gamma_u = Eigen::Matrix<double, NS, kKnown>::Zero();
  Eigen::Matrix<double, NS, kMeas> Gamma_y0 =
      Eigen::Matrix<double, NS, kMeas>::Zero();  ///< on y_{k−1}
  Eigen::Matrix<double, NS, kMeas> Gamma_y1 = Eigen::Matrix<double, NS, kMeas>::Zero();  ///< on y_k
};

/// State counts: random walk 2n + 1, integrated random walk 3n + 1.
inline constexpr int kOpenNsRw = 2 * kOpenStates + 1;       // 9
inline constexpr int kLockedNsRw = 2 * kLockedStates + 1;   // 7
inline constexpr int kOpenNsIrw = 3 * kOpenStates + 1;      // 13
inline constexpr int kLockedNsIrw = 3 * kLockedStates + 1;  // 10

/// What the run-time estimator is built from (control/calibration.hpp): the discrete
/// observers and steady-state covariances of both configurations. Only the observers of
/// `force_model` are meaningful (and serialized); the others stay zero. The random-walk
/// ones keep their own fixed-size storage so the thesis update is the same computation
/// as before the option existed (bit for bit).
struct EstimatorCalibration {
  ForceModel force_model = ForceModel::random_walk;
  Eigen::Matrix4d T = Eigen::Matrix4d::Zero();  ///< open transform, wheel -> transformed
  DiscreteObserver<kOpenNsRw> open{};
  DiscreteObserver<kLockedNsRw> locked{};
  Eigen::Matrix<double, kOpenNsRw, kOpenNsRw> P_open =
      Eigen::Matrix<double, kOpenNsRw, kOpenNsRw>::Zero();
  Eigen::Matrix<double, kLockedNsRw, kLockedNsRw> P_locked =
      Eigen::Matrix<double, kLockedNsRw, kLockedNsRw>::Zero();
  DiscreteObserver<kOpenNsIrw> open_irw{};
  DiscreteObserver<kLockedNsIrw> locked_irw{};
  Eigen::Matrix<double, kOpenNsIrw, kOpenNsIrw> P_open_irw =
      Eigen::Matrix<double, kOpenNsIrw, kOpenNsIrw>::Zero();
  Eigen::Matrix<double, kLockedNsIrw, kLockedNsIrw> P_locked_irw =
      Eigen::Matrix<double, kLockedNsIrw, kLockedNsIrw>::Zero();
  /// actuator_model only (serialized only then): dead time in sub-steps of Ts/kBrakeSubsteps
  /// (0..kBrakeSubsteps·kBrakeMaxDelayTicks), lag factor 1 − exp(−Ts/(kBrakeSubsteps·lag))
  /// in (0, 1], largest change per sub-step (N m, 0: none).
  BrakeInput brake_input = BrakeInput::request;
  int brake_delay_substeps = 0;
  double brake_alpha = 1.0;
  double brake_max_change_Nm = 0.0;
};

/// Design-time data of one configuration, kept for tests and analysis.
struct EstimatorDesign {
  Eigen::MatrixXd A, B, C, Qn, Rn;              ///< continuous model (B: [u, g sin α])
  Eigen::MatrixXd L;                            ///< continuous steady-state gain
  Eigen::MatrixXd P;                            ///< steady-state error covariance (CARE)
  Eigen::MatrixXd Phi;                          ///< observer transition
  Eigen::MatrixXd Gamma_u, Gamma_y0, Gamma_y1;  ///< see the header comment
  double spectral_radius = 0.0;                 ///< of Phi
};

class TireForceEstimator {
 public:
  static constexpr int kOpenNs = kOpenNsRw;      // 9 (random walk)
  static constexpr int kLockedNs = kLockedNsRw;  // 7

  /// Builds both configurations. Throws std::invalid_argument / std::runtime_error on bad
  /// models, parameters or tuning, an unsolvable filter CARE, or an unstable observer.
  TireForceEstimator(const TransformedModel& open, const TransformedModel& locked,
                     const VehicleParams& params, const EstimatorTuning& tuning, double Ts_s);
  /// Run time (difflock::ecu): from a calibration (the data of calibration() of a designed
  /// estimator) and the truck's mass and gravity. Never throws, never allocates; the data
  /// are trusted (control::validate_calibration checks data from outside).
  TireForceEstimator(const EstimatorCalibration& calibration, double mass_kg,
                     double gravity_mps2) noexcept;
  /// The run-time data of this estimator (what the calibration constructor takes).
  EstimatorCalibration calibration() const noexcept;

  /// One tick: y = [ω_1..ω_4, v] (rad/s, m/s) measured at t_k, u = torques applied over
  /// (t_{k−1}, t_k] (N m), grade α (rad), the IA lock-engaged switch.
  EstimatorStatus update(const Eigen::Matrix<double, kWheels + 1, 1>& y,
                         const Eigen::Matrix<double, kInputs, 1>& u_applied, double grade_rad,
                         bool ia_locked) noexcept;
  /// Forgets the state; the next update() initializes from its measurement.
  void reset() noexcept { initialized_ = false; }

  const TireForceEstimate& estimate() const noexcept { return est_; }
  ForceModel force_model() const noexcept { return force_model_; }
  /// The brake torques (N m, wheels 1..4) the last update took as applied.
  const Eigen::Vector4d& brake_input_Nm() const noexcept { return brake_used_; }
  bool initialized() const noexcept { return initialized_; }
  const EstimatorDesign& design(bool ia_locked) const noexcept {
    return ia_locked ? design_locked_ : design_open_;
  }
  /// Steady-state error covariances (fixed size; the ones the run-time invariant checks).
  /// Random walk; zero when force_model() is integrated_random_walk.
  const Eigen::Matrix<double, kOpenNs, kOpenNs>& covariance_open() const noexcept {
    return P_open_;
  }
  const Eigen::Matrix<double, kLockedNs, kLockedNs>& covariance_locked() const noexcept {
    return P_locked_;
  }
  /// Integrated random walk; zero when force_model() is random_walk.
  const Eigen::Matrix<double, kOpenNsIrw, kOpenNsIrw>& covariance_open_irw() const noexcept {
    return P_open_irw_;
  }
  const Eigen::Matrix<double, kLockedNsIrw, kLockedNsIrw>& covariance_locked_irw() const noexcept {
    return P_locked_irw_;
  }

 private:
  void initialize(const Eigen::Matrix<double, kWheels + 1, 1>& y, double grade_accel,
                  bool ia_locked) noexcept;
  void publish(double grade_accel) noexcept;
  /// Per-tick invariants (no-op unless enabled): finite state and estimate, P SPD.
  void check_invariants() const noexcept;

  /// One observer step of the active model (same expression for every size).
  template <int NS>
  static bool step(const DiscreteObserver<NS>& o, Eigen::Matrix<double, NS, 1>& x,
                   const Eigen::Matrix<double, kInputs + 1, 1>& known,
                   const Eigen::Matrix<double, kWheels + 1, 1>& y_prev,
                   const Eigen::Matrix<double, kWheels + 1, 1>& y, int f_avg_index,
                   double mass_kg) noexcept;
  /// actuator_model: pushes this tick's requests and returns the model's mean torque over
  /// the period (allocation-free, fixed ring of requests).
  Eigen::Vector4d brake_model_step(const Eigen::Vector4d& request) noexcept;
  void clear_brake_model() noexcept;
  void switch_rw(bool to_locked) noexcept;
  void switch_irw(bool to_locked) noexcept;

  ForceModel force_model_ = ForceModel::random_walk;
  double mass_kg_;
  double gravity_;
  Eigen::Matrix4d T_;  // full open transform (wheel → transformed)
  DiscreteObserver<kOpenNs> open_;
  DiscreteObserver<kLockedNs> locked_;
  Eigen::Matrix<double, kOpenNs, kOpenNs> P_open_ = Eigen::Matrix<double, kOpenNs, kOpenNs>::Zero();
  Eigen::Matrix<double, kLockedNs, kLockedNs> P_locked_ =
      Eigen::Matrix<double, kLockedNs, kLockedNs>::Zero();
  Eigen::Matrix<double, kOpenNs, 1> x_open_ = Eigen::Matrix<double, kOpenNs, 1>::Zero();
  Eigen::Matrix<double, kLockedNs, 1> x_locked_ = Eigen::Matrix<double, kLockedNs, 1>::Zero();
  BrakeInput brake_input_ = BrakeInput::request;
  int brake_delay_substeps_ = 0;
  double brake_alpha_ = 1.0;
  double brake_max_change_Nm_ = 0.0;
  std::array<Eigen::Vector4d, kBrakeMaxDelayTicks + 2> brake_ring_{};  // requests per tick
  int brake_head_ = 0;                                                 // slot of the newest request
  Eigen::Vector4d brake_out_ = Eigen::Vector4d::Zero();                // model output now
  Eigen::Vector4d brake_used_ = Eigen::Vector4d::Zero();
  DiscreteObserver<kOpenNsIrw> open_irw_;
  DiscreteObserver<kLockedNsIrw> locked_irw_;
  Eigen::Matrix<double, kOpenNsIrw, kOpenNsIrw> P_open_irw_ =
      Eigen::Matrix<double, kOpenNsIrw, kOpenNsIrw>::Zero();
  Eigen::Matrix<double, kLockedNsIrw, kLockedNsIrw> P_locked_irw_ =
      Eigen::Matrix<double, kLockedNsIrw, kLockedNsIrw>::Zero();
  Eigen::Matrix<double, kOpenNsIrw, 1> xi_open_ = Eigen::Matrix<double, kOpenNsIrw, 1>::Zero();
  Eigen::Matrix<double, kLockedNsIrw, 1> xi_locked_ =
      Eigen::Matrix<double, kLockedNsIrw, 1>::Zero();
  Eigen::Matrix<double, kWheels + 1, 1> y_prev_ = Eigen::Matrix<double, kWheels + 1, 1>::Zero();
  bool ia_locked_ = false;
  bool initialized_ = false;
  TireForceEstimate est_;
  EstimatorDesign design_open_, design_locked_;
};

}  // namespace difflock::estimation
