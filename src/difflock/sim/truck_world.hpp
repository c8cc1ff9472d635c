#pragma once
// The simulated world of the plant module behind sim::PlantModel: the truck plant, its
// road, the ECU sensors (sampled at the ECU tick) and the PI driver.
//
// The world starts at steady state at the entry speed on the approach (all locks open,
// then the sim.lock_at_start locks closed by hand); the sensors' noise generator and the
// driver integrator restart on every reset(), so a run is a pure function of its config.

#include <memory>

#include "difflock/plant/driver.hpp"
#include "difflock/plant/plant.hpp"
#include "difflock/plant/road.hpp"
#include "difflock/plant/sensors.hpp"
#include "difflock/plant/truck_params.hpp"
#include "difflock/sim/plant_model.hpp"

namespace difflock::sim {

/// Everything needed to build a world (design time, immutable, shared by threads).
struct TruckWorldSetup {
  plant::TruckParams truck;
  std::shared_ptr<const plant::Road> road;
  plant::PlantConfig plant;  ///< layout, gear, clutch; h_s is set per instance
  plant::SensorParams sensors;
  plant::DriverParams driver;
  double entry_speed_mps = 40.0 / 3.6;
  double road_end_m = 1e300;  ///< steer-axle position past which the road has ended
};

class TruckWorld final : public PlantModel {
 public:
  TruckWorld(std::shared_ptr<const TruckWorldSetup> setup, double h_s,
             const std::array<bool, kDiffs>& locked);
  void reset() override;
  PlantHealth step(const PlantCommand& cmd) noexcept override;
  const PlantTruth& truth() const noexcept override {
    if (truth_stale_) complete_truth();
    return truth_;
  }
  const PlantTruth& step_truth() const noexcept override { return truth_; }
  void sense(control::EcuInput& in) noexcept override;
  double driver_request(double dt_s) noexcept override;
  double driver_speed_mps() const noexcept override { return driver_.v_ref_mps(); }

  const plant::Plant& plant() const noexcept { return plant_; }

 private:
  static plant::PlantConfig with_step(plant::PlantConfig c, double h_s) {
    c.h_s = h_s;
    return c;
  }
  /// The step_truth() fields (every step).
  void update_truth() noexcept;
  /// The others (when truth() is read).
  void complete_truth() const noexcept;

  std::shared_ptr<const TruckWorldSetup> keep_;  ///< keeps the road alive
  const TruckWorldSetup& setup_;
  plant::Plant plant_;
  plant::Sensors sensors_;
  plant::Driver driver_;
  std::array<plant::LockMask, kDiffs> bit_{};  ///< plant lock bit of ia, iw_front, iw_rear
  std::array<int, kDiffs> diff_{};             ///< plant differential index of each
  plant::LockMask hand_locks_ = 0;
  double measured_speed_mps_ = 0.0;
  plant::PlantInput input_;  ///< reused by step()
  mutable PlantTruth truth_;
  mutable bool truth_stale_ = false;
};

class TruckWorldFactory final : public PlantFactory {
 public:
  explicit TruckWorldFactory(TruckWorldSetup setup)
      : setup_(std::make_shared<const TruckWorldSetup>(std::move(setup))) {}
  std::unique_ptr<PlantModel> create(double h_s,
                                     const std::array<bool, kDiffs>& locked) const override;
  const TruckWorldSetup& setup() const noexcept { return *setup_; }

 private:
  std::shared_ptr<const TruckWorldSetup> setup_;
};

}  // namespace difflock::sim
