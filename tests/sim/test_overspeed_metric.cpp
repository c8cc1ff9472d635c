// The overspeed metric (metrics.hpp: overspeed_max_mps, issue 16 goal "no controller speeds
// the truck above the driver's request by more than the stated bound") in closed loop, every
// registered controller, split-µ and gravel seeds 1..15 (right track seed + 1, as the
// robustness campaign pairs them):
//  - it is what its definition says: with a trace row per plant step, the largest v − v_set
//    over the rows that follow a synchronizing tick, v_set the entry speed the driver model
//    holds (read from the resolved configuration, not from the metric's own source);
//  - with supervisor.driver_speed_bound_mps = 0.5 it stays within the bound over the whole
//    synchronization: overspeed_max_mps <= 0.5 + 3 σ_v, for every controller and case. The
//    ECU's governor (supervisor.hpp, driver_speed_cap_Nm) bounds its ESTIMATED speed,
//    v̂ − v_d <= 0.5 with v_d the estimate at activation; the metric is the true speed against
//    the set speed. The tolerance is what the ECU cannot see of the truck's speed: its speed
//    sensor's noise σ_v (sensors.speed_noise_mps; 3 σ, a Gaussian tail), through v̂ and v_d.
//    The estimate's lag behind an accelerating truck (the test prints the largest |v − v̂|
//    while synchronizing: 0.154 m/s) is the governor's to cover, by its lead a τ' and by
//    taking the faster of the estimated and the rolling-model acceleration; it is not in
//    the tolerance. v_d − v_set <= 3 σ_v is asserted too (the truck slows when its wheels
//    spin out), since the bound is relative to the speed at activation. Measured: largest
//    0.372 m/s (gravel seed 14, smc), the option's former rule 0.530 (seed 12, smc_exp).
//  - with the option off (the reproduction) it prints what each controller does.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "difflock/sim/metrics.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

#if defined(DIFFLOCK_SIM_WITH_CONTROL)
#include "closed_loop_oracles.hpp"

namespace sim = difflock::sim;
using difflock::test::col;
using difflock::test::prepared;
using difflock::test::resolved_number;

namespace {

constexpr double kBound_mps = 0.5;
constexpr double kSyncIa = static_cast<double>(static_cast<int>(difflock::control::Phase::sync_ia));
constexpr double kSyncIw = static_cast<double>(static_cast<int>(difflock::control::Phase::sync_iw));
const std::string kBoundSetting = "supervisor.driver_speed_bound_mps=0.5";
const std::string kEveryStep = "sim.trace_decimation=1";

struct Case {
  std::string name, scenario;
  std::vector<std::string> overrides;
};

/// "key=value" (appended, not `literal + to_string`: GCC 12's -Warray-bounds false positive
/// in inlined libstdc++ string code, bug 105329 family).
std::string setting(const char* key, int value) {
  std::string s = key;
  s += '=';
  s += std::to_string(value);
  return s;
}

std::vector<Case> cases() {
  std::vector<Case> out(1);
  out[0].name = "split_mu";
  out[0].scenario = "split-mu";
  for (int s = 1; s <= 15; ++s) {
    Case c;
    c.name = "gravel" + std::to_string(s);
    c.scenario = "gravel";
    c.overrides.push_back(setting("road.gravel_seed_left", s));
    c.overrides.push_back(setting("road.gravel_seed_right", s + 1));
    out.push_back(std::move(c));
  }
  return out;
}

/// max (v − v_set) over the plant steps after a synchronizing tick, from a per-step trace:
/// row m's speed counts when row m − 1 (the last tick before step m) synchronized.
double from_trace(const sim::Trace& tr, double v_set) {
  const std::size_t cv = col(tr, "v"), cp = col(tr, "phase");
  double worst = -INFINITY;
  for (std::size_t m = 1; m < tr.rows(); ++m) {
    const double p = tr.at(m - 1, cp);
    if (p != kSyncIa && p != kSyncIw) continue;
    worst = std::max(worst, tr.at(m, cv) - v_set);
  }
  return worst;
}

}  // namespace

TEST(OverspeedMetric, IsItsDefinitionAndStaysWithinTheBound) {
  double worst_bounded_mps = -INFINITY, worst_est_error_mps = 0.0, tolerance_mps = 0.0;
  std::printf("overspeed_max_mps (v - v_set while synchronizing):\n%-10s", "controller");
  for (const auto& c : cases())
    std::printf(" %10s", c.name.c_str());
  std::printf("\n");
  for (const auto& controller : sim::controller_names()) {
    if (controller == "none") continue;
    for (const bool bounded : {false, true}) {
      std::printf("%-10s", (controller + (bounded ? "+b" : "")).c_str());
      for (const auto& c : cases()) {
        std::vector<std::string> o = c.overrides;
        o.push_back("sim.controller=" + controller);
        o.push_back(kEveryStep);
        if (bounded) o.push_back(kBoundSetting);
        const sim::PreparedScenario p = prepared(c.scenario, o);
        const double v_set = resolved_number(p, "scenario", "entry_speed_kmh") / 3.6;
        const sim::RunResult r = sim::run(p, {.record_trace = true});
        const sim::Metrics& m = r.metrics;
        std::printf(" %10.3f", m.overspeed_max_mps);
        ASSERT_TRUE(m.activated) << controller << " " << c.name;
        EXPECT_EQ(m.overspeed_max_mps, from_trace(r.trace, v_set)) << controller << " " << c.name;
        if (!bounded) continue;
        const std::size_t cv = col(r.trace, "v"), ct = col(r.trace, "t"),
                          ce = col(r.trace, "est_v"), cp = col(r.trace, "phase");
        double v_start = NAN;
        for (std::size_t i = 0; i < r.trace.rows(); ++i) {
          const double ph = r.trace.at(i, cp);
          if (ph == kSyncIa || ph == kSyncIw)
            worst_est_error_mps =
                std::max(worst_est_error_mps, std::abs(r.trace.at(i, cv) - r.trace.at(i, ce)));
          if (std::isnan(v_start) && r.trace.at(i, ct) >= m.t_start_s) v_start = r.trace.at(i, cv);
        }
        const double tol_mps = 3.0 * resolved_number(p, "sensors", "speed_noise_mps");
        EXPECT_LE(v_start - v_set, tol_mps) << controller << " " << c.name;
        EXPECT_LE(m.overspeed_max_mps, kBound_mps + tol_mps)
            << controller << " " << c.name << " v(t_start) - v_set = " << v_start - v_set;
        worst_bounded_mps = std::max(worst_bounded_mps, m.overspeed_max_mps);
        tolerance_mps = tol_mps;
      }
      std::printf("\n");
    }
  }
  std::printf(
      "bounded: largest overspeed %.3f m/s (bound %.2f + tolerance %.3f); largest |v - v_est|"
      " while synchronizing %.3f m/s\n",
      worst_bounded_mps, kBound_mps, tolerance_mps, worst_est_error_mps);
}

#else
TEST(OverspeedMetric, NeedsTheControllerCore) {
  GTEST_SKIP() << "no controller core";
}
#endif
