#include "difflock/control/lqr.hpp"

#include <algorithm>
#include <stdexcept>

#include "difflock/linalg/care.hpp"

namespace difflock::control {

namespace {
constexpr int kOpenLayout[4] = {0, 1, 2, 3};
}  // namespace

LqrDesign design_lqr(const estimation::TransformedModel& model, const LqrTuning& t) {
  estimation::validate_model(model);
  const int n = model.states();
  LqrDesign d;
  d.A_e = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  d.A_e.block(n, 0, n, n) = Eigen::MatrixXd::Identity(n, n);  // dξ/dt = e
  d.B_e = Eigen::MatrixXd::Zero(2 * n, kInputs);
  d.B_e.topRows(n) = model.B_t;
  Eigen::VectorXd q(2 * n);
  q << map_weights(n, t.q[0], t.q[1], t.q[2]), map_weights(n, t.q[3], t.q[4], t.q[5]);
  d.Q_e = q.asDiagonal();
  Eigen::VectorXd r(kInputs);
  for (int i = 0; i < kInputs; ++i)
    r(i) = t.r[static_cast<std::size_t>(i)];
  d.R = r.asDiagonal();
  d.K = linalg::lqr(d.A_e, d.B_e, d.Q_e, d.R);
  if (d.K.rows() != kInputs || d.K.cols() != 2 * n || !d.K.allFinite()) {
    throw std::runtime_error("LQR gain has the wrong size or is not finite");
  }
  return d;
}

LqrController::LqrController(const LqrTuning& tuning, const estimation::TransformedModel& open,
                             const estimation::TransformedModel& locked, double Ts_s)
    : Ts_(Ts_s),
      xi_limit_(tuning.integral_limit_rads),
      d4_(design_lqr(open, tuning)),
      d3_(design_lqr(locked, tuning)),
      ff4_(open),
      ff3_(locked) {
  c4_.K_fb = d4_.K.leftCols(4);
  c4_.K_i = d4_.K.rightCols(4);
  c3_.K_fb = d3_.K.leftCols(3);
  c3_.K_i = d3_.K.rightCols(3);
}

void LqrController::reset() noexcept {
  xi_.setZero();
  ff4_.reset();
  ff3_.reset();
}

template <int N>
StepInfo LqrController::run(const ControlProblem<N>& p, const Config<N>& c,
                            FeedforwardCanceller<N>& ff, const int (&layout)[N], Vec5& u) noexcept {
  StepInfo info;
  if (!problem_ok(p)) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    return info;
  }
  const auto& qp = ff.solve(p.force, p.u_min, p.u_max);
  info.qp_iterations = qp.iterations;
  if (qp.status == linalg::BoxQpStatus::not_convex || qp.status == linalg::BoxQpStatus::bad_input) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::qp_failed;
    return info;
  }
  const Eigen::Matrix<double, N, 1> e = p.omega - p.ref;
  Eigen::Matrix<double, N, 1> xi;
  for (int i = 0; i < N; ++i)
    xi(i) = xi_(layout[i]);
  const Vec5 raw = qp.x - c.K_fb * e - c.K_i * xi;
  if (raw.hasNaN()) {  // finite but absurd estimates whose feedback terms overflow (inf − inf)
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    return info;
  }
  bool clipped = false;
  for (int i = 0; i < kInputs; ++i) {
    u(i) = std::clamp(raw(i), p.u_min(i), p.u_max(i));
    clipped = clipped || u(i) != raw(i);
  }
  for (int i = 0; i < N; ++i) {
    xi_(layout[i]) = std::clamp(xi(i) + Ts_ * e(i), -xi_limit_, xi_limit_);
  }
  info.status = clipped ? ControllerStatus::saturated
                        : (qp.status == linalg::BoxQpStatus::max_iterations
                               ? ControllerStatus::qp_max_iterations
                               : ControllerStatus::ok);
  return info;
}

StepInfo LqrController::step(const ControlProblem<4>& p, Vec5& u) noexcept {
  const StepInfo info = run<4>(p, c4_, ff4_, kOpenLayout, u);
  check_request(p.u_min, p.u_max, u);
  return info;
}

StepInfo LqrController::step(const ControlProblem<3>& p, Vec5& u) noexcept {
  xi_(1) = 0.0;  // no ia integral with the IA locked
  const StepInfo info = run<3>(p, c3_, ff3_, estimation::kLockedKeep, u);
  check_request(p.u_min, p.u_max, u);
  return info;
}

}  // namespace difflock::control
