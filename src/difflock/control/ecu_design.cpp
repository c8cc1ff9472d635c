// Design time of the ECU: models, Kalman and controller gains (may throw). The run-time
// tick is in ecu.cpp (difflock::ecu).
#include "difflock/control/ecu.hpp"

#include <memory>

#include "difflock/control/tuning.hpp"

namespace difflock::control {

estimation::TransformedModel ecu_model(const estimation::VehicleParams& vehicle, bool ia_locked) {
  return estimation::derived_six_by_four_model(vehicle, ia_locked);
}

Ecu::Ecu(const EcuDesign& design)
    : design_(design),
      open_(ecu_model(design.vehicle, false)),
      locked_(ecu_model(design.vehicle, true)),
      estimator_(open_, locked_, design.vehicle, design.estimator, design.Ts_s),
      supervisor_(design.config.supervisor, design.vehicle.wheel_radius_m),
      controller_(make_controller(design.config, open_, locked_, design.Ts_s)),
      monitor_(design.config.monitor, open_, locked_, design.vehicle, design.Ts_s) {}

std::unique_ptr<Ecu> make_ecu(const EcuDesign& design) {
  return std::make_unique<Ecu>(design);
}

}  // namespace difflock::control
