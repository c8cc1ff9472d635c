#pragma once
// The [sim] table: closed-loop runner settings (design time; from_config may throw).
//
//   [sim]
//   h_s = 0.0025             # plant step; must divide ecu_period_s (plant.hpp: why 2.5 ms)
//   ecu_period_s = 0.01      # ECU period Ts: sensors sampled, ECU ticked
//   duration_s = 30.0        # run ends with failure "timeout" when reached unsynchronized
//   hold_after_lock_s = 2.0  # keep running this long after the last lock, then stop (and
//                            # after a spin_gone release without a new spin-out)
//   end_on_lock = true       # false: run to duration_s even after all locks engaged
//   stop_speed_mps = 0.1     # vehicle counted as stopped below this speed -> "stopped"
//   trace_decimation = 4     # plant steps per trace row (default: one row per ECU tick)
//   controller = "none"      # none | lqr | mpc | smc
//   lock_at_start = []       # dog clutches engaged at t = 0 and held ("ia", "iw_front", "iw_rear")
//   lock_request = []        # lock requests held by hand from t = 0 (engage through the window)

#include <array>
#include <string>

#include <toml++/toml.h>

#include "difflock/common/config.hpp"
#include "difflock/sim/plant_model.hpp"

namespace difflock::sim {

/// Names of the differentials, index = control::Diff.
inline constexpr std::array<const char*, kDiffs> kDiffNames{"ia", "iw_front", "iw_rear"};

struct SimConfig {
  double h_s = 2.5e-3;
  double ecu_period_s = 0.01;
  double duration_s = 30.0;
  double hold_after_lock_s = 2.0;
  bool end_on_lock = true;
  double stop_speed_mps = 0.1;
  long long trace_decimation = 4;  ///< sim_config_from: steps_per_tick() unless set
  std::string controller = "none";
  std::array<bool, kDiffs> lock_at_start{};
  std::array<bool, kDiffs> lock_request{};

  /// Plant steps per ECU tick (Ts / h, validated integer by from_config).
  long long steps_per_tick() const noexcept;
};

/// Largest trace a run may record (rows of duration_s / (h_s * trace_decimation)): about
/// 250 MB of doubles in memory and as CSV. The default 30 s run records 3 000 rows.
inline constexpr long long kMaxTraceRows = 500000;

/// Controllers `sim.controller` accepts (and every CLI's --controller): the thesis's lqr,
/// mpc, smc and issue 16's mpc_act, smc_exp, alloc (control/tuning_types.hpp).
inline const std::vector<std::string>& controller_names() {
  static const std::vector<std::string> names{"none",    "lqr",     "mpc",  "smc",
                                              "mpc_act", "smc_exp", "alloc"};
  return names;
}

/// Reads and validates the [sim] table (calls finish() on it). Throws InputError naming
/// the key, e.g. when h_s does not divide ecu_period_s.
SimConfig sim_config_from(const ConfigTable& sim);
/// Writes every field, so the written table reproduces the same SimConfig.
void to_config(const SimConfig& c, toml::table& sim);

}  // namespace difflock::sim
