#include "difflock/plant/truck_params.hpp"

#include <cmath>
#include <string>

namespace difflock::plant {

double TruckParams::gear_ratio(int gear) const {
  if (gear < 1 || gear > gear_count()) {
    throw InputError("gear " + std::to_string(gear) + " is out of range 1.." +
                     std::to_string(gear_count()));
  }
  return gear_ratios[static_cast<std::size_t>(gear - 1)];
}

double TruckParams::full_load_torque_Nm(double rpm) const noexcept {
  const std::size_t n = engine_curve_rpm.size();
  if (n == 0 || rpm < engine_curve_rpm.front() || rpm > engine_curve_rpm.back()) return 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    if (rpm <= engine_curve_rpm[i]) {
      const double s =
          (rpm - engine_curve_rpm[i - 1]) / (engine_curve_rpm[i] - engine_curve_rpm[i - 1]);
      return engine_curve_Nm[i - 1] + s * (engine_curve_Nm[i] - engine_curve_Nm[i - 1]);
    }
  }
  return engine_curve_Nm.back();
}

TruckParams truck_from_config(const ConfigTable& t) {
  const TruckParams d;
  TruckParams p;
  const auto pos = NumberRule::positive();
  const auto nonneg = NumberRule::non_negative();
  p.mass_kg = t.number("mass_kg", d.mass_kg, pos);
  p.steer_axle_load_kg = t.number("steer_axle_load_kg", d.steer_axle_load_kg, pos);
  p.wheel_radius_m = t.number("wheel_radius_m", d.wheel_radius_m, pos);
  p.cg_height_m = t.number("cg_height_m", d.cg_height_m, nonneg);
  p.wheelbase_m = t.number("wheelbase_m", d.wheelbase_m, pos);
  p.tandem_spacing_m = t.number("tandem_spacing_m", d.tandem_spacing_m, nonneg);
  p.track_width_m = t.number("track_width_m", d.track_width_m, pos);
  p.wheel_inertia_kgm2 = t.number("wheel_inertia_kgm2", d.wheel_inertia_kgm2, pos);
  p.intermediate_shaft_inertia_kgm2 =
      t.number("intermediate_shaft_inertia_kgm2", d.intermediate_shaft_inertia_kgm2, pos);
  p.engine_inertia_kgm2 = t.number("engine_inertia_kgm2", d.engine_inertia_kgm2, pos);
  p.engine_idle_rpm = t.number("engine_idle_rpm", d.engine_idle_rpm, pos);
  p.engine_curve_rpm = t.numbers("engine_curve_rpm", d.engine_curve_rpm, 0, nonneg);
  p.engine_curve_Nm =
      t.numbers("engine_curve_Nm", d.engine_curve_Nm, p.engine_curve_rpm.size(), nonneg);
  if (p.engine_curve_rpm.size() < 2) t.fail("engine_curve_rpm", "needs at least 2 points");
  for (std::size_t i = 1; i < p.engine_curve_rpm.size(); ++i) {
    if (!(p.engine_curve_rpm[i] > p.engine_curve_rpm[i - 1])) {
      t.fail("engine_curve_rpm",
             "must be strictly increasing (entry " + std::to_string(i + 1) + ")");
    }
  }
  p.engine_drag_torque_Nm = t.number("engine_drag_torque_Nm", d.engine_drag_torque_Nm, nonneg);
  p.engine_dead_time_s = t.number("engine_dead_time_s", d.engine_dead_time_s, nonneg);
  p.engine_lag_s = t.number("engine_lag_s", d.engine_lag_s, nonneg);
  p.gear_ratios = t.numbers("gear_ratios", d.gear_ratios, 0, pos);
  if (p.gear_ratios.empty()) t.fail("gear_ratios", "needs at least one gear");
  p.gearbox_efficiency =
      t.number("gearbox_efficiency", d.gearbox_efficiency, {0.0, 1.0, true, false});
  p.ia_ratio = t.number("ia_ratio", d.ia_ratio, pos);
  p.iw_ratio = t.number("iw_ratio", d.iw_ratio, pos);
  p.transfer_case_ratio = t.number("transfer_case_ratio", d.transfer_case_ratio, pos);
  p.brake_capacity_Nm = t.number("brake_capacity_Nm", d.brake_capacity_Nm, nonneg);
  p.brake_dead_time_s = t.number("brake_dead_time_s", d.brake_dead_time_s, nonneg);
  p.brake_lag_s = t.number("brake_lag_s", d.brake_lag_s, nonneg);
  p.brake_rate_limit_Nm_per_s =
      t.number("brake_rate_limit_Nm_per_s", d.brake_rate_limit_Nm_per_s, pos);
  p.brake_zero_speed_radps = t.number("brake_zero_speed_radps", d.brake_zero_speed_radps, pos);
  p.rolling_resistance_paved =
      t.number("rolling_resistance_paved", d.rolling_resistance_paved, nonneg);
  p.rolling_resistance_gravel =
      t.number("rolling_resistance_gravel", d.rolling_resistance_gravel, nonneg);
  p.drag_area_m2 = t.number("drag_area_m2", d.drag_area_m2, nonneg);
  p.air_density_kgpm3 = t.number("air_density_kgpm3", d.air_density_kgpm3, nonneg);
  p.gravity_mps2 = t.number("gravity_mps2", d.gravity_mps2, pos);
  p.relaxation_length_m = t.number("relaxation_length_m", d.relaxation_length_m, pos);
  p.slip_min_speed_mps = t.number("slip_min_speed_mps", d.slip_min_speed_mps, pos);
  // AMT clutch and idle governor (issue 13).
  p.clutch_capacity_Nm = t.number("clutch_capacity_Nm", d.clutch_capacity_Nm, pos);
  p.clutch_release_rpm = t.number("clutch_release_rpm", d.clutch_release_rpm, pos);
  p.clutch_release_time_s =
      t.number("clutch_release_time_s", d.clutch_release_time_s, NumberRule::closed(0.0, 5.0));
  p.idle_governor_kp_Nm_per_radps =
      t.number("idle_governor_kp_Nm_per_radps", d.idle_governor_kp_Nm_per_radps, nonneg);
  p.idle_governor_ki_Nm_per_rad =
      t.number("idle_governor_ki_Nm_per_rad", d.idle_governor_ki_Nm_per_rad, nonneg);
  p.tire_longitudinal_stiffness_Npm =
      t.number("tire_longitudinal_stiffness_Npm", d.tire_longitudinal_stiffness_Npm,
               NumberRule::closed(1e4, 1e8));
  p.tire_contact_length_m =
      t.number("tire_contact_length_m", d.tire_contact_length_m, NumberRule::closed(0.0, 1.0));
  if (!(p.clutch_release_rpm <= p.engine_idle_rpm)) {
    t.fail("clutch_release_rpm",
           "must be at most engine_idle_rpm (above idle the governor holds the engine)");
  }
  if (!(p.steer_axle_load_kg < p.mass_kg)) {
    t.fail("steer_axle_load_kg", "must be less than mass_kg");
  }
  t.finish();
  return p;
}

