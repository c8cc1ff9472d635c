// Run-time helpers of every controller's step (part of difflock::ecu): noexcept.
#include "difflock/control/controller.hpp"

#include <cmath>

namespace difflock::control {

StepInfo output_from_qp(const linalg::BoxQpResult<kInputs>& res, const Vec5& u_min,
                        const Vec5& u_max, Vec5& u) noexcept {
  StepInfo info;
  info.qp_iterations = res.iterations;
  if (res.status == linalg::BoxQpStatus::not_convex ||
      res.status == linalg::BoxQpStatus::bad_input) {
    safe_output(u_min, u_max, u);
    info.status = ControllerStatus::qp_failed;
    return info;
  }
  u = res.x;
  info.status = res.status == linalg::BoxQpStatus::optimal ? ControllerStatus::ok
                                                           : ControllerStatus::qp_max_iterations;
  return info;
}

void safe_output(const Vec5& u_min, const Vec5& u_max, Vec5& u) noexcept {
  for (int i = 0; i < kInputs; ++i) {
    const double lo = u_min(i);
    const double hi = u_max(i);
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi)) {
      u(i) = 0.0;
    } else {
      u(i) = lo > 0.0 ? lo : (hi < 0.0 ? hi : 0.0);
    }
  }
}

}  // namespace difflock::control
