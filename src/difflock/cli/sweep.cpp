// `difflock sweep`: one controller over a tuning grid on one scenario -> DIR/runs.csv,
// DIR/pareto.csv (DESIGN.md section 6), and with --traces one trace directory per run.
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
  std::string out;
  bool force = false;
};

std::string index3(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%03zu", i);
  return buf;
}

int sweep(const SweepOptions& o) {
  (void)check_output_dir(o.out, o.force);  // a refused --out is reported before any work
  const study::Grid grid = study::resolve_grid(o.grid, o.controller);
  study::Overrides fixed;
  for (const auto& s : o.sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError({"--set", 0, s}, "expected KEY=VALUE");
    }
    fixed.push_back({s.substr(0, eq), s.substr(eq + 1)});
    // A swept key takes every value of its axis: a --set of it has no single meaning.
    for (const auto& axis : grid.axes) {
      if (axis.key == fixed.back().key) {
        throw InputError({"--set", 0, axis.key},
                         "is swept by the grid " + grid.source +
                             " ([[axis]] key); remove the --set or the axis");
      }
    }
  }
  StagedOutputDir out(o.out, output_request("sweep", o.force));
  std::vector<study::RunSpec> specs;
  const auto tunings = study::expand_grid(grid);
  specs.reserve(tunings.size());
  for (std::size_t i = 0; i < tunings.size(); ++i) {
    // The user's --set comes last, so it wins over the grid's [fixed] (the last override of
    // a key wins, in the run and in runs.csv, which records the value actually used).
    study::Overrides ov = tunings[i];
    ov.insert(ov.end(), fixed.begin(), fixed.end());
    specs.push_back({o.scenario + "/" + o.controller + "/" + index3(i), o.scenario, o.controller,
                     std::move(ov),
                     o.traces ? out.file("traces/" + index3(i)) : std::filesystem::path()});
  }
  const auto run = study::simulator_run_function();
  // Bad keys or values would fail every run alike: find out before starting the pool. The
  // first tuning is run; the smallest and largest value of every axis are prepared (not
  // run): a range is an interval, so a value out of range anywhere on an axis is named now
  // rather than after hours of runs.
  if (!specs.empty()) {
    try {
      study::RunSpec probe = specs.front();
      probe.trace_dir.clear();
      (void)run(probe);
      for (const auto& axis : grid.axes) {
        const auto [lo, hi] = std::minmax_element(axis.values.begin(), axis.values.end());
        for (const double v : {*lo, *hi}) {
          study::RunSpec one = probe;
          for (auto& ov : one.overrides) {
            if (ov.key == axis.key) ov.value = study::format_double(v);
          }
          study::check_run_spec(one);
        }
      }
    } catch (const InputError& e) {
      // The grid's values reach the run as overrides: name the grid, not "--set".
      const InputLocation& at = e.where();
      bool from_user = false;
      for (const auto& f : fixed)
        from_user = from_user || at.key == f.key;
      if (at.file != "--set" || from_user) throw;
      throw InputError({grid.source, 0, at.key}, e.problem());
    }
  }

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
  cmd->add_flag("--traces", o->traces,
                "also write traces/NNN/{trace.csv,metrics.json,config.toml} per run");
  cmd->add_option("--out", o->out, "output directory")->required();
  add_force_flag(*cmd, o->force);
  cmd->callback([o, &action] { action = [o] { return sweep(*o); }; });
}

}  // namespace difflock::cli