namespace {
toml::array to_array(const std::vector<double>& v) {
  toml::array a;
  for (double x : v)
    a.push_back(x);
  return a;
}
}  // namespace

void to_config(const TruckParams& p, toml::table& o) {
  o.insert_or_assign("mass_kg", p.mass_kg);
  o.insert_or_assign("steer_axle_load_kg", p.steer_axle_load_kg);
  o.insert_or_assign("wheel_radius_m", p.wheel_radius_m);
  o.insert_or_assign("cg_height_m", p.cg_height_m);
  o.insert_or_assign("wheelbase_m", p.wheelbase_m);
  o.insert_or_assign("tandem_spacing_m", p.tandem_spacing_m);
  o.insert_or_assign("track_width_m", p.track_width_m);
  o.insert_or_assign("wheel_inertia_kgm2", p.wheel_inertia_kgm2);
  o.insert_or_assign("intermediate_shaft_inertia_kgm2", p.intermediate_shaft_inertia_kgm2);
  o.insert_or_assign("engine_inertia_kgm2", p.engine_inertia_kgm2);
  o.insert_or_assign("engine_idle_rpm", p.engine_idle_rpm);
  o.insert_or_assign("engine_curve_rpm", to_array(p.engine_curve_rpm));
  o.insert_or_assign("engine_curve_Nm", to_array(p.engine_curve_Nm));
  o.insert_or_assign("engine_drag_torque_Nm", p.engine_drag_torque_Nm);
  o.insert_or_assign("engine_dead_time_s", p.engine_dead_time_s);
  o.insert_or_assign("engine_lag_s", p.engine_lag_s);
  o.insert_or_assign("gear_ratios", to_array(p.gear_ratios));
  o.insert_or_assign("gearbox_efficiency", p.gearbox_efficiency);
  o.insert_or_assign("ia_ratio", p.ia_ratio);
  o.insert_or_assign("iw_ratio", p.iw_ratio);
  o.insert_or_assign("transfer_case_ratio", p.transfer_case_ratio);
  o.insert_or_assign("brake_capacity_Nm", p.brake_capacity_Nm);
  o.insert_or_assign("brake_dead_time_s", p.brake_dead_time_s);
  o.insert_or_assign("brake_lag_s", p.brake_lag_s);
  o.insert_or_assign("brake_rate_limit_Nm_per_s", p.brake_rate_limit_Nm_per_s);
  o.insert_or_assign("brake_zero_speed_radps", p.brake_zero_speed_radps);
  o.insert_or_assign("rolling_resistance_paved", p.rolling_resistance_paved);
  o.insert_or_assign("rolling_resistance_gravel", p.rolling_resistance_gravel);
  o.insert_or_assign("drag_area_m2", p.drag_area_m2);
  o.insert_or_assign("air_density_kgpm3", p.air_density_kgpm3);
  o.insert_or_assign("gravity_mps2", p.gravity_mps2);
  o.insert_or_assign("relaxation_length_m", p.relaxation_length_m);
  o.insert_or_assign("slip_min_speed_mps", p.slip_min_speed_mps);
  o.insert_or_assign("clutch_capacity_Nm", p.clutch_capacity_Nm);
  o.insert_or_assign("clutch_release_rpm", p.clutch_release_rpm);
  o.insert_or_assign("clutch_release_time_s", p.clutch_release_time_s);
  o.insert_or_assign("idle_governor_kp_Nm_per_radps", p.idle_governor_kp_Nm_per_radps);
  o.insert_or_assign("idle_governor_ki_Nm_per_rad", p.idle_governor_ki_Nm_per_rad);
  o.insert_or_assign("tire_longitudinal_stiffness_Npm", p.tire_longitudinal_stiffness_Npm);
  o.insert_or_assign("tire_contact_length_m", p.tire_contact_length_m);
}

}  // namespace difflock::plant
