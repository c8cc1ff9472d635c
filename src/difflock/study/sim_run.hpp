#pragma once
// The RunFunction of the product: one closed-loop simulation through sim/ per RunSpec,
// done exactly the way `difflock simulate` does it, so a row of runs.csv equals the
// metrics.json of `difflock simulate --scenario S --controller C --set K=V ...`
// bit for bit (a test checks this):
//   load_scenario(spec.scenario); sim.controller = spec.controller; every override as --set;
//   prepare(); run().
// metrics are sim::to_json(metrics) only: the wall-clock controller timing that simulate
// adds under "timing" is not reproducible and never enters runs.csv.
// With spec.trace_dir set, trace.csv (trace.mat with spec.trace_format mat), metrics.json and
// config.toml are written there (the same three files simulate writes; the directory is
// created).

#include <string>
#include <utility>
#include <vector>

#include "difflock/study/sweep.hpp"

namespace difflock::study {

/// Thread-safe: each call prepares and runs its own world and controller.
RunFunction simulator_run_function();

/// One run's results in memory: its metrics and, when spec.trace_dir is set, the files the
/// run function would write there (name and text: trace.csv, metrics.json, config.toml).
/// A front end whose runs execute elsewhere (difflock.dask's workers) ships the files back
/// and writes them where the plan put them.
struct RunOutput {
  nlohmann::json metrics;
  std::vector<std::pair<std::string, std::string>> files;
};
/// Performs `spec` exactly as simulator_run_function() does, writing nothing.
RunOutput run_spec_in_memory(const RunSpec& spec);

/// Reads and prepares `spec` exactly as the run function does (every key, range and
/// cross-key check, the controller design) without simulating: a sweep checks each value of
/// its grid this way before starting hours of runs. Throws InputError like a run would.
void check_run_spec(const RunSpec& spec);

/// The fully resolved configuration of `spec` (what config.toml of its run records), as
/// TOML text: what a reproduction test reads to see the values a run really used.
std::string resolved_config_toml(const RunSpec& spec);

}  // namespace difflock::study
