#pragma once
// What `difflock simulate` runs and writes, for every front end that offers it (the CLI,
// the Python binding): the same flags make the same document, and the run's metrics.json and
// config.toml are the same text.
//
//   const ConfigDocument doc = simulate_document({"gravel", "smc", "driver-hold", {"smc.k1=20"}});
//   const PreparedScenario prep = prepare(doc);
//   const RunResult r = run(prep);
//   simulate_metrics_json(r).dump(2), simulate_config_toml(prep) ...

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/sim/simulation.hpp"

namespace difflock::sim {

struct SimulateRequest {
  std::string scenario = "split-mu";  ///< built-in scenario name or a scenario TOML file
  std::string controller;             ///< empty: the scenario's sim.controller
  std::string engine_mode;            ///< empty: the scenario's engine.mode; '-' or '_'
  std::vector<std::string> sets;      ///< "KEY=VALUE", applied last, like `--set`
};

/// The scenario document with the request's controller, engine mode and overrides applied.
/// Throws InputError (file, line, key), also for an engine mode without a controller.
ConfigDocument simulate_document(const SimulateRequest& request);

/// metrics.json of `difflock simulate`: to_json(r.metrics) plus "timing" (the wall-clock
/// cost of the ECU ticks; not reproducible, never compared bit for bit).
nlohmann::json simulate_metrics_json(const RunResult& r);

/// config.toml of `difflock simulate`: the fully resolved configuration with a header saying
/// how to rerun it.
std::string simulate_config_toml(const PreparedScenario& prep);

}  // namespace difflock::sim
