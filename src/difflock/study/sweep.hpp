#pragma once
// Sweep runner and its output files (DESIGN.md §6: runs.csv, pareto.csv).
//
// A sweep is a list of RunSpecs (scenario, controller, config overrides) and a RunFunction
// that performs one closed-loop run and returns its metrics as the metrics.json object.
// The study module does not simulate anything itself: the simulator is injected as the
// RunFunction (the CLI passes the one from sim/), which keeps this layer testable and
// makes a row of runs.csv exactly what `difflock simulate` with the same overrides writes.
//
// Determinism: results are stored by index and the files are written from the index-ordered
// results, so runs.csv is byte-identical for any --jobs (given a deterministic RunFunction).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/sim/trace_mat.hpp"
#include "difflock/study/grid.hpp"

namespace difflock::study {

/// One closed-loop run to perform.
struct RunSpec {
  std::string label;                ///< free text for humans, e.g. "split_mu/smc/062"
  std::string scenario;             ///< built-in scenario name or file
  std::string controller;           ///< lqr | mpc | smc | none
  Overrides overrides;              ///< `--set` overrides, all written as columns of runs.csv
  std::filesystem::path trace_dir;  ///< when not empty, the run also writes trace.csv,
                                    ///< metrics.json and config.toml there
  sim::TraceFormat trace_format = sim::TraceFormat::csv;  ///< trace.csv, or trace.mat
                                                          ///< (sim/trace_mat.hpp)
};

/// Performs one run; must be safe to call from several threads at once and deterministic.
/// Returns the metrics.json object (DESIGN.md §6). May throw InputError for bad input
/// (the sweep stops and rethrows it); any other exception is recorded as a failed run.
using RunFunction = std::function<nlohmann::json(const RunSpec&)>;

/// The metrics.json fields in schema order (DESIGN.md §6); lock_times_s is flattened to
/// lock_times_s.ia, lock_times_s.iw_front, lock_times_s.iw_rear.
const std::vector<std::string>& metric_columns();

/// Metrics object of a run that threw: synchronized false, failure "error: <what>".
nlohmann::json failed_run_metrics(const std::string& what);

struct SweepProgress {
  std::size_t done = 0;
  std::size_t total = 0;
  double elapsed_s = 0.0;
};

struct SweepOptions {
  unsigned jobs = 0;                                   ///< 0: all cores
  const std::atomic<bool>* cancel = nullptr;           ///< e.g. set by a SIGINT handler
  std::function<void(const SweepProgress&)> progress;  ///< called from the calling thread
  std::chrono::milliseconds progress_interval{200};
};

struct SweepResult {
  /// Metrics per spec, index-aligned with the specs. When cancelled, only the first
  /// `completed` entries are filled (runs start in index order and every started run
  /// finishes, so the completed runs are always a prefix).
  std::vector<nlohmann::json> metrics;
  std::size_t completed = 0;
  bool cancelled = false;
  double wall_s = 0.0;
};

SweepResult run_sweep(const std::vector<RunSpec>& specs, const RunFunction& run,
                      const SweepOptions& options = {});

/// runs.csv text for the first `count` specs (all when count is npos). Columns in a fixed
/// order: run, label, scenario, controller, then every override key in order of first
/// appearance over the specs, then metric_columns(), then any further scalar metric fields
/// the RunFunction returned, sorted by name. Doubles round-trip (format_double), booleans
/// are true/false, null and absent fields are empty, text is CSV-quoted when needed.
std::string format_runs_csv(const std::vector<RunSpec>& specs,
                            const std::vector<nlohmann::json>& metrics,
                            std::size_t count = static_cast<std::size_t>(-1));

/// A metric pair of the thesis's trade-off plots, both minimized.
struct MetricPair {
  std::string x;
  std::string y;
};

/// The pairs of thesis Figs. 5.5-5.7: t_sync vs v_loss, jerk, brake and engine impulse,
/// and brake vs engine impulse.
const std::vector<MetricPair>& thesis_metric_pairs();

/// pareto.csv text: one row per front point, columns x_metric, y_metric, rank (0-based
/// position along the front, by x ascending), run, label, x, y. Only synchronized runs
/// with both metrics present take part.
std::string format_pareto_csv(const std::vector<RunSpec>& specs,
                              const std::vector<nlohmann::json>& metrics,
                              const std::vector<MetricPair>& pairs = thesis_metric_pairs());

}  // namespace difflock::study
