// Run time of the horizon MPC with actuator dynamics (part of difflock::ecu): noexcept,
// allocation-free, fixed size (mpc_act.hpp).
#include "difflock/control/mpc_act.hpp"

#include <algorithm>
#include <cmath>

namespace difflock::control {

MpcActController::MpcActController(const MpcActCalibration& calibration) noexcept
    : cal_(calibration) {
  setup();
}

void MpcActController::setup() noexcept {
  delay_(0) = std::clamp(cal_.engine_delay_ticks, 0, kMpcActMaxDelay);
  for (int i = 1; i < kInputs; ++i)
    delay_(i) = std::clamp(cal_.brake_delay_ticks, 0, kMpcActMaxDelay);
  qp4_.set_hessian(cal_.open.H);
  qp3_.set_hessian(cal_.locked.H);
  reset();
}

void MpcActController::reset() noexcept {
  qp4_.reset();
  last_solved_ = 0;
  qp3_.reset();
  for (Vec5& r : ring_)
    r.setZero();
  head_ = 0;
  y_.setZero();
  primed_ = false;
}

const Vec5& MpcActController::hist(int ago) const noexcept {
  int i = head_ - ago;
  if (i < 0) i += kMpcActMaxDelay + 1;
  return ring_[static_cast<std::size_t>(i)];
}

void MpcActController::push(const Vec5& u) noexcept {
  if (++head_ > kMpcActMaxDelay) head_ = 0;
  ring_[static_cast<std::size_t>(head_)] = u;
}

template <int N>
StepInfo MpcActController::run(const ControlProblem<N>& p, const MpcActMatrices<N>& c, Qp& qp,
                               Vec5& u) noexcept {
  StepInfo info;
  last_solved_ = 0;
  const bool locked = N == estimation::kLockedStates;
  if (locked != last_locked_) {  // the other configuration's working set means nothing here
    qp.reset();
    last_locked_ = locked;
  }
  if (!problem_ok(p) || !p.u_applied.allFinite()) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    push(u);
    return info;
  }
  // Actuator states: the engine's is measured; the brakes' follow the model.
  if (!primed_) {
    Vec5 start = Vec5::Zero();
    start(0) = p.u_applied(0);
    for (Vec5& r : ring_)
      r = start;
    y_ = start;
    primed_ = true;
  } else {
    for (int i = 0; i < kInputs; ++i) {
      const double a = cal_.lag_factor(i);
      y_(i) = a * y_(i) + (1.0 - a) * hist(delay_(i))(i);
    }
    y_(0) = p.u_applied(0);
  }

  // Free response (all future requests zero) and the lag outputs the first move meets.
  Eigen::Matrix<double, N * kMpcActMaxHorizon, 1> e =
      Eigen::Matrix<double, N * kMpcActMaxHorizon, 1>::Zero();
  Eigen::Matrix<double, N, 1> w = p.omega;
  const Eigen::Matrix<double, N, 1> drift = c.G_d * p.force;
  Eigen::Matrix<double, N, 1> ref = p.ref;
  Vec5 y = y_;
  Vec5 meet = y_;
  const double ref_step = p.ref_avg_rate * cal_.Ts_s;
  for (int j = 0; j < cal_.horizon; ++j) {
    Vec5 in;
    for (int i = 0; i < kInputs; ++i) {
      if (j == delay_(i)) meet(i) = y(i);
      in(i) = j < delay_(i) ? hist(delay_(i) - 1 - j)(i) : 0.0;
    }
    w += c.B1 * y + c.B2 * in + drift;
    y = cal_.lag_factor.cwiseProduct(y) + (Vec5::Ones() - cal_.lag_factor).cwiseProduct(in);
    ref(0) += ref_step;
    e.template segment<N>(N * j) = w - ref;
  }
  for (int i = 0; i < kInputs; ++i) {
    if (delay_(i) >= cal_.horizon) meet(i) = y(i);
  }

  Eigen::Matrix<double, kMpcActVars, 1> f = c.M * e;
  Eigen::Matrix<double, kMpcActVars, 1> lo, hi;
  const Vec5& last = hist(0);
  for (int i = 0; i < kInputs; ++i) {
    f(i) -= cal_.r_move(i) * last(i);
    double l = p.u_min(i), h = p.u_max(i);
    const double box = cal_.rate_box_Nm(i);
    if (box > 0.0) {
      l = std::min(std::max(l, meet(i) - box), p.u_max(i));
      h = std::max(std::min(h, meet(i) + box), l);
    }
    lo(i) = l;
    hi(i) = h;
    for (int b = 1; b < kMpcActBlocks; ++b) {
      lo(5 * b + i) = p.u_min(i);
      hi(5 * b + i) = p.u_max(i);
    }
  }
  const linalg::BoxQpResult<kMpcActVars>& res = qp.solve(f, lo, hi);
  last_solved_ = N;
  info.qp_iterations = res.iterations;
  if (res.status == linalg::BoxQpStatus::not_convex ||
      res.status == linalg::BoxQpStatus::bad_input) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::qp_failed;
  } else {
    u = res.x.template head<kInputs>();
    info.status = res.status == linalg::BoxQpStatus::optimal ? ControllerStatus::ok
                                                             : ControllerStatus::qp_max_iterations;
  }
  push(u);
  return info;
}

StepInfo MpcActController::step(const ControlProblem<4>& p, Vec5& u) noexcept {
  const StepInfo info = run<4>(p, cal_.open, qp4_, u);
  check_request(p.u_min, p.u_max, u);
  return info;
}

StepInfo MpcActController::step(const ControlProblem<3>& p, Vec5& u) noexcept {
  const StepInfo info = run<3>(p, cal_.locked, qp3_, u);
  check_request(p.u_min, p.u_max, u);
  return info;
}

}  // namespace difflock::control
