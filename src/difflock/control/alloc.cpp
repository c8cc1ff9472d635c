// Run time of the control-allocation controller (part of difflock::ecu): noexcept,
// allocation-free, a bounded number of matrix-vector products.
#include "difflock/control/alloc.hpp"

namespace difflock::control {

template <int N>
StepInfo AllocController::run(const ControlProblem<N>& p, const AllocMatrices<N>& c,
                              Vec5& u) const noexcept {
  StepInfo info;
  if (!problem_ok(p)) {
    safe_output(p.u_min, p.u_max, u);
    info.status = ControllerStatus::bad_input;
    return info;
  }
  Eigen::Matrix<double, N, 1> v = -(c.gain.cwiseProduct(p.omega - p.ref)) - c.G * p.force;
  v(0) += p.ref_avg_rate;
  unsigned mask = kAllocSubsets - 1;
  u.setZero();
  for (int i = 0; i < kInputs; ++i) {  // inputs without room are held at their bound
    if (p.u_min(i) == p.u_max(i)) {
      u(i) = p.u_min(i);
      mask &= ~(1u << i);
    }
  }
  for (int round = 0; round < kInputs && mask != 0; ++round) {
    info.qp_iterations = round + 1;
    Eigen::Matrix<double, N, 1> rest = v;
    for (int i = 0; i < kInputs; ++i) {
      if (!((mask >> i) & 1u)) rest -= c.B.col(i) * u(i);
    }
    const Vec5 uf = c.P[mask] * rest;
    bool clipped = false;
    for (int i = 0; i < kInputs; ++i) {
      if (!((mask >> i) & 1u)) continue;
      u(i) = uf(i);
      if (uf(i) < p.u_min(i) || uf(i) > p.u_max(i)) {
        u(i) = uf(i) < p.u_min(i) ? p.u_min(i) : p.u_max(i);
        mask &= ~(1u << i);
        clipped = true;
      }
    }
    if (!clipped) break;
  }
  info.status = u.allFinite() ? ControllerStatus::ok : ControllerStatus::bad_input;
  if (!u.allFinite()) safe_output(p.u_min, p.u_max, u);
  return info;
}

StepInfo AllocController::step(const ControlProblem<4>& p, Vec5& u) noexcept {
  const StepInfo info = run<4>(p, cal_.open, u);
  check_request(p.u_min, p.u_max, u);
  return info;
}

StepInfo AllocController::step(const ControlProblem<3>& p, Vec5& u) noexcept {
  const StepInfo info = run<3>(p, cal_.locked, u);
  check_request(p.u_min, p.u_max, u);
  return info;
}

}  // namespace difflock::control
