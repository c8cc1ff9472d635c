#include "difflock/control/controller.hpp"

#include <stdexcept>

#include "difflock/control/lqr.hpp"
#include "difflock/control/mpc.hpp"
#include "difflock/control/smc.hpp"

namespace difflock::control {

Eigen::VectorXd map_weights(int n_states, double w_avg, double w_primary, double w_secondary) {
  Eigen::VectorXd w(n_states);
  if (n_states == estimation::kOpenStates) {
    w << w_avg, w_primary, w_secondary, w_secondary;  // IA being synchronized
  } else if (n_states == estimation::kLockedStates) {
    w << w_avg, w_primary, w_primary;  // both IW being synchronized
  } else {
    throw std::invalid_argument("map_weights: expected 4 (open) or 3 (IA locked) states");
  }
  return w;
}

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

std::unique_ptr<SyncController> make_controller(const ControlConfig& config,
                                                const estimation::TransformedModel& open,
                                                const estimation::TransformedModel& locked,
                                                double Ts_s) {
  validate(config);
  if (open.ia_locked || !locked.ia_locked) {
    throw std::invalid_argument("make_controller: expected an open and an IA-locked model");
  }
  if (!(std::isfinite(Ts_s) && Ts_s > 0.0)) {
    throw std::invalid_argument("make_controller: Ts must be finite and > 0");
  }
  switch (config.controller) {
    case ControllerKind::none:
      return nullptr;
    case ControllerKind::lqr:
      return std::make_unique<LqrController>(config.lqr, open, locked, Ts_s);
    case ControllerKind::mpc:
      return std::make_unique<MpcController>(config.mpc, open, locked, Ts_s);
    case ControllerKind::smc:
      return std::make_unique<SmcController>(config.smc, open, locked);
  }
  return nullptr;
}

}  // namespace difflock::control
