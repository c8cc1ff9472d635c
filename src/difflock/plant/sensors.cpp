#include "difflock/plant/sensors.hpp"

namespace difflock::plant {

SensorParams sensors_from_config(const ConfigTable& t) {
  const SensorParams d;
  SensorParams p;
  p.wheel_speed_noise_radps =
      t.number("wheel_speed_noise_radps", d.wheel_speed_noise_radps,
               NumberRule::closed(0.0, 5.0, "below the clutch window scale; ABS sensors: 0.05"));
  p.speed_noise_mps = t.number("speed_noise_mps", d.speed_noise_mps,
                               NumberRule::closed(0.0, 2.0, "below walking pace"));
  p.seed = static_cast<std::uint64_t>(t.integer("seed", static_cast<long long>(d.seed), 0));
  t.finish();
  return p;
}

void to_config(const SensorParams& p, toml::table& o) {
  o.insert_or_assign("wheel_speed_noise_radps", p.wheel_speed_noise_radps);
  o.insert_or_assign("speed_noise_mps", p.speed_noise_mps);
  o.insert_or_assign("seed", static_cast<int64_t>(p.seed));
}

SensorReading Sensors::sample(const PlantOutputs& y, double grade_rad) noexcept {
  SensorReading s;
  s.t_s = y.t_s;
  s.n_wheels = y.n_wheels;
  for (int i = 0; i < y.n_wheels; ++i) {
    const auto k = static_cast<std::size_t>(i);
    s.wheel_speed_radps[k] = y.omega_radps[k] + p_.wheel_speed_noise_radps * rng_.normal();
  }
  s.vehicle_speed_mps = y.v_mps + p_.speed_noise_mps * rng_.normal();
  s.locks_engaged = y.locks;
  s.grade_rad = grade_rad;
  return s;
}

}  // namespace difflock::plant
