#include "difflock/study/sim_run.hpp"

#include <sstream>

#include "difflock/common/config.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/sim/metrics.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/sim/trace_mat.hpp"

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

RunFunction simulator_run_function() {
  return [](const RunSpec& spec) -> nlohmann::json {
    const sim::PreparedScenario prep = prepared(spec);
    const bool trace = !spec.trace_dir.empty();
    const sim::RunResult r =
        sim::run(prep, {.record_trace = trace, .measure_controller_time = false});
    nlohmann::json metrics = sim::to_json(r.metrics);
    if (trace) {
      std::filesystem::create_directories(spec.trace_dir);
      if (spec.trace_format == sim::TraceFormat::mat) {
        sim::write_trace_mat(spec.trace_dir / "trace.mat", r.trace, metrics);
      } else {
        std::ostringstream csv;
        r.trace.write_csv(csv);
        write_file_atomically(spec.trace_dir / "trace.csv", csv.str());
      }
      write_file_atomically(spec.trace_dir / "metrics.json", metrics.dump(2) + "\n");
      write_file_atomically(
          spec.trace_dir / "config.toml",
          "# difflock study: fully resolved configuration of this run; rerun with\n"
          "#   difflock simulate --scenario config.toml --out DIR\n" +
              to_toml_string(prep.resolved));
    }
    return metrics;
  };
}

}  // namespace difflock::study
