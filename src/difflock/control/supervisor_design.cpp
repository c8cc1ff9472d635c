// Design time of the supervisor: validates its configuration (may throw). The run-time
// state machine is in supervisor.cpp (difflock::ecu).
#include "difflock/control/supervisor.hpp"

#include <cmath>
#include <stdexcept>

#include "difflock/control/tuning.hpp"

namespace difflock::control {

Supervisor::Supervisor(const SupervisorConfig& config, double wheel_radius_m)
    : cfg_(config), r_m_(wheel_radius_m) {
  ControlConfig c;
  c.supervisor = config;
  validate(c);
  if (!(std::isfinite(wheel_radius_m) && wheel_radius_m > 0.0)) {
    throw std::invalid_argument("supervisor: wheel radius must be finite and > 0");
  }
  reset();
}

}  // namespace difflock::control
