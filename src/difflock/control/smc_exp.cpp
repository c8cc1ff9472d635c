// Run time of the exponential-reaching-law SMC (part of difflock::ecu): noexcept,
// allocation-free.
#include "difflock/control/smc_exp.hpp"

#include <algorithm>
#include <cmath>

namespace difflock::control {

double SmcExpController::reaching_gain(double k, double s) const noexcept {
  const double n = cal_.delta0 + (1.0 - cal_.delta0) * std::exp(-cal_.alpha_per_radps *
                                                                std::pow(std::abs(s), cal_.p));
  return k / n;
}

template <int N>
StepInfo SmcExpController::run(const ControlProblem<N>& p, const SmcMatrices<N>& c,
                               Vec5& u) noexcept {
  StepInfo info;
  if (!problem_ok(p)) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    return info;
  }
  Eigen::Matrix<double, N, 1> rhs = c.G * p.force;
  rhs(0) -= p.ref_avg_rate;
  for (int i = 0; i < N; ++i) {
    const double s = p.omega(i) - p.ref(i);
    rhs(i) +=
        reaching_gain(c.k(i), s) * std::clamp(s * inv_phi_, -1.0, 1.0) + cal_.lambda_per_s * s;
  }
  const Vec5 f = c.M * rhs;
  return output_from_qp(qp_.solver().solve(c.H, f, p.u_min, p.u_max), p.u_min, p.u_max, u);
}

StepInfo SmcExpController::step(const ControlProblem<4>& p, Vec5& u) noexcept {
  return qp_controller_step(qp_, p, u, [&]() noexcept { return run<4>(p, cal_.open, u); });
}

StepInfo SmcExpController::step(const ControlProblem<3>& p, Vec5& u) noexcept {
  return qp_controller_step(qp_, p, u, [&]() noexcept { return run<3>(p, cal_.locked, u); });
}

}  // namespace difflock::control
