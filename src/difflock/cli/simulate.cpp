// `difflock simulate`: one closed-loop run -> DIR/trace.csv (or trace.mat with
// --trace-format mat), DIR/metrics.json, DIR/config.toml (fully resolved: `difflock simulate
// --scenario DIR/config.toml` reruns it bit for bit). DESIGN.md section 6.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "difflock/cli/commands.hpp"
#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulate_request.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/sim/trace_mat.hpp"

namespace difflock::cli {
namespace {

struct SimulateOptions {
  std::string scenario = "split-mu";
  std::string controller;
  std::string engine_mode;
  std::vector<std::string> sets;
  std::string out;
  bool no_trace = false;
  sim::TraceFormat trace_format = sim::TraceFormat::csv;
  bool force = false;
};

int simulate(const SimulateOptions& o) {
  (void)check_output_dir(o.out, o.force);  // a refused --out is reported before any work
  const ConfigDocument doc =
      sim::simulate_document({o.scenario, o.controller, o.engine_mode, o.sets});
  const sim::PreparedScenario prep = sim::prepare(doc);
  const sim::RunResult r = sim::run(prep, {.record_trace = !o.no_trace});

  // Only now that the run is complete does anything touch the disk.
  StagedOutputDir out(o.out, output_request("simulate", o.force));
  const nlohmann::json metrics = sim::simulate_metrics_json(r);
  if (!o.no_trace) {
    if (o.trace_format == sim::TraceFormat::mat) {
      sim::write_trace_mat(out.file("trace.mat"), r.trace, metrics);
    } else {
      std::ostringstream csv;
      r.trace.write_csv(csv);
      write_file_atomically(out.file("trace.csv"), csv.str());
    }
  }
  write_file_atomically(out.file("metrics.json"), metrics.dump(2) + "\n");
  write_file_atomically(out.file("config.toml"), sim::simulate_config_toml(prep));
  out.commit();

  const sim::Metrics& m = r.metrics;
  if (m.end == sim::EndReason::plant_fault) {
    // Not a result: the integration failed. The outputs stay, for inspecting the trace.
    std::cerr << "difflock simulate: error: the plant state became non-finite at t = "
              << m.t_final_s << " s (failure plant:non_finite, a numerical failure); wrote "
              << out.target().string() << " for inspection\n";
    return kExitFailure;
  }
  std::cout << "difflock simulate: " << prep.scenario.name << ", controller " << prep.sim.controller
            << ": " << (m.synchronized ? "synchronized" : "failed: " + sim::failure_reason(m))
            << " (t_final " << m.t_final_s << " s), wrote " << out.target().string() << "\n";
  return kExitOk;
}

}  // namespace

void add_simulate(CLI::App& app, Action& action) {
  auto o = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand("simulate", "Run one closed-loop simulation");
  cmd->add_option("--scenario", o->scenario,
                  "built-in scenario (split-mu, gravel) or a scenario TOML file")
      ->capture_default_str();
  cmd->add_option("--controller", o->controller, "controller (default: sim.controller, none)")
      ->check(CLI::IsMember(sim::controller_names()));
  cmd->add_option("--engine-mode", o->engine_mode,
                  "engine-torque mode (zero, driver-hold, free, limit-only)")
      ->check(CLI::IsMember(
          {"zero", "driver-hold", "driver_hold", "free", "limit-only", "limit_only"}));
  cmd->add_option("--set", o->sets, "override a configuration key: KEY=VALUE (repeatable)");
  cmd->add_option("--out", o->out, "output directory (trace.csv, metrics.json, config.toml)")
      ->required();
  auto* no_trace =
      cmd->add_flag("--no-trace", o->no_trace, "write metrics.json and config.toml only");
  add_trace_format_option(*cmd, o->trace_format)->excludes(no_trace);
  add_force_flag(*cmd, o->force);
  cmd->callback([o, &action] { action = [o] { return simulate(*o); }; });
}

}  // namespace difflock::cli
