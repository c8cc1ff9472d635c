// Issue 16's controllers (mpc_act, smc_exp, alloc) in the closed loop with the real plant:
// every request finite and within its limits at every ECU tick, and no dog clutch engaged
// outside its window (the supervisor's job, asserted here on the true speed differences of
// every plant step and on the plant's own clutch log), on split-mu and gravel, default and
// slow brakes (30 ms + 60 ms). Whether a run synchronizes is printed, not asserted: the
// success rates are measured over many seeds (the report of issue 16, the study's campaign).
#include <gtest/gtest.h>

#include <iostream>
#include <string>
#include <vector>

#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

#if defined(DIFFLOCK_SIM_WITH_CONTROL)
#include "closed_loop_oracles.hpp"
#include "difflock/sim/truck_world.hpp"

namespace sim = difflock::sim;
using difflock::test::prepared;
using difflock::test::resolved_number;

namespace {

std::vector<std::string> overrides(const char* controller, bool slow) {
  std::vector<std::string> o;
  o.emplace_back("sim.trace_decimation=1");
  o.emplace_back("sim.duration_s=20");
  o.emplace_back("sim.controller=");
  o.back().append(controller);
  if (slow) {
    o.emplace_back("truck.brake_dead_time_s=0.03");
    o.emplace_back("truck.brake_lag_s=0.06");
  }
  return o;
}

std::string label(const char* scenario, const char* controller, bool slow) {
  std::string w(scenario);
  w.append("/").append(controller);
  if (slow) w.append("/slow brakes");
  return w;
}

}  // namespace

TEST(NewControllersClosedLoop, RequestsWithinLimitsAndLocksOnlyInsideTheWindow) {
  for (const char* controller : {"mpc_act", "smc_exp", "alloc"}) {
    for (const char* scenario : {"split-mu", "gravel"}) {
      for (bool slow : {false, true}) {
        if (slow && scenario[0] == 's') continue;  // split-mu: default brakes only
        const std::vector<std::string> o = overrides(controller, slow);
        const std::string what = label(scenario, controller, slow);
        const sim::PreparedScenario prep = prepared(scenario, o);
        const difflock::test::LockWindow window = difflock::test::lock_window(prep);
        auto world = prep.plant->create(prep.sim.h_s, prep.sim.lock_at_start);
        auto ecu = prep.controller->create();
        const sim::RunResult r = sim::run_closed_loop(prep.sim, *world, *ecu);
        const auto* truck = dynamic_cast<const sim::TruckWorld*>(world.get());
        ASSERT_NE(truck, nullptr);
        difflock::test::expect_requests_within_limits(
            r.trace, resolved_number(prep, "truck", "brake_capacity_Nm"), what);
        const std::vector<double> times =
            difflock::test::expect_trace_engagements_inside_window(r.trace, window, what);
        difflock::test::expect_logged_engagements_inside_window(truck->plant().clutch_events(),
                                                                window, times, what);
        std::cout << "[issue16] " << what << ": synchronized=" << r.metrics.synchronized
                  << " failure=" << sim::failure_reason(r.metrics)
                  << " t_sync_s=" << r.metrics.t_sync_s << " v_loss_mps=" << r.metrics.v_loss_mps
                  << "\n";
      }
    }
  }
}

#endif
