#include "difflock/study/sweep_plan.hpp"

#include <algorithm>
#include <cstdio>

#include "difflock/common/error.hpp"
#include "difflock/study/sim_run.hpp"

namespace difflock::study {

std::string run_index_name(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%03zu", i);
  return buf;
}

SweepPlan plan_sweep(const std::string& scenario, const std::string& controller,
                     const std::string& grid, const std::vector<std::string>& sets) {
  SweepPlan plan;
  plan.grid = resolve_grid(grid, controller);
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError({"--set", 0, s}, "expected KEY=VALUE");
    }
    plan.fixed.push_back({s.substr(0, eq), s.substr(eq + 1)});
    // A swept key takes every value of its axis: a --set of it has no single meaning.
    for (const auto& axis : plan.grid.axes) {
      if (axis.key == plan.fixed.back().key) {
        throw InputError({"--set", 0, axis.key},
                         "is swept by the grid " + plan.grid.source +
                             " ([[axis]] key); remove the --set or the axis");
      }
    }
  }
  const auto tunings = expand_grid(plan.grid);
  plan.specs.reserve(tunings.size());
  for (std::size_t i = 0; i < tunings.size(); ++i) {
    Overrides ov = tunings[i];
    ov.insert(ov.end(), plan.fixed.begin(), plan.fixed.end());
    plan.specs.push_back({scenario + "/" + controller + "/" + run_index_name(i), scenario,
                          controller, std::move(ov), std::filesystem::path()});
  }
  return plan;
}

void probe_sweep(const SweepPlan& plan, const RunFunction& run) {
  if (plan.specs.empty()) return;
  try {
    RunSpec probe = plan.specs.front();
    probe.trace_dir.clear();
    (void)run(probe);
    for (const auto& axis : plan.grid.axes) {
      const auto [lo, hi] = std::minmax_element(axis.values.begin(), axis.values.end());
      for (const double v : {*lo, *hi}) {
        RunSpec one = probe;
        for (auto& ov : one.overrides) {
          if (ov.key == axis.key) ov.value = format_double(v);
        }
        check_run_spec(one);
      }
    }
  } catch (const InputError& e) {
    // The grid's values reach the run as overrides: name the grid, not "--set".
    const InputLocation& at = e.where();
    bool from_user = false;
    for (const auto& f : plan.fixed)
      from_user = from_user || at.key == f.key;
    if (at.file != "--set" || from_user) throw;
    throw InputError({plan.grid.source, 0, at.key}, e.problem());
  }
}

}  // namespace difflock::study
