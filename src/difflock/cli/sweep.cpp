// `difflock sweep`: one controller over a tuning grid on one scenario -> DIR/runs.csv,
// DIR/pareto.csv (DESIGN.md section 6), and with --traces one trace directory per run
// (trace.csv, or trace.mat with --trace-format mat).
//
// Ctrl-C: the runs in flight finish, nothing of DIR is replaced (a previous complete
// runs.csv stays as it was), and the completed runs are written to DIR/runs.partial.csv.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "difflock/cli/commands.hpp"
#include "difflock/cli/sweep_support.hpp"
#include "difflock/common/error.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/sim/sim_config.hpp"
#include "difflock/study/grid.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/sweep.hpp"
#include "difflock/study/sweep_plan.hpp"
#include "difflock/study/thread_pool.hpp"

namespace difflock::cli {
namespace {

struct SweepOptions {
  std::string scenario = "split-mu";
  std::string controller;
  std::string grid = "thesis";
  std::vector<std::string> sets;
  unsigned jobs = 0;
  bool traces = false;
  sim::TraceFormat trace_format = sim::TraceFormat::csv;
  std::string out;
  bool force = false;
};

int sweep(const SweepOptions& o) {
  (void)check_output_dir(o.out, o.force);  // a refused --out is reported before any work
  study::SweepPlan plan = study::plan_sweep(o.scenario, o.controller, o.grid, o.sets);
  StagedOutputDir out(o.out, output_request("sweep", o.force));
  if (o.traces) {
    for (std::size_t i = 0; i < plan.specs.size(); ++i) {
      plan.specs[i].trace_dir = out.file("traces/" + study::run_index_name(i));
      plan.specs[i].trace_format = o.trace_format;
    }
  }
  const std::vector<study::RunSpec>& specs = plan.specs;
  const auto run = study::simulator_run_function();
  study::probe_sweep(plan, run);

  InterruptGuard interrupt;
  study::SweepOptions opt;
  opt.jobs = study::resolve_jobs(o.jobs);
  opt.cancel = &interrupt.flag();
  opt.progress = progress_printer("sweep " + o.controller);
  const auto r = study::run_sweep(specs, run, opt);

  if (r.cancelled) {
    const auto partial = out.write_into_target(
        "runs.partial.csv", study::format_runs_csv(specs, r.metrics, r.completed));
    std::cerr << "\ndifflock sweep: interrupted after " << r.completed << " of " << specs.size()
              << " runs; wrote " << partial.string() << " (the runs done so far); "
              << (out.target() / "runs.csv").string() << " was not touched\n";
    return kExitInterrupted;
  }
  write_file_atomically(out.file("runs.csv"), study::format_runs_csv(specs, r.metrics));
  write_file_atomically(out.file("pareto.csv"), study::format_pareto_csv(specs, r.metrics));
  out.commit();
  std::size_t ok = 0;
  for (const auto& m : r.metrics)
    ok += (m.value("synchronized", false) ? 1U : 0U);
  std::printf(
      "difflock sweep: %zu runs (%zu synchronized) in %.2f s on %u threads (%.0f runs/s), wrote "
      "%s\n",
      specs.size(), ok, r.wall_s, opt.jobs,
      r.wall_s > 0 ? static_cast<double>(specs.size()) / r.wall_s : 0.0,
      out.target().string().c_str());
  return non_finite_status("sweep", r.metrics);
}

}  // namespace

void add_sweep(CLI::App& app, Action& action) {
  auto o = std::make_shared<SweepOptions>();
  auto* cmd =
      app.add_subcommand("sweep", "Run one controller over a tuning grid -> runs.csv, pareto.csv");
  cmd->add_option("--scenario", o->scenario,
                  "built-in scenario (split-mu, gravel) or a scenario TOML file")
      ->capture_default_str();
  cmd->add_option("--controller", o->controller,
                  "controller to tune (none: sweep plant or driver keys without control)")
      ->required()
      ->check(CLI::IsMember(sim::controller_names()));
  cmd->add_option("--grid", o->grid,
                  "'thesis' (Table 4.2/4.3 grid of the controller), a built-in grid name, or a "
                  "grid TOML file")
      ->capture_default_str();
  cmd->add_option(
      "--set", o->sets,
      "configuration override for every run: KEY=VALUE (repeatable; wins over the grid's "
      "[fixed], refused for a swept key)");
  cmd->add_option("--jobs,-j", o->jobs, "worker threads (default: all cores)");
  auto* traces =
      cmd->add_flag("--traces", o->traces,
                    "also write traces/NNN/{trace.csv|trace.mat,metrics.json,config.toml} per run");
  add_trace_format_option(*cmd, o->trace_format)->needs(traces);
  cmd->add_option("--out", o->out, "output directory")->required();
  add_force_flag(*cmd, o->force);
  cmd->callback([o, &action] { action = [o] { return sweep(*o); }; });
}

}  // namespace difflock::cli
