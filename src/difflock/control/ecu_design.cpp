// Design time of the ECU: the calibration (models, Kalman and controller gains, validated
// settings; may throw). The construction from a calibration and the run-time tick are in
// ecu.cpp (difflock::ecu).
#include "difflock/control/ecu.hpp"

#include <memory>

#include "difflock/control/tuning.hpp"

namespace difflock::control {

estimation::TransformedModel ecu_model(const estimation::VehicleParams& vehicle, bool ia_locked) {
  return estimation::derived_six_by_four_model(vehicle, ia_locked);
}

Calibration calibrate(const EcuDesign& design) {
  const estimation::TransformedModel open = ecu_model(design.vehicle, false);
  const estimation::TransformedModel locked = ecu_model(design.vehicle, true);
  Calibration c;
  c.Ts_s = design.Ts_s;
  c.controller = design.config.controller;
  c.engine_mode = design.config.engine.mode;
  c.limit_reference = design.config.engine.limit_reference;
  c.vehicle.mass_kg = design.vehicle.mass_kg;
  c.vehicle.gravity_mps2 = design.vehicle.gravity_mps2;
  c.vehicle.wheel_radius_m = design.vehicle.wheel_radius_m;
  c.vehicle.brake_capacity_Nm = design.vehicle.brake_capacity_Nm;
  // Each part is designed (and validated) by its design-time constructor, in the order the
  // ECU always built them, and its run-time data taken over as they are.
  // The estimator's brake_input = actuator_model uses the ECU's nominal brake actuator.
  estimation::EstimatorTuning estimator = design.estimator;
  estimator.brake_dead_time_s = design.config.actuators.brake_dead_time_s;
  estimator.brake_lag_s = design.config.actuators.brake_lag_s;
  estimator.brake_rate_limit_Nm_per_s = design.config.actuators.brake_rate_limit_Nm_per_s;
  c.estimator = estimation::TireForceEstimator(open, locked, design.vehicle, estimator, design.Ts_s)
                    .calibration();
  c.supervisor = Supervisor(design.config.supervisor, design.vehicle.wheel_radius_m).config();
  const std::unique_ptr<SyncController> controller =
      make_controller(design.config, open, locked, design.Ts_s);
  switch (design.config.controller) {
    case ControllerKind::none:
      break;
    case ControllerKind::lqr:
      c.lqr = static_cast<const LqrController&>(*controller).calibration();
      break;
    case ControllerKind::mpc:
      c.mpc = static_cast<const MpcController&>(*controller).calibration();
      break;
    case ControllerKind::smc:
      c.smc = static_cast<const SmcController&>(*controller).calibration();
      break;
    case ControllerKind::mpc_act:
      c.mpc_act = static_cast<const MpcActController&>(*controller).calibration();
      break;
    case ControllerKind::smc_exp:
      c.smc_exp = static_cast<const SmcExpController&>(*controller).calibration();
      break;
    case ControllerKind::alloc:
      c.alloc = static_cast<const AllocController&>(*controller).calibration();
      break;
  }
  c.monitor = ActuatorMonitor(design.config.monitor, open, locked, design.vehicle, design.Ts_s)
                  .calibration();
  return c;
}

Ecu::Ecu(const EcuDesign& design) : Ecu(calibrate(design)) {}

std::unique_ptr<Ecu> make_ecu(const EcuDesign& design) {
  return std::make_unique<Ecu>(design);
}

}  // namespace difflock::control
