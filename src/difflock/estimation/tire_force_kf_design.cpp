// Design time of the tire-force estimator: filter CARE (LAPACK), Kalman gain, ZOH of the
// closed-loop observer and its checks (may throw). The run-time update is in
// tire_force_kf.cpp (difflock::ecu).
#include "difflock/estimation/tire_force_kf.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "difflock/common/invariant.hpp"
#include "difflock/linalg/care.hpp"
#include "difflock/linalg/discretize.hpp"
#include "difflock/linalg/spectrum.hpp"

namespace difflock::estimation {

namespace {

void check_tuning(const EstimatorTuning& t) {
  auto bad = [](double x, bool strictly) {
    return !std::isfinite(x) || x < 0.0 || (strictly && x == 0.0);
  };
  for (double q : t.q_omega)
    if (bad(q, false)) throw std::invalid_argument("estimator q_omega must be finite and >= 0");
  for (double q : t.q_force)
    if (bad(q, false)) throw std::invalid_argument("estimator q_force must be finite and >= 0");
  for (double r : t.r_wheel)
    if (bad(r, true)) throw std::invalid_argument("estimator r_wheel must be finite and > 0");
  if (bad(t.q_speed, false)) throw std::invalid_argument("estimator q_speed must be >= 0");
  if (bad(t.r_speed, true)) throw std::invalid_argument("estimator r_speed must be > 0");
  if (t.force_model == ForceModel::integrated_random_walk) {
    // > 0: without rate noise the rate states' steady covariance is singular.
    for (double q : t.q_force_rate)
      if (bad(q, true))
        throw std::invalid_argument("estimator q_force_rate must be finite and > 0");
  } else if (t.force_model != ForceModel::random_walk) {
    throw std::invalid_argument("estimator force_model: unknown value");
  }
  if (t.brake_input != BrakeInput::request && t.brake_input != BrakeInput::actuator_model)
    throw std::invalid_argument("estimator brake_input: unknown value");
}

// The nominal brake actuator of BrakeInput::actuator_model at Ts/kBrakeSubsteps.
void check_brake_actuator(const EstimatorTuning& t, double Ts_s) {
  if (!(std::isfinite(t.brake_dead_time_s) && t.brake_dead_time_s >= 0.0 &&
        t.brake_dead_time_s <= kBrakeMaxDelayTicks * Ts_s + 1e-12))
    throw std::invalid_argument(
        "estimator brake_input = actuator_model: brake dead time must lie in "
        "[0, 16 Ts]");
  if (!(std::isfinite(t.brake_lag_s) && t.brake_lag_s > 0.0))
    throw std::invalid_argument("estimator brake_input = actuator_model: brake lag must be > 0");
  if (!(std::isfinite(t.brake_rate_limit_Nm_per_s) && t.brake_rate_limit_Nm_per_s >= 0.0))
    throw std::invalid_argument(
        "estimator brake_input = actuator_model: brake rate limit must be >= 0");
}

EstimatorDesign design_one(const TransformedModel& model, const VehicleParams& p,
                           const EstimatorTuning& t, double Ts_s) {
  validate_model(model);
  const int n = model.states();
  const bool irw = t.force_model == ForceModel::integrated_random_walk;
  const int ns = (irw ? 3 : 2) * n + 1;
  EstimatorDesign d;
  d.A = Eigen::MatrixXd::Zero(ns, ns);
  d.A.block(0, n + 1, n, n) = model.G_t;
  if (irw) d.A.block(n + 1, 2 * n + 1, n, n).setIdentity();  // d/dt F̃ = Ḟ̃
  d.A(n, n + 1) = 4.0 / p.mass_kg;                           // m dv/dt = 4 F_avg − m g sin α
  d.B = Eigen::MatrixXd::Zero(ns, kInputs + 1);
  d.B.block(0, 0, n, kInputs) = model.B_t;
  d.B(n, kInputs) = -1.0;  // the known input is g·sin α
  d.C = Eigen::MatrixXd::Zero(kWheels + 1, ns);
  d.C.block(0, 0, kWheels, n) = model.W;
  d.C(kWheels, n) = 1.0;

  d.Qn = Eigen::MatrixXd::Zero(ns, ns);
  for (int i = 0; i < n; ++i) {
    const int full = model.ia_locked ? kLockedKeep[i] : i;
    d.Qn(i, i) = t.q_omega[static_cast<std::size_t>(full)];
    d.Qn(n + 1 + i, n + 1 + i) = t.q_force[static_cast<std::size_t>(full)];
    if (irw) d.Qn(2 * n + 1 + i, 2 * n + 1 + i) = t.q_force_rate[static_cast<std::size_t>(full)];
  }
  d.Qn(n, n) = t.q_speed;
  d.Rn = Eigen::MatrixXd::Zero(kWheels + 1, kWheels + 1);
  for (int i = 0; i < kWheels; ++i)
    d.Rn(i, i) = t.r_wheel[static_cast<std::size_t>(i)];
  d.Rn(kWheels, kWheels) = t.r_speed;

  // Filter CARE (the dual of the LQR one): A P + P Aᵀ − P Cᵀ Rn⁻¹ C P + Qn = 0, L = P Cᵀ Rn⁻¹.
  const linalg::CareResult care = linalg::solve_care(d.A.transpose(), d.C.transpose(), d.Qn, d.Rn);
  if (care.status != linalg::CareStatus::solved) {
    throw std::runtime_error("tire-force estimator: filter CARE: " + care.message);
  }
  d.P = care.X;
  d.L = d.Rn.llt().solve(d.C * d.P).transpose();
  if (d.L.rows() != ns || d.L.cols() != kWheels + 1 || !d.L.allFinite()) {
    throw std::runtime_error(
        "tire-force estimator: Kalman gain has the wrong size or is not finite");
  }
  // Augmented state z = [x̂; y] with y ramping at the constant rate δ = (y_k − y_{k−1})/Ts:
  //   d/dt z = [[A − L C, [B L]], [0, 0]] z + [0; [0 I/Ts]] [known; δ·Ts].
  const int nk = kInputs + 1;
  const int nm = kWheels + 1;
  Eigen::MatrixXd Aaug = Eigen::MatrixXd::Zero(ns + nk + nm, ns + nk + nm);
  Aaug.topLeftCorner(ns, ns) = d.A - d.L * d.C;
  Aaug.block(0, ns, ns, nk) = d.B;
  Aaug.block(0, ns + nk, ns, nm) = d.L;
  Eigen::MatrixXd Baug = Eigen::MatrixXd::Zero(ns + nk + nm, nm);
  Baug.bottomRows(nm) = Eigen::MatrixXd::Identity(nm, nm) / Ts_s;
  const linalg::Discretized zoh = linalg::c2d(Aaug, Baug, Ts_s);
  d.Phi = zoh.Ad.topLeftCorner(ns, ns);
  d.Gamma_u = zoh.Ad.block(0, ns, ns, nk);
  const Eigen::MatrixXd gamma_hold = zoh.Ad.block(0, ns + nk, ns, nm);
  const Eigen::MatrixXd gamma_ramp = zoh.Bd.topRows(ns);
  d.Gamma_y0 = gamma_hold - gamma_ramp;
  d.Gamma_y1 = gamma_ramp;
  d.spectral_radius = linalg::spectral_radius(d.Phi);
  if (!(d.spectral_radius < 1.0)) {
    throw std::runtime_error(
        "tire-force estimator (" + std::string(model.ia_locked ? "IA locked" : "open") +
        "): discrete observer not stable, spectral radius " + std::to_string(d.spectral_radius));
  }
  return d;
}

template <int NS>
Eigen::Matrix<double, NS, NS> checked_covariance(const EstimatorDesign& d, bool ia_locked) {
  const Eigen::Matrix<double, NS, NS> P = d.P;
  if (!covariance_ok<NS>(P, kCovarianceSymmetryTolerance)) {
    throw std::runtime_error(std::string("tire-force estimator (") +
                             (ia_locked ? "IA locked" : "open") +
                             "): error covariance not symmetric positive definite");
  }
  return P;
}

template <int NS>
DiscreteObserver<NS> to_fixed(const EstimatorDesign& d) {
  DiscreteObserver<NS> o;
  o.Phi = d.Phi;
  o.Gamma_u = d.Gamma_u;
  o.Gamma_y0 = d.Gamma_y0;
  o.Gamma_y1 = d.Gamma_y1;
  return o;
}

}  // namespace

TireForceEstimator::TireForceEstimator(const TransformedModel& open, const TransformedModel& locked,
                                       const VehicleParams& params, const EstimatorTuning& tuning,
                                       double Ts_s)
    : mass_kg_(params.mass_kg), gravity_(params.gravity_mps2) {
  if (open.ia_locked || !locked.ia_locked) {
    throw std::invalid_argument("tire-force estimator: expected an open and an IA-locked model");
  }
  if (!(std::isfinite(Ts_s) && Ts_s > 0.0)) {
    throw std::invalid_argument("tire-force estimator: Ts must be finite and > 0");
  }
  if (!(std::isfinite(params.mass_kg) && params.mass_kg > 0.0)) {
    throw std::invalid_argument("tire-force estimator: mass must be finite and > 0");
  }
  check_tuning(tuning);
  force_model_ = tuning.force_model;
  brake_input_ = tuning.brake_input;
  if (brake_input_ == BrakeInput::actuator_model) {
    check_brake_actuator(tuning, Ts_s);
    const double sub_s = Ts_s / kBrakeSubsteps;
    brake_delay_substeps_ = static_cast<int>(std::lround(tuning.brake_dead_time_s / sub_s));
    brake_alpha_ = -std::expm1(-sub_s / tuning.brake_lag_s);  // 1 − e^{−h/lag}, exact ZOH
    brake_max_change_Nm_ = tuning.brake_rate_limit_Nm_per_s * sub_s;
  }
  clear_brake_model();
  design_open_ = design_one(open, params, tuning, Ts_s);
  design_locked_ = design_one(locked, params, tuning, Ts_s);
  if (force_model_ == ForceModel::integrated_random_walk) {
    open_irw_ = to_fixed<kOpenNsIrw>(design_open_);
    locked_irw_ = to_fixed<kLockedNsIrw>(design_locked_);
    P_open_irw_ = checked_covariance<kOpenNsIrw>(design_open_, false);
    P_locked_irw_ = checked_covariance<kLockedNsIrw>(design_locked_, true);
  } else {
    open_ = to_fixed<kOpenNs>(design_open_);
    locked_ = to_fixed<kLockedNs>(design_locked_);
    P_open_ = checked_covariance<kOpenNs>(design_open_, false);
    P_locked_ = checked_covariance<kLockedNs>(design_locked_, true);
  }
  T_ = open.T;
}

}  // namespace difflock::estimation
