// Run time of the tire-force estimator (part of difflock::ecu): one fixed-size observer
// update per tick, noexcept and allocation-free.
#include "difflock/estimation/tire_force_kf.hpp"

#include <cmath>
#include <tuple>

#include "difflock/common/invariant.hpp"

namespace difflock::estimation {

TireForceEstimator::TireForceEstimator(const EstimatorCalibration& c, double mass_kg,
                                       double gravity_mps2) noexcept
    : force_model_(c.force_model),
      mass_kg_(mass_kg),
      gravity_(gravity_mps2),
      T_(c.T),
      open_(c.open),
      locked_(c.locked),
      P_open_(c.P_open),
      P_locked_(c.P_locked),
      brake_input_(c.brake_input),
      brake_delay_substeps_(c.brake_delay_substeps),
      brake_alpha_(c.brake_alpha),
      brake_max_change_Nm_(c.brake_max_change_Nm),
      open_irw_(c.open_irw),
      locked_irw_(c.locked_irw),
      P_open_irw_(c.P_open_irw),
      P_locked_irw_(c.P_locked_irw) {
  clear_brake_model();
}

EstimatorCalibration TireForceEstimator::calibration() const noexcept {
  EstimatorCalibration c;
  c.force_model = force_model_;
  c.T = T_;
  c.open = open_;
  c.locked = locked_;
  c.P_open = P_open_;
  c.P_locked = P_locked_;
  c.open_irw = open_irw_;
  c.locked_irw = locked_irw_;
  c.P_open_irw = P_open_irw_;
  c.P_locked_irw = P_locked_irw_;
  c.brake_input = brake_input_;
  c.brake_delay_substeps = brake_delay_substeps_;
  c.brake_alpha = brake_alpha_;
  c.brake_max_change_Nm = brake_max_change_Nm_;
  return c;
}

void TireForceEstimator::clear_brake_model() noexcept {
  for (Eigen::Vector4d& r : brake_ring_)
    r.setZero();
  brake_head_ = 0;
  brake_out_.setZero();
  brake_used_.setZero();
}

Eigen::Vector4d TireForceEstimator::brake_model_step(const Eigen::Vector4d& request) noexcept {
  constexpr int kRing = static_cast<int>(std::tuple_size_v<decltype(brake_ring_)>);
  brake_head_ = brake_head_ + 1 == kRing ? 0 : brake_head_ + 1;
  brake_ring_[static_cast<std::size_t>(brake_head_)] = request;
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const int D = brake_delay_substeps_;
  for (int j = 0; j < kBrakeSubsteps; ++j) {
    // Sub-step j of this period reads the request D sub-steps earlier: `back` periods ago.
    const int back = j >= D ? 0 : (D - j + kBrakeSubsteps - 1) / kBrakeSubsteps;
    const int slot = (brake_head_ - back + kRing) % kRing;
    Eigen::Vector4d change =
        brake_alpha_ * (brake_ring_[static_cast<std::size_t>(slot)] - brake_out_);
    if (brake_max_change_Nm_ > 0.0)
      change = change.cwiseMax(-brake_max_change_Nm_).cwiseMin(brake_max_change_Nm_);
    brake_out_ += change;
    sum += brake_out_;
  }
  return sum / static_cast<double>(kBrakeSubsteps);
}

void TireForceEstimator::initialize(const Eigen::Matrix<double, kWheels + 1, 1>& y,
                                    double grade_accel, bool ia_locked) noexcept {
  const Eigen::Vector4d w = T_ * y.head<kWheels>();
  // Forces start at the steady climb (dv/dt = 0): 4 F_avg = m g sin α, no differences, no
  // force rates.
  const double f_avg = 0.25 * mass_kg_ * grade_accel;
  x_open_.setZero();
  x_open_.head<4>() = w;
  x_open_(4) = y(kWheels);
  x_open_(5) = f_avg;
  x_locked_.setZero();
  for (int i = 0; i < 3; ++i)
    x_locked_(i) = w(kLockedKeep[i]);
  x_locked_(3) = y(kWheels);
  x_locked_(4) = f_avg;
  xi_open_.setZero();
  xi_open_.head<kOpenNsRw>() = x_open_;
  xi_locked_.setZero();
  xi_locked_.head<kLockedNsRw>() = x_locked_;
  y_prev_ = y;
  ia_locked_ = ia_locked;
  initialized_ = true;
}

void TireForceEstimator::publish(double grade_accel) noexcept {
  est_.ia_locked = ia_locked_;
  const bool irw = force_model_ == ForceModel::integrated_random_walk;
  if (!ia_locked_) {
    if (!irw) {
      est_.omega = x_open_.head<4>();
      est_.speed_mps = x_open_(4);
      est_.force = x_open_.tail<4>();
    } else {
      est_.omega = xi_open_.head<4>();
      est_.speed_mps = xi_open_(4);
      est_.force = xi_open_.segment<4>(5);
      est_.force_rate_Nps = xi_open_.tail<4>();
    }
  } else {
    est_.omega.setZero();
    est_.force.setZero();
    est_.force_rate_Nps.setZero();
    for (int i = 0; i < 3; ++i) {
      const int k = kLockedKeep[i];
      est_.omega(k) = irw ? xi_locked_(i) : x_locked_(i);
      est_.force(k) = irw ? xi_locked_(4 + i) : x_locked_(4 + i);
      if (irw) est_.force_rate_Nps(k) = xi_locked_(7 + i);
    }
    est_.speed_mps = irw ? xi_locked_(3) : x_locked_(3);
  }
  est_.accel_mps2 = 4.0 * est_.force(0) / mass_kg_ - grade_accel;
}

void TireForceEstimator::switch_rw(bool to_locked) noexcept {
  if (to_locked) {  // drop ω_ia (index 1) and F_ia (index 6); carry the rest
    for (int i = 0; i < 3; ++i) {
      x_locked_(i) = x_open_(kLockedKeep[i]);
      x_locked_(4 + i) = x_open_(5 + kLockedKeep[i]);
    }
    x_locked_(3) = x_open_(4);
  } else {  // append ω_ia and F_ia at zero
    x_open_.setZero();
    for (int i = 0; i < 3; ++i) {
      x_open_(kLockedKeep[i]) = x_locked_(i);
      x_open_(5 + kLockedKeep[i]) = x_locked_(4 + i);
    }
    x_open_(4) = x_locked_(3);
  }
}

void TireForceEstimator::switch_irw(bool to_locked) noexcept {
  // As switch_rw, with F_ia's rate (index 10) going and coming with F_ia.
  if (to_locked) {
    for (int i = 0; i < 3; ++i) {
      xi_locked_(i) = xi_open_(kLockedKeep[i]);
      xi_locked_(4 + i) = xi_open_(5 + kLockedKeep[i]);
      xi_locked_(7 + i) = xi_open_(9 + kLockedKeep[i]);
    }
    xi_locked_(3) = xi_open_(4);
  } else {
    xi_open_.setZero();
    for (int i = 0; i < 3; ++i) {
      xi_open_(kLockedKeep[i]) = xi_locked_(i);
      xi_open_(5 + kLockedKeep[i]) = xi_locked_(4 + i);
      xi_open_(9 + kLockedKeep[i]) = xi_locked_(7 + i);
    }
    xi_open_(4) = xi_locked_(3);
  }
}

template <int NS>
bool TireForceEstimator::step(const DiscreteObserver<NS>& o, Eigen::Matrix<double, NS, 1>& x,
                              const Eigen::Matrix<double, kInputs + 1, 1>& known,
                              const Eigen::Matrix<double, kWheels + 1, 1>& y_prev,
                              const Eigen::Matrix<double, kWheels + 1, 1>& y, int f_avg_index,
                              double mass_kg) noexcept {
  const Eigen::Matrix<double, NS, 1> next =
      o.Phi * x + o.Gamma_u * known + o.Gamma_y0 * y_prev + o.Gamma_y1 * y;
  // The new state is committed only when finite: finite inputs near the double range can
  // still overflow the products (held, as for a non-finite sample).
  const bool finite = next.allFinite() && std::isfinite(4.0 * next(f_avg_index) / mass_kg);
  if (finite) x = next;
  return finite;
}

EstimatorStatus TireForceEstimator::update(const Eigen::Matrix<double, kWheels + 1, 1>& y,
                                           const Eigen::Matrix<double, kInputs, 1>& u_applied,
                                           double grade_rad, bool ia_locked) noexcept {
  // (NaN fails every comparison, so this also holds non-finite samples.)
  const bool u_plausible = (u_applied.array().abs() <= kEstimatorMaxMagnitude).all();
  if (!u_plausible) return EstimatorStatus::held;
  // The brake model runs on every plausible request, also when the sample is held, so it
  // stays in time with the actuator; it starts from rest with the estimator.
  Eigen::Matrix<double, kInputs, 1> u = u_applied;
  if (brake_input_ == BrakeInput::actuator_model) {
    if (!initialized_) clear_brake_model();
    brake_used_ = brake_model_step(u_applied.tail<kWheels>());
    u.tail<kWheels>() = brake_used_;
  } else {
    brake_used_ = u_applied.tail<kWheels>();
  }
  const bool plausible =
      (y.array().abs() <= kEstimatorMaxMagnitude).all() && std::isfinite(grade_rad);
  if (!plausible) return EstimatorStatus::held;
  const double grade_accel = gravity_ * std::sin(grade_rad);
  EstimatorStatus status = EstimatorStatus::ok;
  if (!initialized_) {
    if (!(T_ * y.head<kWheels>()).allFinite()) return EstimatorStatus::held;  // overflow
    initialize(y, grade_accel, ia_locked);
    publish(grade_accel);
    return EstimatorStatus::initialized;
  }
  const bool irw = force_model_ == ForceModel::integrated_random_walk;
  if (ia_locked != ia_locked_) {
    if (irw) {
      switch_irw(ia_locked);
    } else {
      switch_rw(ia_locked);
    }
    ia_locked_ = ia_locked;
    status = EstimatorStatus::switched;
  }
  Eigen::Matrix<double, kInputs + 1, 1> known;
  known.head<kInputs>() = u;
  known(kInputs) = grade_accel;
  bool finite = true;
  if (!irw) {
    finite = ia_locked_ ? step<kLockedNsRw>(locked_, x_locked_, known, y_prev_, y, 4, mass_kg_)
                        : step<kOpenNsRw>(open_, x_open_, known, y_prev_, y, 5, mass_kg_);
  } else {
    finite = ia_locked_
                 ? step<kLockedNsIrw>(locked_irw_, xi_locked_, known, y_prev_, y, 4, mass_kg_)
                 : step<kOpenNsIrw>(open_irw_, xi_open_, known, y_prev_, y, 5, mass_kg_);
  }
  if (!finite) {
    publish(grade_accel);  // the (finite) state before this sample, in its configuration
    check_invariants();
    return EstimatorStatus::held;  // y_prev_ stays the last sample the state has seen
  }
  y_prev_ = y;
  publish(grade_accel);
  check_invariants();
  return status;
}

void TireForceEstimator::check_invariants() const noexcept {
#if DIFFLOCK_INVARIANTS_ENABLED
  DIFFLOCK_INVARIANT(x_open_.allFinite() && x_locked_.allFinite() && xi_open_.allFinite() &&
                     xi_locked_.allFinite());
  DIFFLOCK_INVARIANT(est_.omega.allFinite() && est_.force.allFinite() &&
                     est_.force_rate_Nps.allFinite() && std::isfinite(est_.speed_mps) &&
                     std::isfinite(est_.accel_mps2));
  if (force_model_ == ForceModel::integrated_random_walk) {
    DIFFLOCK_INVARIANT(
        ia_locked_ ? covariance_ok<kLockedNsIrw>(P_locked_irw_, kCovarianceSymmetryTolerance)
                   : covariance_ok<kOpenNsIrw>(P_open_irw_, kCovarianceSymmetryTolerance));
  } else {
    DIFFLOCK_INVARIANT(ia_locked_
                           ? covariance_ok<kLockedNs>(P_locked_, kCovarianceSymmetryTolerance)
                           : covariance_ok<kOpenNs>(P_open_, kCovarianceSymmetryTolerance));
  }
#endif
}

}  // namespace difflock::estimation
