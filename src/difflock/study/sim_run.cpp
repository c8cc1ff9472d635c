#include "difflock/study/sim_run.hpp"

#include <filesystem>
#include <sstream>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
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

namespace {

// The run and its files. Text files are returned in memory; trace.mat is binary and libmatio
// writes files only, so a mat trace goes straight to `mat_path`.
RunOutput run_spec(const RunSpec& spec, const std::filesystem::path& mat_path) {
  const sim::PreparedScenario prep = prepared(spec);
  const bool trace = !spec.trace_dir.empty();
  const sim::RunResult r =
      sim::run(prep, {.record_trace = trace, .measure_controller_time = false});
  RunOutput out{sim::to_json(r.metrics), {}};
  if (trace) {
    if (spec.trace_format == sim::TraceFormat::mat) {
      sim::write_trace_mat(mat_path, r.trace, out.metrics);
    } else {
      std::ostringstream csv;
      r.trace.write_csv(csv);
      out.files.emplace_back("trace.csv", csv.str());
    }
    out.files.emplace_back("metrics.json", out.metrics.dump(2) + "\n");
    out.files.emplace_back(
        "config.toml",
        "# difflock study: fully resolved configuration of this run; rerun with\n"
        "#   difflock simulate --scenario config.toml --out DIR\n" +
            to_toml_string(prep.resolved));
  }
  return out;
}

}  // namespace

RunOutput run_spec_in_memory(const RunSpec& spec) {
  if (!spec.trace_dir.empty() && spec.trace_format == sim::TraceFormat::mat) {
    throw InputError({"--trace-format", 0, "mat"},
                     "runs executed elsewhere return their traces as text; use csv");
  }
  return run_spec(spec, {});
}

RunFunction simulator_run_function() {
  return [](const RunSpec& spec) -> nlohmann::json {
    if (!spec.trace_dir.empty()) std::filesystem::create_directories(spec.trace_dir);
    RunOutput out = run_spec(spec, spec.trace_dir / "trace.mat");
    for (const auto& [name, text] : out.files)
      write_file_atomically(spec.trace_dir / name, text);
    return std::move(out.metrics);
  };
}

}  // namespace difflock::study
