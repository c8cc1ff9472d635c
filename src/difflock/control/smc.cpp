// Run time of the sliding-mode controller (part of difflock::ecu): noexcept, allocation-free.
#include "difflock/control/smc.hpp"

#include <algorithm>

namespace difflock::control {

template <int N>
StepInfo SmcController::run(const ControlProblem<N>& p, const Config<N>& c, Vec5& u) noexcept {
  StepInfo info;
  if (!problem_ok(p)) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    return info;
  }
  Eigen::Matrix<double, N, 1> rhs = c.G * p.force;
  rhs(0) -= p.ref_avg_rate;
  for (int i = 0; i < N; ++i) {
    const double s = (p.omega(i) - p.ref(i)) * inv_phi_;
    rhs(i) += c.k(i) * std::clamp(s, -1.0, 1.0);
  }
  const Vec5 f = c.M * rhs;
  return output_from_qp(qp_.solver().solve(c.H, f, p.u_min, p.u_max), p.u_min, p.u_max, u);
}

StepInfo SmcController::step(const ControlProblem<4>& p, Vec5& u) noexcept {
  return qp_controller_step(qp_, p, u, [&]() noexcept { return run<4>(p, c4_, u); });
}

StepInfo SmcController::step(const ControlProblem<3>& p, Vec5& u) noexcept {
  return qp_controller_step(qp_, p, u, [&]() noexcept { return run<3>(p, c3_, u); });
}

}  // namespace difflock::control
