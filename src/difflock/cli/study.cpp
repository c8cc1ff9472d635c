// `difflock study [--out DIR] [--jobs N]`: the whole thesis study with built-in defaults
// (issue 6), then the report. Layout of DIR: src/difflock/study/study.hpp and the header
// of python/difflock_report.py.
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
#include "difflock/common/config.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/driveline/analysis.hpp"
#include "difflock/driveline/topology.hpp"
#include "difflock/plant/truck_params.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/study.hpp"
#include "difflock/study/thread_pool.hpp"

namespace difflock::cli {
namespace {

struct StudyOptions {
  std::string out = "difflock-study";
  unsigned jobs = 0;
  bool report = true;
};

constexpr int kExitInterrupted = 130;

// Fig. 2.10 data (the `difflock analyze coupling --format json` schema) with the k of each
// study road marked: k = J_crank i_g^2 (N_IA N_IW)^2 / J_w for the scenario's gear.
nlohmann::json coupling_json(const study::StudyDefinition& def) {
  constexpr double kMin = 1e-2;
  constexpr double kMax = 1e2;
  constexpr int kPoints = 201;
  const auto curves = driveline::coupling_curves(driveline::builtin_layout("6x4"),
                                                 driveline::log_grid(kMin, kMax, kPoints));
  nlohmann::json j;
  for (const char* key : {"k", "open_ratio", "locked_beta_ratio", "locked_delta_ratio"}) {
    j[key] = nlohmann::json::array();
  }
  for (const auto& c : curves) {
    j["k"].push_back(c.k);
    j["open_ratio"].push_back(c.open_ratio);
    j["locked_beta_ratio"].push_back(c.locked_beta_ratio);
    j["locked_delta_ratio"].push_back(c.locked_delta_ratio);
  }
  const plant::TruckParams truck;  // the built-in truck (configs/truck.toml)
  j["markers"] = nlohmann::json::object();
  for (const auto& road : def.roads) {
    const ConfigDocument doc = sim::load_scenario(road.scenario);
    const long long gear =
        ConfigTable(doc).table("scenario").integer("gear", 9, 1, truck.gear_count());
    const double ig = truck.gear_ratios[static_cast<std::size_t>(gear - 1)];
    const double n = truck.ia_ratio * truck.iw_ratio;
    j["markers"][road.name + " (gear " + std::to_string(gear) + ")"] =
        truck.engine_inertia_kgm2 * ig * ig * n * n / truck.wheel_inertia_kgm2;
  }
  return j;
}

int run_study(const StudyOptions& o) {
  StagedOutputDir out(o.out);
  const study::StudyDefinition def;
  const study::StudyPlan plan = study::make_study_plan(out.staging(), def);
  const auto run = study::simulator_run_function();

  InterruptGuard interrupt;
  study::SweepOptions opt;
  opt.jobs = study::resolve_jobs(o.jobs);
  opt.cancel = &interrupt.flag();
  opt.progress = progress_printer("study");
  const auto r = study::run_sweep(plan.specs, run, opt);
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
  study::write_study_outputs(out.staging(), plan, r.metrics, coupling_json(def), manifest);
  out.commit();
  std::size_t ok = 0;
  for (const auto& m : r.metrics)
    ok += (m.value("synchronized", false) ? 1U : 0U);
  std::printf(
      "difflock study: %zu runs (%zu synchronized) simulated in %.2f s wall on %u threads "
      "(%.0f runs/s); wrote %s\n",
      plan.specs.size(), ok, r.wall_s, opt.jobs, runs_per_s, out.target().string().c_str());
  std::fflush(stdout);
  if (!o.report) return kExitOk;
  return run_report(out.target());
}

}  // namespace

void add_study(CLI::App& app, Action& action) {
  auto o = std::make_shared<StudyOptions>();
  auto* cmd = app.add_subcommand(
      "study",
      "Run the whole thesis study (sweeps, engine modes, representative runs, estimator, "
      "coupling, brake-actuator map) and write the report");
  cmd->add_option("--out", o->out, "study directory")->capture_default_str();
  cmd->add_option("--jobs,-j", o->jobs, "worker threads (default: all cores)");
  cmd->add_flag("!--no-report", o->report, "skip the figures and report.html");
  cmd->callback([o, &action] { action = [o] { return run_study(*o); }; });
}

}  // namespace difflock::cli
