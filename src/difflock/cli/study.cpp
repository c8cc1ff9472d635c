// `difflock study [--out DIR] [--jobs N]`: the whole thesis study with built-in defaults
// (issue 6) and the robustness campaign with its authority map (issue 16; a second stage,
// since the map is for the campaign's best variant: study/whole_study.hpp, which the Python
// package and Dask drive the same way), then the report. Layout of DIR:
// src/difflock/study/study.hpp and the header of python/difflock_report.py.
//
// Ctrl-C: the runs in flight finish, nothing is written, a previous DIR stays as it was.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "difflock/cli/commands.hpp"
#include "difflock/cli/report_runner.hpp"
#include "difflock/cli/sweep_support.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/thread_pool.hpp"
#include "difflock/study/whole_study.hpp"

namespace difflock::cli {
namespace {

struct StudyOptions {
  std::string out = "difflock-study";
  unsigned jobs = 0;
  bool report = true;
  bool force = false;
};

int run_study(const StudyOptions& o) {
  StagedOutputDir out(o.out, output_request("study", o.force));
  study::WholeStudy whole(out.staging());
  const auto run = study::simulator_run_function();

  InterruptGuard interrupt;
  study::SweepOptions opt;
  opt.jobs = study::resolve_jobs(o.jobs);
  opt.cancel = &interrupt.flag();
  opt.progress = progress_printer("study");
  std::size_t completed = 0;
  while (!whole.done()) {
    const std::vector<study::RunSpec> specs(whole.pending().begin(), whole.pending().end());
    auto r = study::run_sweep(specs, run, opt);
    completed += r.completed;
    if (r.cancelled) {
      std::cerr << "\ndifflock study: interrupted after " << completed << " of at least "
                << whole.plan().specs.size() << " runs; nothing written, " << out.target().string()
                << " left as it was\n";
      return kExitInterrupted;
    }
    whole.submit(std::move(r.metrics), r.wall_s);
  }
  const double wall_s = whole.wall_s();
  const std::size_t runs = whole.plan().specs.size();
  const double runs_per_s = wall_s > 0 ? static_cast<double>(runs) / wall_s : 0.0;
  whole.write_outputs({{"difflock_version", DIFFLOCK_VERSION}, {"jobs", opt.jobs}});
  out.commit();
  std::size_t ok = 0;
  for (const auto& m : whole.metrics())
    ok += (m.value("synchronized", false) ? 1U : 0U);
  std::printf(
      "difflock study: %zu runs (%zu synchronized) simulated in %.2f s wall on %u threads "
      "(%.0f runs/s); wrote %s\n",
      runs, ok, wall_s, opt.jobs, runs_per_s, out.target().string().c_str());
  std::fflush(stdout);
  if (const int status = non_finite_status("study", whole.metrics()); status != kExitOk)
    return status;
  if (!o.report) return kExitOk;
  return run_report(out.target());
}

}  // namespace

void add_study(CLI::App& app, Action& action) {
  auto o = std::make_shared<StudyOptions>();
  auto* cmd = app.add_subcommand(
      "study",
      "Run the whole thesis study (sweeps, engine modes, representative runs, estimator, "
      "coupling, brake-actuator map, robustness campaign, actuator authority map) and write "
      "the report");
  cmd->add_option("--out", o->out, "study directory")->capture_default_str();
  cmd->add_option("--jobs,-j", o->jobs, "worker threads (default: all cores)");
  cmd->add_flag("!--no-report", o->report, "skip the figures and report.html");
  add_force_flag(*cmd, o->force);
  cmd->callback([o, &action] { action = [o] { return run_study(*o); }; });
}

}  // namespace difflock::cli
