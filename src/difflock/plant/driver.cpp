#include "difflock/plant/driver.hpp"

#include <algorithm>

namespace difflock::plant {

DriverParams driver_from_config(const ConfigTable& t) {
  const DriverParams d;
  DriverParams p;
  // Gains that saturate the engine (some 40 kN m at the transmission output) within 1 mm/s
  // of speed error or 1 mm of distance are no driver model any more.
  p.kp_Nm_per_mps = t.number("kp_Nm_per_mps", d.kp_Nm_per_mps,
                             NumberRule::closed(0.0, 1e6, "full torque within 1 cm/s"));
  p.ki_Nm_per_m = t.number("ki_Nm_per_m", d.ki_Nm_per_m,
                           NumberRule::closed(0.0, 1e6, "full torque within 1 cm"));
  t.finish();
  return p;
}

void to_config(const DriverParams& p, toml::table& o) {
  o.insert_or_assign("kp_Nm_per_mps", p.kp_Nm_per_mps);
  o.insert_or_assign("ki_Nm_per_m", p.ki_Nm_per_m);
}

double Driver::step(double v_meas_mps, double dt_s, double limit_Nm) noexcept {
  const double e = v_ref_ - v_meas_mps;
  const double trial_integral = integral_ + p_.ki_Nm_per_m * e * dt_s;
  const double unclipped = trial_integral + p_.kp_Nm_per_mps * e;
  const double out = std::clamp(unclipped, 0.0, std::max(limit_Nm, 0.0));
  // Conditional integration: integrate only while the output is not pushed further into
  // a saturation by the error (anti-windup).
  const bool saturated_high = unclipped > out && e > 0.0;
  const bool saturated_low = unclipped < out && e < 0.0;
  if (!saturated_high && !saturated_low) integral_ = trial_integral;
  last_ = out;
  return out;
}

}  // namespace difflock::plant
