#pragma once
// Fault injection (issue 7 item 2): a scenario's [faults] table turns a healthy world into
// one with a failing sensor, actuator or switch, so the supervisor's fault handling can be
// tested closed loop. All faults are off by default.
//
//   [faults]
//   wheel_speed = "none"        # "stuck" | "dropout" | "nan": wheel-speed sensor of
//   wheel_speed_wheel = 1       #   driven wheel 1..4 (1 FL, 2 FR, 3 RL, 4 RR) from
//   wheel_speed_t_s = 0.0       #   time t on. stuck: holds its first reading at/after t;
//                               #   dropout: reads 0 rad/s; nan: reads NaN
//   speed_bias_mps = 0.0        # added to the vehicle-speed sensor from speed_bias_t_s on
//   speed_bias_t_s = 0.0
//   brake = "none"              # "stuck_zero" | "stuck_full": brake actuator of driven
//   brake_wheel = 1             #   wheel 1..4 ignores its request from brake_t_s on and
//   brake_t_s = 0.0             #   delivers 0, or the brake capacity (truck.brake_capacity_Nm)
//   engine = "none"             # "stuck" | "zero": from engine_t_s on the engine ignores the
//   engine_t_s = 0.0            #   request and holds the request of that moment, or gives 0
//   lock_switch = "none"        # "ia" | "iw_front" | "iw_rear": that lock-engaged switch
//                               #   never reports (the clutch itself still engages)
//
// The faults sit between the runner and the world (FaultyPlant decorates any PlantModel):
// commands are altered before the actuators, measurements after the sensors. The plant's
// physics (and so the dog clutch's engagement window) is untouched, and the driver's own
// speed reading stays healthy (only the ECU's sensors fail).

#include <memory>
#include <string>

#include <toml++/toml.h>

#include "difflock/common/config.hpp"
#include "difflock/sim/plant_model.hpp"

namespace difflock::sim {

enum class WheelSpeedFault : std::uint8_t { none, stuck, dropout, nan };
enum class BrakeFault : std::uint8_t { none, stuck_zero, stuck_full };
enum class EngineFault : std::uint8_t { none, stuck, zero };

struct FaultConfig {
  WheelSpeedFault wheel_speed = WheelSpeedFault::none;
  int wheel_speed_wheel = 1;  ///< 1-based driven wheel
  double wheel_speed_t_s = 0.0;
  double speed_bias_mps = 0.0;
  double speed_bias_t_s = 0.0;
  BrakeFault brake = BrakeFault::none;
  int brake_wheel = 1;  ///< 1-based driven wheel
  double brake_t_s = 0.0;
  EngineFault engine = EngineFault::none;
  double engine_t_s = 0.0;
  int lock_switch =
      -1;  ///< differential whose switch never reports (0 ia, 1 iw_front, 2 iw_rear), -1 none

  /// True when any fault is configured.
  bool any() const noexcept;
};

/// Reads [faults] (absent: no faults). Throws InputError (file, line, key).
FaultConfig faults_from_config(const ConfigTable& t);
void to_config(const FaultConfig& f, toml::table& out);

/// A world with the configured faults; `inner` is the healthy world (owned).
class FaultyPlant final : public PlantModel {
 public:
  FaultyPlant(std::unique_ptr<PlantModel> inner, const FaultConfig& faults,
              double brake_full_Nm) noexcept;
  void reset() override;
  PlantHealth step(const PlantCommand& cmd) noexcept override;
  const PlantTruth& truth() const noexcept override { return inner_->truth(); }
  const PlantTruth& step_truth() const noexcept override { return inner_->step_truth(); }
  void sense(control::EcuInput& in) noexcept override;
  double driver_request(double dt_s) noexcept override { return inner_->driver_request(dt_s); }
  double driver_speed_mps() const noexcept override { return inner_->driver_speed_mps(); }
  /// The healthy world inside (e.g. to read a TruckWorld's clutch log).
  const PlantModel& healthy() const noexcept { return *inner_; }

 private:
  std::unique_ptr<PlantModel> inner_;
  FaultConfig f_;
  double brake_full_Nm_;
  bool have_stuck_wheel_ = false;
  double stuck_wheel_radps_ = 0.0;
  bool have_stuck_engine_ = false;
  double stuck_engine_Nm_ = 0.0;
};

/// Wraps a healthy world factory; create() returns a FaultyPlant (or the healthy world when
/// no fault is configured).
class FaultyPlantFactory final : public PlantFactory {
 public:
  FaultyPlantFactory(std::shared_ptr<const PlantFactory> inner, const FaultConfig& faults,
                     double brake_full_Nm)
      : inner_(std::move(inner)), faults_(faults), brake_full_Nm_(brake_full_Nm) {}
  std::unique_ptr<PlantModel> create(double h_s,
                                     const std::array<bool, kDiffs>& locked) const override;
  const FaultConfig& faults() const noexcept { return faults_; }
  const PlantFactory& healthy() const noexcept { return *inner_; }

 private:
  std::shared_ptr<const PlantFactory> inner_;
  FaultConfig faults_;
  double brake_full_Nm_;
};

}  // namespace difflock::sim
