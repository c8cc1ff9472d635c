// Names of the tuning enums (part of difflock::ecu: no allocation, noexcept).
#include "difflock/control/tuning_types.hpp"

namespace difflock::control {

std::string_view to_string(ControllerKind k) noexcept {
  switch (k) {
    case ControllerKind::none:
      return "none";
    case ControllerKind::lqr:
      return "lqr";
    case ControllerKind::mpc:
      return "mpc";
    case ControllerKind::smc:
      return "smc";
    case ControllerKind::mpc_act:
      return "mpc_act";
    case ControllerKind::smc_exp:
      return "smc_exp";
    case ControllerKind::alloc:
      return "alloc";
  }
  return "none";
}

std::string_view to_string(EngineMode m) noexcept {
  switch (m) {
    case EngineMode::zero:
      return "zero";
    case EngineMode::driver_hold:
      return "driver_hold";
    case EngineMode::free:
      return "free";
    case EngineMode::limit_only:
      return "limit_only";
  }
  return "free";
}

std::string_view to_string(RefSidePolicy p) noexcept {
  return p == RefSidePolicy::keep_sign ? "keep_sign" : "yaw_cancel";
}

std::string_view to_string(LimitReference r) noexcept {
  return r == LimitReference::held ? "held" : "live";
}

std::string_view to_string(LqrFeedforward f) noexcept {
  return f == LqrFeedforward::pinv_saturate ? "pinv_saturate" : "allocated";
}

}  // namespace difflock::control
