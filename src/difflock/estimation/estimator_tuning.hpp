// Design time: the [estimator] table of the tire-force estimator (reads and writes TOML,
// so it is not part of difflock::ecu; tire_force_kf.hpp is).
#pragma once

#include "difflock/common/config.hpp"
#include "difflock/estimation/tire_force_kf.hpp"

namespace difflock::estimation {

/// Reads the [estimator] table (keys q_omega[4], q_speed, q_force[4], r_wheel[4], r_speed;
/// Q entries ≥ 0, R entries > 0). Calls finish(). Throws InputError with file/line/key.
EstimatorTuning from_config(const ConfigTable& estimator_table);
/// Writes every key of the [estimator] table.
void to_config(const EstimatorTuning& tuning, toml::table& estimator_table);

}  // namespace difflock::estimation
