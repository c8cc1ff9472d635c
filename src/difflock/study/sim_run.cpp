#include "difflock/study/sim_run.hpp"

#include <sstream>

#include "difflock/common/config.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/sim/metrics.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

namespace difflock::study {

namespace {

sim::PreparedScenario prepared(const RunSpec& spec) {
  ConfigDocument doc = sim::load_scenario(spec.scenario);
  if (!spec.controller.empty()) apply_override(doc, "sim.controller=\"" + spec.controller + "\"");
  std::vector<std::string> sets;
  sets.reserve(spec.overrides.size());
  for (const auto& o : spec.overrides)
    sets.push_back(o.key + "=" + o.value);
  sim::apply_overrides(doc, sets);
  return sim::prepare(doc);
}

}  // namespace

void check_run_spec(const RunSpec& spec) {
  (void)prepared(spec);
}

std::string resolved_config_toml(const RunSpec& spec) {
  return to_toml_string(prepared(spec).resolved);
}

RunOutput run_spec_in_memory(const RunSpec& spec) {
  const sim::PreparedScenario prep = prepared(spec);
  const bool trace = !spec.trace_dir.empty();
  const sim::RunResult r =
      sim::run(prep, {.record_trace = trace, .measure_controller_time = false});
  RunOutput out{sim::to_json(r.metrics), {}};
  if (trace) {
    std::ostringstream csv;
    r.trace.write_csv(csv);
    out.files.emplace_back("trace.csv", csv.str());
    out.files.emplace_back("metrics.json", out.metrics.dump(2) + "\n");
    out.files.emplace_back(
        "config.toml",
        "# difflock study: fully resolved configuration of this run; rerun with\n"
        "#   difflock simulate --scenario config.toml --out DIR\n" +
            to_toml_string(prep.resolved));
  }
  return out;
}

RunFunction simulator_run_function() {
  return [](const RunSpec& spec) -> nlohmann::json {
    RunOutput out = run_spec_in_memory(spec);
    if (!out.files.empty()) {
      std::filesystem::create_directories(spec.trace_dir);
      for (const auto& [name, text] : out.files)
        write_file_atomically(spec.trace_dir / name, text);
    }
    return std::move(out.metrics);
  };
}

}  // namespace difflock::study
