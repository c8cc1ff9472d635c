#pragma once
// The calibration: everything the ECU needs at run time, as plain, versioned data.
//
// Design time (config reading, the CARE/LQR/Kalman gains, discretization, condensed QP
// matrices) ends in a Calibration (control::calibrate, ecu.hpp); the run-time core
// (difflock::ecu) is constructed from one and never computes a gain itself. The simulator
// takes the same path (calibrate, then construct), so what is simulated is what is
// exported: `difflock calibrate` writes it as JSON (control/calibration_json.hpp documents
// the format and validates it), the C API (difflock/ecu.h) and the FMU read it back.
//
// Sizes are fixed (the 6x4: 4 open / 3 IA-locked transformed states, 5 inputs), units SI
// as in the structs each part mirrors (estimation/tire_force_kf.hpp, control/lqr.hpp, ...).
// The construction from a calibration neither throws nor allocates; it trusts the data, so
// data from outside goes through validate_calibration (calibration_json.hpp) first.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "difflock/control/actuator_monitor.hpp"
#include "difflock/control/tuning_types.hpp"
#include "difflock/estimation/model.hpp"
#include "difflock/estimation/tire_force_kf.hpp"

namespace difflock::control {

/// Format version of Calibration and of its JSON form; bumped on any incompatible change.
inline constexpr int kCalibrationVersion = 2;

template <int R, int C>
using Mat = Eigen::Matrix<double, R, C>;

/// Truck constants the run-time core uses (the rest of the truck is in the gains).
struct CalibrationVehicle {
  double mass_kg = 0.0;            ///< estimator acceleration output, monitor
  double gravity_mps2 = 0.0;       ///< grade acceleration g sin α
  double wheel_radius_m = 0.0;     ///< supervisor references (3.1)
  double brake_capacity_Nm = 0.0;  ///< upper brake limit per wheel end
};

/// Cancelling feedforward of one configuration (feedforward.hpp).
template <int N>
struct FeedforwardCalibration {
  Mat<N, N> S = Mat<N, N>::Zero();   ///< row normalization of B̃
  Mat<N, 5> Bs = Mat<N, 5>::Zero();  ///< S B̃
  Mat<N, N> G = Mat<N, N>::Zero();   ///< G̃
  Mat<5, 5> H = Mat<5, 5>::Zero();   ///< (S B̃)ᵀ S B̃ + ε I
};

/// LQR gains of one configuration (lqr.hpp): K = [K_fb K_i].
template <int N>
struct LqrGains {
  Mat<5, N> K_fb = Mat<5, N>::Zero();
  Mat<5, N> K_i = Mat<5, N>::Zero();
  Mat<5, N> K_ff = Mat<5, N>::Zero();  ///< −B̃⁺G̃ of (3.48) (used with pinv_saturate)
  FeedforwardCalibration<N> ff;
};

struct LqrCalibration {
  LqrFeedforward feedforward = LqrFeedforward::allocated;  ///< lqr.feedforward
  bool integral_clamp = true;        ///< lqr.integral_clamp (a departure, issue 14 A2)
  double integral_limit_rads = 0.0;  ///< anti-windup clamp of each integral (if clamped)
  LqrGains<4> open;
  LqrGains<3> locked;
};

/// Condensed one-step MPC QP of one configuration (mpc.hpp).
template <int N>
struct MpcMatrices {
  Mat<5, 5> H = Mat<5, 5>::Zero();    ///< B_dᵀ Q B_d + R
  Mat<5, N> M = Mat<5, N>::Zero();    ///< B_dᵀ Q
  Mat<N, N> G_d = Mat<N, N>::Zero();  ///< Ts G̃
};

struct MpcCalibration {
  MpcMatrices<4> open;
  MpcMatrices<3> locked;
};

/// Reaching-law QP of one configuration (smc.hpp).
template <int N>
struct SmcMatrices {
  Mat<5, 5> H = Mat<5, 5>::Zero();  ///< B̃ᵀ Q B̃ + ε I
  Mat<5, N> M = Mat<5, N>::Zero();  ///< B̃ᵀ Q
  Mat<N, N> G = Mat<N, N>::Zero();  ///< G̃
  Mat<N, 1> k = Mat<N, 1>::Zero();  ///< reaching gains, rad/s²
};

struct SmcCalibration {
  double phi_radps = 0.0;  ///< boundary layer
  SmcMatrices<4> open;
  SmcMatrices<3> locked;
};

/// SMC with the exponential reaching law (smc_exp.hpp): the reaching-law QP's matrices
/// (SmcMatrices, K near the surface) and the law's constants.
struct SmcExpCalibration {
  double phi_radps = 0.0;        ///< boundary layer
  double delta0 = 1.0;           ///< N(s) = δ0 + (1 − δ0) exp(−α |s|^p), 0 < δ0 ≤ 1
  double alpha_per_radps = 0.0;  ///< α
  double p = 1.0;                ///< p
  double lambda_per_s = 0.0;     ///< proportional term λ
  SmcMatrices<4> open;
  SmcMatrices<3> locked;
};

/// Number of actuator subsets of the allocation (every combination of free inputs).
inline constexpr int kAllocSubsets = 1 << 5;

/// Control allocation of one configuration (alloc.hpp).
template <int N>
struct AllocMatrices {
  Mat<N, 5> B = Mat<N, 5>::Zero();     ///< B̃
  Mat<N, N> G = Mat<N, N>::Zero();     ///< G̃
  Mat<N, 1> gain = Mat<N, 1>::Zero();  ///< Λ: desired rate −Λ (ω̃ − ω̃_ref), 1/s
  /// P[m]: the W-weighted pseudo-inverse of B̃ restricted to the inputs of mask m (bit i:
  /// input i free), zero rows for the others (5×N).
  std::array<Mat<5, N>, kAllocSubsets> P{};
};

struct AllocCalibration {
  AllocMatrices<4> open;
  AllocMatrices<3> locked;
};

/// Sizes of the horizon MPC with actuator dynamics (mpc_act.hpp).
inline constexpr int kMpcActBlocks = 3;
inline constexpr int kMpcActVars = 5 * kMpcActBlocks;
inline constexpr int kMpcActMaxHorizon = 30;
inline constexpr int kMpcActMaxDelay = 16;  ///< longest dead time, ECU ticks

/// Condensed horizon QP of one configuration (mpc_act.hpp).
template <int N>
struct MpcActMatrices {
  Mat<kMpcActVars, kMpcActVars> H = Mat<kMpcActVars, kMpcActVars>::Zero();  ///< Θᵀ Q̄ Θ + Dᵀ R D + E
  /// Θᵀ Q̄ over the stacked predicted errors (N per tick, ticks 1..horizon; zero beyond).
  Mat<kMpcActVars, N* kMpcActMaxHorizon> M = Mat<kMpcActVars, N * kMpcActMaxHorizon>::Zero();
  Mat<N, 5> B1 = Mat<N, 5>::Zero();   ///< B̃ diag(τ (1 − a)): per tick, from the lag outputs
  Mat<N, 5> B2 = Mat<N, 5>::Zero();   ///< B̃ diag(Ts − τ (1 − a)): from the lag inputs
  Mat<N, N> G_d = Mat<N, N>::Zero();  ///< Ts G̃
};

struct MpcActCalibration {
  double Ts_s = 0.0;  ///< the ECU period the QP was condensed for (= Calibration::Ts_s)
  int horizon = 1;    ///< ticks
  int engine_delay_ticks = 0;
  int brake_delay_ticks = 0;
  Mat<5, 1> lag_factor = Mat<5, 1>::Zero();  ///< a = exp(−Ts / τ) per input (0: no lag)
  /// Half-width of the first move's box around the lag output it meets (rate limit · τ, or
  /// · Ts without lag), N m; 0: no rate limit.
  Mat<5, 1> rate_box_Nm = Mat<5, 1>::Zero();
  Mat<5, 1> r_move = Mat<5, 1>::Zero();  ///< R of the first move (U_0 − u_prev)
  MpcActMatrices<4> open;
  MpcActMatrices<3> locked;
};

/// One complete ECU calibration. Only the section of `controller` is meaningful (and
/// serialized); the others stay zero.
struct Calibration {
  int version = kCalibrationVersion;
  double Ts_s = 0.0;  ///< ECU period
  ControllerKind controller = ControllerKind::none;
  EngineMode engine_mode = EngineMode::free;
  LimitReference limit_reference = LimitReference::live;  ///< engine.limit_reference
  CalibrationVehicle vehicle;
  SupervisorConfig supervisor;
  MonitorCalibration monitor;
  estimation::EstimatorCalibration estimator;
  LqrCalibration lqr;
  MpcCalibration mpc;
  SmcCalibration smc;
  MpcActCalibration mpc_act;
  SmcExpCalibration smc_exp;
  AllocCalibration alloc;
};

}  // namespace difflock::control
