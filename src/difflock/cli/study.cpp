// `difflock study [--out DIR] [--jobs N]`: the whole thesis study with built-in defaults
// (issue 6) and the robustness campaign with its authority map (issue 16; a second stage,
// since the map is for the campaign's best variant), then the report. Layout of DIR:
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
#include "difflock/study/robustness.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/study.hpp"
#include "difflock/study/thread_pool.hpp"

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
  const study::StudyDefinition def;
  const study::RobustnessDefinition rob;
  study::StudyPlan plan = study::make_study_plan(out.staging(), def);
  study::write_robustness_roads(out.staging(), rob);
  study::append_robustness_campaign(plan, out.staging(), rob);
  const auto run = study::simulator_run_function();

  InterruptGuard interrupt;
  study::SweepOptions opt;
  opt.jobs = study::resolve_jobs(o.jobs);
  opt.cancel = &interrupt.flag();
  opt.progress = progress_printer("study");
  auto r = study::run_sweep(plan.specs, run, opt);
  // Second stage: the authority map of the campaign's best variant (robustness.hpp).
  study::RobustnessVariant best;
  double authority_wall_s = 0.0;
  if (!r.cancelled) {
    best = study::best_variant(plan, r.metrics, rob);
    const std::size_t first = plan.specs.size();
    study::append_authority_map(plan, out.staging(), rob, best);
    const std::vector<study::RunSpec> more(plan.specs.begin() + static_cast<std::ptrdiff_t>(first),
                                           plan.specs.end());
    auto r2 = study::run_sweep(more, run, opt);
    authority_wall_s = r2.wall_s;
    r.wall_s += r2.wall_s;
    r.cancelled = r2.cancelled;
    r.completed += r2.completed;
    r.metrics.insert(r.metrics.end(), r2.metrics.begin(), r2.metrics.end());
  }
  if (r.cancelled) {
    std::cerr << "\ndifflock study: interrupted after " << r.completed << " of "
              << plan.specs.size() << " runs; nothing written, " << out.target().string()
              << " left as it was\n";
    return kExitInterrupted;
  }
  const double runs_per_s = r.wall_s > 0 ? static_cast<double>(plan.specs.size()) / r.wall_s : 0.0;
  nlohmann::json manifest{{"difflock_version", DIFFLOCK_VERSION},
                          {"jobs", opt.jobs},
                          {"simulation_wall_s", r.wall_s},
                          {"runs_per_s", runs_per_s}};
  manifest["robustness"] =
      study::write_robustness_outputs(out.staging(), plan, r.metrics, rob, best);
  manifest["robustness"]["authority_wall_s"] = authority_wall_s;
  study::write_study_outputs(out.staging(), plan, r.metrics, study::coupling_data(def), manifest);
  out.commit();
  std::size_t ok = 0;
  for (const auto& m : r.metrics)
    ok += (m.value("synchronized", false) ? 1U : 0U);
  std::printf(
      "difflock study: %zu runs (%zu synchronized) simulated in %.2f s wall on %u threads "
      "(%.0f runs/s); wrote %s\n",
      plan.specs.size(), ok, r.wall_s, opt.jobs, runs_per_s, out.target().string().c_str());
  std::fflush(stdout);
  if (const int status = non_finite_status("study", r.metrics); status != kExitOk) return status;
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
