#include "difflock/sim/sim_config.hpp"

#include <cmath>
#include <sstream>

namespace difflock::sim {
namespace {

/// Relative tolerance for "h divides Ts": Ts/h must be within this of an integer, so
/// decimal inputs like 0.01 / 0.0005 (not exact in binary) are accepted.
constexpr double kDivisibilityRelTol = 1e-9;

std::array<bool, kDiffs> diff_set(const ConfigTable& t, const char* key) {
  const std::vector<std::string> names(kDiffNames.begin(), kDiffNames.end());
  std::array<bool, kDiffs> set{};
  for (const std::string& s : t.strings(key, {}, names)) {
    for (int i = 0; i < kDiffs; ++i)
      if (s == kDiffNames[i]) {
        if (set[i]) t.fail(key, "'" + s + "' is listed twice");
        set[i] = true;
      }
  }
  return set;
}

std::string text(double x) {
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}

}  // namespace

long long SimConfig::steps_per_tick() const noexcept {
  return std::llround(ecu_period_s / h_s);
}

SimConfig sim_config_from(const ConfigTable& t) {
  SimConfig c;
  using R = NumberRule;
  // The default 2.5 ms is the step-size study's (plant.hpp); the wheel-end and tire modes
  // (~14 Hz) bound it well below 10 ms. Below 10 us a run is over 1e8 steps (and Ts/h over
  // 1e4), nothing gains from it.
  c.h_s = t.number("h_s", c.h_s, R::closed(1e-5, 0.01, "explicit plant integration step"));
  c.ecu_period_s = t.number("ecu_period_s", c.ecu_period_s,
                            R::closed(1e-3, 0.1, "ECU tasks run at 1..100 ms; the thesis: 10 ms"));
  const double ratio = c.ecu_period_s / c.h_s;
  const double n = std::round(ratio);
  if (n < 1.0 || std::abs(ratio - n) > kDivisibilityRelTol * ratio) {
    t.fail("h_s", "the plant step " + text(c.h_s) + " s must divide sim.ecu_period_s = " +
                      text(c.ecu_period_s) + " s (ratio " + text(ratio) + " is not an integer)");
  }
  c.duration_s =
      t.number("duration_s", c.duration_s, R::above(0.0, 3600.0, "one hour of simulated time"));
  if (c.duration_s < c.ecu_period_s) {
    t.fail("duration_s",
           "must be at least one ECU period (sim.ecu_period_s = " + text(c.ecu_period_s) + " s)");
  }
  c.hold_after_lock_s = t.number("hold_after_lock_s", c.hold_after_lock_s,
                                 R::closed(0.0, 3600.0, "at most a run's duration"));
  c.end_on_lock = t.boolean("end_on_lock", c.end_on_lock);
  c.stop_speed_mps = t.number("stop_speed_mps", c.stop_speed_mps,
                              R::closed(0.0, 2.0, "walking pace: above it the truck moves"));
  // Bounded above: ratio <= 1e4 by the ranges of h_s and ecu_period_s, so this is exact.
  c.trace_decimation = t.integer("trace_decimation", c.steps_per_tick(), 1, 1000000);
  // The trace is held in memory: one row of some 60 doubles per trace_decimation steps.
  const double rows = c.duration_s / (c.h_s * static_cast<double>(c.trace_decimation));
  if (rows > static_cast<double>(kMaxTraceRows)) {
    t.fail(t.has("trace_decimation") ? "trace_decimation" : "duration_s",
           "sim.duration_s / (sim.h_s * sim.trace_decimation) = " + text(std::ceil(rows)) +
               " trace rows; at most " + std::to_string(kMaxTraceRows) +
               " (raise sim.trace_decimation)");
  }
  c.controller = t.string("controller", c.controller, controller_names());
  c.lock_at_start = diff_set(t, "lock_at_start");
  c.lock_request = diff_set(t, "lock_request");
  t.finish();
  return c;
}

void to_config(const SimConfig& c, toml::table& t) {
  t.insert_or_assign("h_s", c.h_s);
  t.insert_or_assign("ecu_period_s", c.ecu_period_s);
  t.insert_or_assign("duration_s", c.duration_s);
  t.insert_or_assign("hold_after_lock_s", c.hold_after_lock_s);
  t.insert_or_assign("end_on_lock", c.end_on_lock);
  t.insert_or_assign("stop_speed_mps", c.stop_speed_mps);
  t.insert_or_assign("trace_decimation", c.trace_decimation);
  t.insert_or_assign("controller", c.controller);
  for (const auto& [key, set] :
       {std::pair{"lock_at_start", c.lock_at_start}, std::pair{"lock_request", c.lock_request}}) {
    toml::array a;
    for (int i = 0; i < kDiffs; ++i)
      if (set[i]) a.push_back(kDiffNames[i]);
    t.insert_or_assign(key, std::move(a));
  }
}

}  // namespace difflock::sim
