// Design time of the controllers: the factory and the weight maps (may throw). The run-time
// helpers shared by every controller's step are in controller.cpp (difflock::ecu).
#include "difflock/control/controller.hpp"

#include <stdexcept>

#include "difflock/control/alloc.hpp"
#include "difflock/control/lqr.hpp"
#include "difflock/control/mpc.hpp"
#include "difflock/control/mpc_act.hpp"
#include "difflock/control/smc.hpp"
#include "difflock/control/smc_exp.hpp"
#include "difflock/control/tuning.hpp"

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
    case ControllerKind::mpc_act:
      return std::make_unique<MpcActController>(config.mpc_act, config.actuators, open, locked,
                                                Ts_s);
    case ControllerKind::smc_exp:
      return std::make_unique<SmcExpController>(config.smc_exp, open, locked);
    case ControllerKind::alloc:
      return std::make_unique<AllocController>(config.alloc, open, locked);
  }
  return nullptr;
}

}  // namespace difflock::control
