#pragma once
// The whole thesis study as one plan of runs (issue 6, DESIGN.md §8), and its directory.
//
// make_study_plan() lists every run: the three controllers x 125 tunings x the two roads,
// the SMC in the four engine-torque modes on both roads, the representative runs of
// §5.2-5.4 (with traces) on both roads, the estimator run of §5.1 (with trace), and the
// brake-actuator sensitivity map. run_study() runs them all in one thread pool (one queue,
// so both cores stay busy to the end) and write_study_outputs() lays the results out as
// python/difflock_report.py expects (layout documented there and in the README):
//
//   study.json                               manifest (counts, wall time, runs per second)
//   sweeps/<road>/<controller>/runs.csv|pareto.csv
//   engine_modes/<road>/<mode>/runs.csv|pareto.csv
//   representative/<road>/<controller>/trace.csv|metrics.json|config.toml
//   estimator/trace.csv|metrics.json|config.toml
//   brake_actuator/<road>/runs.csv
//   coupling.json                            (from the coupling analysis, when given)
//   reproduction/<grid>/sweeps/<road>/<controller>/runs.csv|pareto.csv
//   reproduction/<grid>/engine_modes/<road>/<mode>/runs.csv|pareto.csv
//   departures/<departure>/<road>/<controller or mode>/runs.csv|pareto.csv
//
// The reproduction profile (issue 14) runs the thesis as written: every departure of
// difflock from it is off (StudyDefinition::reproduction_overrides, and the printed grids
// carry Table 4.3's φ = 0.25), once with the grids exactly as printed (grid "printed",
// configs/grids/printed_*.toml) and once with the bandwidth rule of bandwidth.hpp (grid
// "bandwidth"). Each departure is then switched on alone over the printed reproduction
// (departures/<name>/), so the report measures its effect against the same tunings. The
// top-level sweeps/ and engine_modes/ are the study with every extension on (the library
// defaults and the rescaled grids of configs/grids/thesis_*.toml).
//
// Everything that names a config key or a scenario is in StudyDefinition, so adapting
// the study to renamed keys is a one-place change; grids come from configs/grids/.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/study/grid.hpp"
#include "difflock/study/sweep.hpp"

