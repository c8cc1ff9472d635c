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
//
// Everything that names a config key or a scenario is in StudyDefinition, so adapting
// the study to renamed keys is a one-place change; grids come from configs/grids/.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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
};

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
