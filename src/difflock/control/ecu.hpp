#pragma once
// The ECU: tire-force estimator + lock supervisor + synchronization controller behind the
// plain boundary of ecu_io.hpp. This is what the simulator (or an ECU) runs every Ts.
// Ecu::tick, the steps it calls and the construction from a Calibration form difflock::ecu
// (the run-time core: no toml++, LAPACK, exceptions or allocation); calibrate(), the
// constructor from an EcuDesign and make_ecu are design time (ecu_design.cpp, in
// difflock::control). The config readers below are in control/tuning.hpp and
// estimation/estimator_tuning.hpp. Design and run time meet in the Calibration
// (calibration.hpp): the constructor from an EcuDesign is Ecu(calibrate(design)), so an ECU
// built from a calibration file behaves bit for bit like the one the simulator runs.
//
//   difflock::control::EcuDesign design;
//   design.vehicle = {...};            // m, r, J_e at the transmission output in the
//                                      // engaged gear, J_w, N_IA, N_IW, brake capacity
//   design.config = difflock::control::from_config(root, ControllerKind::smc);
//   design.estimator = difflock::estimation::from_config(root.table("estimator"));
//   const auto cal = difflock::control::calibrate(design);  // design time: may throw
//   difflock::control::Ecu ecu(cal);                   // run time: no throw, no allocation
//   ...
//   ecu.tick(input, output);                           // every Ts: noexcept, no allocation
//   const EcuDiagnostics& d = ecu.diagnostics();       // est_*, ref_*, status for logging
//
// One tick:
//  1. estimator update with y = [ω_1..ω_4, v], u_applied = [delivered engine torque,
//     brake requests of the previous tick (0 when not overriding)], grade, IA switch;
//  2. supervisor step (activation, phase, lock requests, references, faults), then the
//     actuator monitor (actuator_monitor.hpp) on the torques commanded at the previous tick:
//     an engine not following its request or wheels not responding to the commanded brake
//     torques abort with AbortReason::actuator_fault (not once done: the locks are in);
//  3. while synchronizing: limits from the engine mode, controller step on the model of the
//     current IA configuration; a controller failure aborts (AbortReason::controller_fault);
//  4. output: engine_override and the requests while synchronizing; otherwise the driver's
//     request passed through with engine_override = false and brakes 0.
// Limits: brakes 0 ≤ u_b ≤ vehicle.brake_capacity_Nm; engine by EngineMode:
//   zero [0, 0]; driver_hold [h, h] (h = driver request the tick before activation, clipped
//   to [0, engine max]); free [0, engine_max_torque_Nm]; limit_only [0, driver request]
//   (engine.limit_reference: live = this tick's request, held = h). With
//   supervisor.driver_speed_bound_mps = b > 0 the upper engine limit is then capped by the
//   speed governor of supervisor.hpp (driver_speed_cap_Nm: the torque that holds the
//   speed, minus a proportional term in the margin to v_d + b with a lead of the engine's
//   dead time and lag), also below the driver's request (the lower limit follows when
//   above it), so the ECU never drives the estimated speed above v_d + b (v_d: the
//   estimated speed at activation).

#include <memory>

#include "difflock/control/actuator_monitor.hpp"
#include "difflock/control/alloc.hpp"
#include "difflock/control/calibration.hpp"
#include "difflock/control/controller.hpp"
#include "difflock/control/ecu_io.hpp"
#include "difflock/control/lqr.hpp"
#include "difflock/control/mpc.hpp"
#include "difflock/control/mpc_act.hpp"
#include "difflock/control/smc.hpp"
#include "difflock/control/smc_exp.hpp"
#include "difflock/control/supervisor.hpp"
#include "difflock/control/tuning_types.hpp"
#include "difflock/estimation/model.hpp"
#include "difflock/estimation/tire_force_kf.hpp"

namespace difflock::control {

/// Everything the ECU is designed from (design time).
struct EcuDesign {
  estimation::VehicleParams vehicle;
  double Ts_s = 0.01;  ///< ECU period
  ControlConfig config;
  estimation::EstimatorTuning estimator;
};

/// Builds the transformed models used by the ECU (6x4 open and IA locked).
estimation::TransformedModel ecu_model(const estimation::VehicleParams& vehicle, bool ia_locked);

/// Design time: the calibration of `design` (models, Kalman gains, discretization, controller
/// gains and condensed QP matrices, validated settings). Throws InputError for a bad tuning,
/// std::invalid_argument / std::runtime_error for bad parameters or unsolvable Riccati
/// equations.
Calibration calibrate(const EcuDesign& design);

class Ecu {
 public:
  /// Run time: from a calibration, trusted as it is (no throw, no allocation). Data from
  /// outside go through validate_calibration (calibration_json.hpp) first.
  explicit Ecu(const Calibration& calibration) noexcept;
  /// Design time: Ecu(calibrate(design)); throws as calibrate() does.
  explicit Ecu(const EcuDesign& design);

  void tick(const EcuInput& in, EcuOutput& out) noexcept;
  const EcuDiagnostics& diagnostics() const noexcept { return diag_; }
  /// Back to power-on state (estimator uninitialized, supervisor inactive).
  void reset() noexcept;

  const Calibration& calibration() const noexcept { return cal_; }
  const estimation::TireForceEstimator& estimator() const noexcept { return estimator_; }
  /// The controller of calibration().controller, nullptr for ControllerKind::none.
  const SyncController* controller() const noexcept {
    return const_cast<Ecu*>(this)->active_controller();
  }
  const ActuatorMonitor& actuator_monitor() const noexcept { return monitor_; }

 private:
  /// `v_excess_mps`: estimated speed minus the driver's, `accel_mps2` the estimated
  /// acceleration, `ia_locked` the model in use (supervisor.driver_speed_bound_mps).
  void limits(const EcuInput& in, double hold_Nm, double v_excess_mps, double accel_mps2,
              bool ia_locked, Vec5& lo, Vec5& hi) const noexcept;
  /// Per-tick invariants of the output (common/invariant.hpp; no-op unless enabled).
  void check_output(const EcuOutput& out, const Vec5& lo, const Vec5& hi) const noexcept;

  SyncController* active_controller() noexcept;

  // Plain values only (no pointer into itself), so an Ecu can be copied as a whole: its
  // state is its value (the FMU's get/set state relies on that). Each controller kind is
  // held in place (no allocation); only the one of cal_.controller ever steps.
  Calibration cal_;
  estimation::TireForceEstimator estimator_;
  Supervisor supervisor_;
  LqrController lqr_;
  MpcController mpc_;
  SmcController smc_;
  MpcActController mpc_act_;
  SmcExpController smc_exp_;
  AllocController alloc_;
  ActuatorMonitor monitor_;
  SpeedGovernor governor_open_, governor_locked_;  ///< supervisor.driver_speed_bound_mps
  double last_engine_request_Nm_ = 0.0;
  Vec5 last_brakes_ = Vec5::Zero();  // index 0 unused
  bool last_override_ = false;
  EcuDiagnostics diag_;
};

std::unique_ptr<Ecu> make_ecu(const EcuDesign& design);

}  // namespace difflock::control