namespace difflock::study {

struct StudyRoad {
  std::string name;      ///< directory name: "split_mu", "gravel"
  std::string scenario;  ///< scenario passed to the RunFunction
};

struct EngineMode {
  std::string name;   ///< directory name: "zero", "driver_hold", "free", "limit_only"
  std::string value;  ///< value of the engine-mode key (control/ reads engine.mode)
};

/// Which grids a reproduction runs.
enum class GridKind { printed, bandwidth, rescaled };

struct Reproduction {
  std::string name;  ///< directory under reproduction/: "printed", "bandwidth"
  GridKind grid = GridKind::printed;
};

/// One departure from the thesis, switched on alone over the printed reproduction.
struct Departure {
  std::string name;         ///< directory under departures/, e.g. "lqr_allocated_feedforward"
  std::string option;       ///< the config key that switches it, e.g. "lqr.feedforward"
  std::string thesis;       ///< the thesis's value of the option and where it is stated
  std::string extension;    ///< the value the departure sets
  std::string description;  ///< one line for the report
  std::vector<std::string> controllers;  ///< sweeps it changes (empty: the engine modes)
  std::string engine_mode;               ///< with controllers empty: the one engine mode it changes
  Overrides set;                         ///< overrides replacing the reproduction's (by key)
  GridKind grid = GridKind::printed;     ///< rescaled: the departure is the grid itself
};

struct StudyDefinition {
  std::vector<StudyRoad> roads{{"split_mu", "split-mu"}, {"gravel", "gravel"}};
  std::vector<std::string> controllers{"lqr", "mpc", "smc"};
  /// Index into each controller's 125-tuning grid used for the representative runs, the
  /// estimator run and the brake map: 62 is the centre of the 5x5x5 grid (every parameter
  /// at its middle value), "typical, not optimized for any metric" as thesis ch. 5 asks.
  std::size_t representative_tuning = 62;
  std::string engine_mode_controller = "smc";
  std::string engine_mode_key = "engine.mode";  ///< config key of the engine-torque mode
  std::vector<EngineMode> engine_modes{{"zero", "zero"},
                                       {"driver_hold", "driver_hold"},
                                       {"free", "free"},
                                       {"limit_only", "limit_only"}};
  std::string estimator_road = "split_mu";  ///< thesis §5.1 uses the split-friction road
  std::string estimator_controller = "smc";
  std::string brake_grid = "brake_actuator";  ///< built-in grid (configs/grids/)
  std::string brake_controller = "smc";
  std::string lag_key = "truck.brake_lag_s";
  std::string dead_time_key = "truck.brake_dead_time_s";
  /// The thesis's values of every departure's option: pinv-then-saturate feedforward
  /// (3.48)-(3.50), no integral clamp, Table 4.3's boundary layer (also in the printed and
  /// bandwidth SMC grids; set for every run so each resolved config states it), limit-only
  /// capped at the request held from before activation (ch. 6).
  Overrides reproduction_overrides{{"lqr.feedforward", "pinv_saturate"},
                                   {"lqr.integral_clamp", "false"},
                                   {"smc.phi_radps", "0.25"},
                                   {"engine.limit_reference", "held"}};
  std::vector<Reproduction> reproductions{{"printed", GridKind::printed},
                                          {"bandwidth", GridKind::bandwidth}};
  std::vector<Departure> departures{
      {"lqr_allocated_feedforward",
       "lqr.feedforward",
       "pinv_saturate ((3.48)-(3.50))",
       "allocated",
       "LQR feedforward as a box-constrained allocation (feedforward.hpp)",
       {"lqr"},
       "",
       {{"lqr.feedforward", "allocated"}},
       GridKind::printed},
      {"lqr_integral_clamp",
       "lqr.integral_clamp",
       "false (none in (3.42)-(3.50))",
       "true (+-2 rad)",
       "LQR integral states clamped to +-lqr.integral_limit_rads",
       {"lqr"},
       "",
       {{"lqr.integral_clamp", "true"}},
       GridKind::printed},
      {"smc_boundary_layer",
       "smc.phi_radps",
       "0.25 (Table 4.3)",
       "2.5",
       "SMC boundary layer 10x Table 4.3's",
       {"smc"},
       "",
       {{"smc.phi_radps", "2.5"}},
       GridKind::printed},
      {"limit_only_live_request",
       "engine.limit_reference",
       "held (ch. 6)",
       "live",
       "limit-only caps the engine at the live driver request",
       {},
       "limit_only",
       {{"engine.limit_reference", "live"}},
       GridKind::printed},
      {"spin_gone_release",
       "supervisor.spin_gone_time_s",
       "0 (every lock is forced, §3.1.1)",
       "1 s",
       "end without forcing the locks once the spin-out is gone for 1 s",
       {"lqr", "mpc", "smc"},
       "",
       {{"supervisor.spin_gone_time_s", "1"}},
       GridKind::printed},
      {"driver_speed_bound",
       "supervisor.driver_speed_bound_mps",
       "0 (engine limits of the engine mode only)",
       "0.5 m/s",
       "engine limit slides to the driver's request 0.25..0.5 m/s above the speed at activation",
       {"lqr", "mpc", "smc"},
       "",
       {{"supervisor.driver_speed_bound_mps", "0.5"}},
       GridKind::printed},
      {"window_entry_faults",
       "supervisor.window_entry_faults",
       "false (not in the thesis: issue 7's check on the estimate)",
       "true",
       "lock_switch_fault only after the measured difference held the window",
       {"lqr", "mpc", "smc"},
       "",
       {{"supervisor.window_entry_faults", "true"}},
       GridKind::printed},
      {"rescaled_grids",
       "grid",
       "printed (Table 4.2, 4.4.3)",
       "thesis_lqr/thesis_mpc",
       "LQR grid x1e-2 and MPC grid x1e3 (configs/grids/thesis_*.toml)",
       {"lqr", "mpc"},
       "",
       {},
       GridKind::rescaled},
  };
};

/// The grid a reproduction or departure runs for `controller`.
Grid study_grid(GridKind kind, const std::string& controller);
/// Sets key to value in `o`: replaces an existing override of the key, else appends.
void set_override(Overrides& o, const std::string& key, const std::string& value);

/// One output folder of the study and the runs that fill it.
struct StudyPart {
  std::string dir;        ///< relative to the study directory, e.g. "sweeps/gravel/mpc"
  std::size_t first = 0;  ///< index of its first run in StudyPlan::specs
  std::size_t count = 0;
  bool sweep = true;  ///< write runs.csv and pareto.csv (false: trace-only runs)
};

struct StudyPlan {
  StudyDefinition definition;
  std::vector<RunSpec> specs;  ///< all runs, part after part
  std::vector<StudyPart> parts;
};

/// All runs of the study. Trace directories of the representative and estimator runs are
/// placed under `out_dir` (normally a StagedOutputDir's staging directory).
StudyPlan make_study_plan(const std::filesystem::path& out_dir, const StudyDefinition& def = {});

/// Writes runs.csv/pareto.csv per part and study.json into `out_dir` (coupling.json too
/// when `coupling` is an object). `metrics` is index-aligned with plan.specs. `manifest`
/// entries are merged into study.json (the CLI adds jobs, wall time, version).
void write_study_outputs(const std::filesystem::path& out_dir, const StudyPlan& plan,
                         const std::vector<nlohmann::json>& metrics, const nlohmann::json& coupling,
                         const nlohmann::json& manifest);

/// Fig. 2.10 data in the `difflock analyze coupling --format json` schema (k, open_ratio,
/// locked_beta_ratio, locked_delta_ratio; 201 log-spaced k from 0.01 to 100, derived by
/// driveline/ from the 6x4 model) plus "markers": the k of each study road, k = J_crank
/// i_g^2 (N_IA N_IW)^2 / J_w with the built-in truck and the scenario's gear.
nlohmann::json coupling_data(const StudyDefinition& def = {});

}  // namespace difflock::study
