#include "difflock/sim/simulate_request.hpp"

#include <algorithm>

#include "difflock/common/error.hpp"
#include "difflock/sim/scenario.hpp"

namespace difflock::sim {

ConfigDocument simulate_document(const SimulateRequest& request) {
  ConfigDocument doc = load_scenario(request.scenario);
  if (!request.controller.empty()) {
    apply_override(doc, "sim.controller=\"" + request.controller + "\"");
  }
  if (!request.engine_mode.empty()) {
    if (request.controller.empty() || request.controller == "none") {
      throw InputError({"command line", 0, "--engine-mode"},
                       "needs a controller (--controller lqr|mpc|smc)");
    }
    std::string mode = request.engine_mode;  // DESIGN spells driver-hold, [engine] driver_hold
    std::replace(mode.begin(), mode.end(), '-', '_');
    apply_override(doc, "engine.mode=\"" + mode + "\"");
  }
  apply_overrides(doc, request.sets);
  return doc;
}

nlohmann::json simulate_metrics_json(const RunResult& r) {
  nlohmann::json metrics = to_json(r.metrics);
  metrics["timing"] = {{"controller_step_mean_s", r.timing.mean_s},
                       {"controller_step_max_s", r.timing.max_s},
                       {"ecu_ticks", r.timing.ticks}};
  return metrics;
}

std::string simulate_config_toml(const PreparedScenario& prep) {
  return "# difflock simulate: fully resolved configuration; rerun with\n"
         "#   difflock simulate --scenario config.toml --out DIR\n" +
         to_toml_string(prep.resolved);
}

}  // namespace difflock::sim
