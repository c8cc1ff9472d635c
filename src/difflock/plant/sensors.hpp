#pragma once
// ECU sensors (DESIGN.md section 3.7): wheel-speed sensors on the driven wheels, the
// vehicle speed from the undriven steer-axle wheels, lock-engaged switches and the known
// grade. White Gaussian noise from a seeded portable generator; the runner samples at the
// ECU rate.

#include <toml++/toml.h>

#include <array>
#include <cstdint>

#include "difflock/common/config.hpp"
#include "difflock/plant/plant.hpp"
#include "difflock/plant/random.hpp"

namespace difflock::plant {

/// `[sensors]` table.
struct SensorParams {
  double wheel_speed_noise_radps = 0.05;  ///< standard deviation
  double speed_noise_mps = 0.02;          ///< standard deviation
  std::uint64_t seed = 7;
};
SensorParams sensors_from_config(const ConfigTable& table);
void to_config(const SensorParams& p, toml::table& out);

struct SensorReading {
  double t_s = 0.0;
  int n_wheels = 0;
  std::array<double, kMaxWheels> wheel_speed_radps{};
  double vehicle_speed_mps = 0.0;  ///< r * (steer wheel speed) + noise
  LockMask locks_engaged = 0;
  double grade_rad = 0.0;
};

class Sensors {
 public:
  explicit Sensors(const SensorParams& p = {}) noexcept : p_(p), rng_(p.seed) {}
  /// One noisy sample of the plant's true signals. noexcept, allocation-free.
  SensorReading sample(const PlantOutputs& y, double grade_rad) noexcept;

 private:
  SensorParams p_;
  Rng rng_;
};

}  // namespace difflock::plant
