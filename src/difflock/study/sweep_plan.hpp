#pragma once
// The runs of one `difflock sweep`, planned once for every front end (the CLI, the Python
// binding, difflock.dask), so that a sweep means the same runs wherever it is started.
//
//   SweepPlan plan = plan_sweep("split-mu", "smc", "thesis", {"truck.mass_kg=30000"});
//   probe_sweep(plan, simulator_run_function());   // bad input named before any long work
//   SweepResult r = run_sweep(plan.specs, run, options);
//   format_runs_csv(plan.specs, r.metrics);
//
// Spec i is labelled "<scenario>/<controller>/NNN" (NNN = i, three digits at least) and
// carries the grid's tuning i followed by the user's overrides: the last override of a key
// wins, so a `--set` beats the grid's [fixed] table, in the run and in runs.csv.

#include <string>
#include <vector>

#include "difflock/study/grid.hpp"
#include "difflock/study/sweep.hpp"

namespace difflock::study {

struct SweepPlan {
  Grid grid;
  Overrides fixed;  ///< the user's overrides, in order
  std::vector<RunSpec> specs;
};

/// Resolves the grid and expands it into runs. `sets` are "KEY=VALUE" strings as given to
/// `--set`. No spec has a trace directory (set RunSpec::trace_dir to keep traces).
/// Throws InputError for a malformed `--set`, a `--set` of a swept key, or a bad grid.
SweepPlan plan_sweep(const std::string& scenario, const std::string& controller,
                     const std::string& grid, const std::vector<std::string>& sets);

/// Bad keys or values would fail every run alike: runs the first spec (without its trace)
/// and prepares, without running, the smallest and largest value of every axis (a range is
/// an interval, so a value out of range anywhere on an axis is found now). Throws the
/// InputError a run would, naming the grid rather than "--set" for the grid's own values.
void probe_sweep(const SweepPlan& plan, const RunFunction& run);

/// "%03zu" of i: the run's number in labels and trace directory names.
std::string run_index_name(std::size_t i);

}  // namespace difflock::study
