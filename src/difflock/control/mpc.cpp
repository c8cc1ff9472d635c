#include "difflock/control/mpc.hpp"

namespace difflock::control {

namespace {

template <int N, class C>
void fill(C& c, const estimation::TransformedModel& m, const MpcTuning& t, double Ts) {
  estimation::validate_model(m);
  const Eigen::MatrixXd Bd = Ts * m.B_t;
  const Eigen::VectorXd q = map_weights(N, t.q[0], t.q[1], t.q[2]);
  Eigen::VectorXd r(kInputs);
  for (int i = 0; i < kInputs; ++i)
    r(i) = t.r[static_cast<std::size_t>(i)];
  const Eigen::MatrixXd M = Bd.transpose() * q.asDiagonal();
  c.M = M;
  c.H = M * Bd;
  c.H.diagonal() += r;
  c.G_d = Ts * m.G_t;
}

}  // namespace

MpcController::MpcController(const MpcTuning& tuning, const estimation::TransformedModel& open,
                             const estimation::TransformedModel& locked, double Ts_s) {
  fill<4>(c4_, open, tuning, Ts_s);
  fill<3>(c3_, locked, tuning, Ts_s);
}

template <int N>
StepInfo MpcController::run(const ControlProblem<N>& p, const Config<N>& c, Vec5& u) noexcept {
  StepInfo info;
  if (!problem_ok(p)) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    return info;
  }
  const Eigen::Matrix<double, N, 1> pred = p.omega + c.G_d * p.force - p.ref;
  const Vec5 f = c.M * pred;
  return output_from_qp(qp_.solver().solve(c.H, f, p.u_min, p.u_max), p.u_min, p.u_max, u);
}

StepInfo MpcController::step(const ControlProblem<4>& p, Vec5& u) noexcept {
  return qp_controller_step(qp_, p, u, [&]() noexcept { return run<4>(p, c4_, u); });
}

StepInfo MpcController::step(const ControlProblem<3>& p, Vec5& u) noexcept {
  return qp_controller_step(qp_, p, u, [&]() noexcept { return run<3>(p, c3_, u); });
}

}  // namespace difflock::control
