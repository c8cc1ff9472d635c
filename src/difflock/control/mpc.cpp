// Run time of the one-step MPC (part of difflock::ecu): noexcept, allocation-free.
#include "difflock/control/mpc.hpp"

namespace difflock::control {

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
