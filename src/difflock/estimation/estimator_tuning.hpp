// Design time: the [estimator] table of the tire-force estimator (reads and writes TOML,
// so it is not part of difflock::ecu; tire_force_kf.hpp is).
#pragma once

#include <string>

#include "difflock/common/config.hpp"
#include "difflock/estimation/tire_force_kf.hpp"

namespace difflock::estimation {

/// Reads the [estimator] table (keys q_omega[4], q_speed, q_force[4], r_wheel[4], r_speed;
/// Q entries ≥ 0, R entries > 0; the option force_model = "random_walk" (default, the
/// thesis) | "integrated_random_walk" and its q_force_rate[4] in [1, 1e16] N²/s³; the option
/// brake_input = "request" (default, the thesis) | "actuator_model"). Calls
/// finish(). Throws InputError with file/line/key.
EstimatorTuning from_config(const ConfigTable& estimator_table);
/// Writes every key of the [estimator] table.
void to_config(const EstimatorTuning& tuning, toml::table& estimator_table);
/// The config/calibration name of a force model.
std::string force_model_name(ForceModel model);
/// The config/calibration name of a brake input.
std::string brake_input_name(BrakeInput input);

}  // namespace difflock::estimation
