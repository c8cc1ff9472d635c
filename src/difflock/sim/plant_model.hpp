#pragma once
// What the closed-loop runner needs from the simulated world (truck, road, driver,
// sensors), independent of how the plant module implements it.
//
// The runner drives a PlantModel at the fixed plant step h and samples it at the ECU
// period Ts. The adapter to the plant module (plant_adapter.cpp) implements it; tests may
// implement it with closed-form worlds. All run-time members are noexcept and must not
// allocate. One instance belongs to one run at a time.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>

#include "difflock/control/ecu_io.hpp"

namespace difflock::sim {

inline constexpr int kWheels = control::kDrivenWheels;  ///< driven wheels 1 FL, 2 FR, 3 RL, 4 RR
inline constexpr int kDiffs = control::kDifferentials;  ///< ia, iw_front, iw_rear

/// Commands applied to the actuator models for the next plant step.
struct PlantCommand {
  double engine_request_Nm = 0.0;                  ///< transmission-output torque request
  std::array<double, kWheels> brake_request_Nm{};  ///< per driven wheel end
  std::array<bool, kDiffs> lock_request{};         ///< dog clutch requests
};

/// True plant signals after a step (what trace.csv and the metrics use).
struct PlantTruth {
  double t_s = 0.0;
  double x_m = 0.0;     ///< travelled distance
  double v_mps = 0.0;   ///< longitudinal speed
  double a_mps2 = 0.0;  ///< true longitudinal acceleration dv/dt at t_s
  std::array<double, kWheels> omega_radps{};
  std::array<double, kWheels> F_N{};     ///< longitudinal tire forces
  std::array<double, kWheels> Fz_N{};    ///< normal loads
  std::array<double, kWheels> mu{};      ///< peak friction under each driven wheel
  double T_e_Nm = 0.0;                   ///< delivered engine torque at the transmission output
  std::array<double, kWheels> T_b_Nm{};  ///< delivered brake torques (magnitudes, >= 0)
  std::array<bool, kDiffs> locked{};     ///< true lock state of each dog clutch
  /// Speed difference across each dog clutch (ia, iw_front, iw_rear), the signal its
  /// engagement window judges: mean speed of the differential's branch 0 minus branch 1 at
  /// the differential (the differential-side nodes of the half shafts, not the wheel ends).
  std::array<double, kDiffs> lock_dw_radps{};
  double yaw_moment_Nm = 0.0;      ///< yaw moment of the longitudinal forces (2.2)
  double shock_energy_J = 0.0;     ///< kinetic energy lost in lock engagements, cumulative
  double engine_speed_rpm = 0.0;   ///< crank speed (>= 0)
  bool clutch_engaged = true;      ///< AMT friction clutch locked (not slipping, not open)
  double clutch_slip_radps = 0.0;  ///< crank minus gearbox-input speed
  /// Propeller-shaft torque at the transmission output and the half-shaft torques (on the
  /// wheel, drive direction), step means; 0 for a rigid driveline.
  double T_shaft_prop_Nm = 0.0;
  std::array<double, kWheels> T_halfshaft_Nm{};
  bool road_end = false;  ///< the vehicle has passed the end of the modelled road
};

/// Health of the world after a step.
enum class PlantHealth : std::uint8_t {
  ok,
  non_finite,  ///< a state became NaN/inf: the run ends with failure "plant:non_finite"
  stalled,     ///< the engine stalled: the run ends with failure "stalled"
};

class PlantModel {
 public:
  virtual ~PlantModel() = default;
  /// Back to the scenario's initial state (steady state, seeds restarted, t = 0). Called
  /// before the loop (design time for the run): may throw InputError, e.g. when the engine
  /// cannot hold the entry speed.
  virtual void reset() = 0;
  /// Advances the world by the plant step h with `cmd` held over the step.
  virtual PlantHealth step(const PlantCommand& cmd) noexcept = 0;
  virtual const PlantTruth& truth() const noexcept = 0;
  /// What the runner reads after every plant step: t_s, x_m, v_mps, a_mps2, T_e_Nm, T_b_Nm,
  /// locked, yaw_moment_Nm, shock_energy_J and road_end are current; the other fields may
  /// lag until truth() is called (a world may complete them only when they are read: the
  /// trace samples them every trace_decimation steps).
  virtual const PlantTruth& step_truth() const noexcept { return truth(); }
  /// Samples the sensors (noise included) into the measurement fields of `in`: t_s,
  /// wheel speeds, speed, lock switches, grade, engine max and current torque.
  virtual void sense(control::EcuInput& in) noexcept = 0;
  /// The driver's PI speed controller, advanced by `dt_s`: its transmission-output engine
  /// torque request (the engine's upper limit during synchronization).
  virtual double driver_request(double dt_s) noexcept = 0;
  /// The speed the driver asks for (its PI controller's set speed), for the overspeed
  /// metric (metrics.hpp); NaN for a world without a speed-holding driver.
  virtual double driver_speed_mps() const noexcept {
    return std::numeric_limits<double>::quiet_NaN();
  }
};

/// Builds plant instances for one prepared configuration (design time; shared by threads,
/// so create() must not mutate the factory).
class PlantFactory {
 public:
  virtual ~PlantFactory() = default;
  /// A fresh world with plant step `h_s`, already reset(); the dog clutches in
  /// `locked_at_start` start engaged (hand-locked before the run).
  virtual std::unique_ptr<PlantModel> create(
      double h_s, const std::array<bool, kDiffs>& locked_at_start) const = 0;
};

}  // namespace difflock::sim
