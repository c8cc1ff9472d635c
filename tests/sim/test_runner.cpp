// Closed-loop runner on the kinematic toy world: end conditions, window, trace, no
// allocation per step, configuration checks of [sim].
#include <gtest/gtest.h>

#include <sstream>

#include "difflock/sim/runner.hpp"
#include "difflock/test/alloc_counter.hpp"
#include "toy_world.hpp"

namespace sim = difflock::sim;
using sim::testing::ScriptedEcu;
using sim::testing::ToyParams;
using sim::testing::ToyWorld;

namespace {
sim::SimConfig config(double duration_s = 10.0) {
  sim::SimConfig c;
  c.h_s = ToyParams{}.h_s;  // the toy world's own step (the closed forms below use it)
  c.trace_decimation = c.steps_per_tick();
  c.duration_s = duration_s;
  return c;
}
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const difflock::InputError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(Runner, SynchronizesAndHoldsTwoSeconds) {
  ToyWorld world(ToyParams{});
  ScriptedEcu ecu(1.0);
  const sim::RunResult r = sim::run_closed_loop(config(), world, ecu);
  const sim::Metrics& m = r.metrics;
  EXPECT_TRUE(m.synchronized);
  EXPECT_EQ(sim::failure_reason(m), "");
  EXPECT_EQ(m.end, sim::EndReason::synchronized);
  EXPECT_NEAR(m.t_start_s, 1.0, 1e-12);
  // Requests are applied from the step after the tick; held 0.5 s -> engaged at 1.5 s.
  EXPECT_NEAR(m.t_end_s, 1.5, 1e-12);
  EXPECT_NEAR(m.t_sync_s, 0.5, 1e-12);
  for (double t : m.lock_times_s)
    EXPECT_NEAR(t, 1.5, 1e-12);
  EXPECT_NEAR(m.t_final_s, 3.5, 1e-12);
  // Brakes 0 at t_start, 100 N m from the first step on: 4 * 100 * (0.5 - h/2).
  EXPECT_NEAR(m.brake_impulse_Nms, 4.0 * 100.0 * (0.5 - 0.5e-3), 1e-9);
  // Engine: driver's request until the tick at 1.0 s, then half of it (override).
  EXPECT_NEAR(m.engine_impulse_Nms, 0.5 * (1000.0 + 500.0) * 1e-3 + 500.0 * (0.5 - 1e-3), 1e-9);
  EXPECT_NEAR(m.peak_brake_torque_Nm, 100.0, 0.0);
  EXPECT_NEAR(m.peak_brake_request_Nm, 100.0, 0.0);  // what the scripted ECU asks for
  EXPECT_NEAR(m.jerk_rms_mps3, 0.0, 0.0);
  EXPECT_NEAR(m.v_loss_mps, 0.0, 1e-12);
}

// overspeed_max_mps = max (v − v_driver) over the plant steps after a synchronizing tick:
// the ScriptedEcu synchronizes on the ticks 1.00 .. 1.49 s (locked at 1.5 s, `done` from
// then), so those steps run from 1.001 s to 1.500 s; v = v0 − decel·t is a closed form.
TEST(Runner, OverspeedIsTheLargestExcessWhileSynchronizing) {
  {  // accelerating: the last synchronizing step, v(1.5) = 11 + 2·1.5
    ToyParams p;
    p.decel_mps2 = -2.0;
    p.driver_speed_mps = 10.0;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_NEAR(r.metrics.overspeed_max_mps, 11.0 + 2.0 * 1.5 - 10.0, 1e-12);
  }
  {  // decelerating: the first step after the activation tick, v(1.001); negative
    ToyParams p;
    p.decel_mps2 = 2.0;
    p.driver_speed_mps = 10.0;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_NEAR(r.metrics.overspeed_max_mps, 11.0 - 2.0 * 1.001 - 10.0, 1e-12);
  }
  {  // no driver speed, or never synchronizing: NaN (null in metrics.json)
    ToyWorld world(ToyParams{});
    ScriptedEcu ecu(1.0);
    EXPECT_TRUE(std::isnan(sim::run_closed_loop(config(), world, ecu).metrics.overspeed_max_mps));
    ToyParams p;
    p.driver_speed_mps = 10.0;
    ToyWorld idle(p);
    ScriptedEcu never(1e9);
    EXPECT_TRUE(
        std::isnan(sim::run_closed_loop(config(3.0), idle, never).metrics.overspeed_max_mps));
  }
}

TEST(Runner, EndConditions) {
  {  // never activates -> timeout without a window
    ToyWorld world(ToyParams{});
    ScriptedEcu ecu(1e9);
    const auto r = sim::run_closed_loop(config(3.0), world, ecu);
    EXPECT_FALSE(r.metrics.synchronized);
    EXPECT_EQ(sim::failure_reason(r.metrics), "never_activated");
    EXPECT_NEAR(r.metrics.t_final_s, 3.0, 1e-12);
    EXPECT_TRUE(std::isnan(r.metrics.t_sync_s));
  }
  {  // activated, locks never engage -> timeout, window up to the end
    ToyParams p;
    p.engage_after_s = 1e9;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0);
    const auto r = sim::run_closed_loop(config(3.0), world, ecu);
    EXPECT_EQ(sim::failure_reason(r.metrics), "timeout");
    EXPECT_TRUE(std::isnan(r.metrics.t_end_s));
    EXPECT_NEAR(r.metrics.brake_impulse_Nms, 4.0 * 100.0 * (2.0 - 0.5e-3), 1e-9);
  }
  {  // decelerating at 2.2 m/s^2 from 11 m/s: below 0.1 m/s at the first tick after 4.954 s
    ToyParams p;
    p.decel_mps2 = 2.2;
    p.engage_after_s = 1e9;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_EQ(sim::failure_reason(r.metrics), "stopped");
    EXPECT_NEAR(r.metrics.t_final_s, 4.96, 1e-9);
    EXPECT_NEAR(r.metrics.v_loss_mps, 2.2 * (4.96 - 1.0), 1e-9);
  }
  {  // road end at x = 22 m: 11 m/s -> passed after 2 s, seen at the tick at 2.01 s
    ToyParams p;
    p.road_length_m = 22.0;
    ToyWorld world(p);
    ScriptedEcu ecu(1e9);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_EQ(r.metrics.end, sim::EndReason::road_end);
    EXPECT_EQ(sim::failure_reason(r.metrics), "never_activated");
    EXPECT_NEAR(r.metrics.t_final_s, 2.01, 1e-9);
  }
  {  // supervisor abort
    ToyParams p;
    p.engage_after_s = 1e9;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0, 2.5);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_EQ(sim::failure_reason(r.metrics), "aborted:timeout");
    EXPECT_NEAR(r.metrics.t_final_s, 2.5, 1e-9);
  }
  {  // plant stall
    ToyParams p;
    p.stall_at_s = 1.2345;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_EQ(sim::failure_reason(r.metrics), "stalled");
    EXPECT_NEAR(r.metrics.t_final_s, 1.235, 1e-9);
  }
  {  // end_on_lock off: runs to duration, still synchronized
    ToyWorld world(ToyParams{});
    ScriptedEcu ecu(1.0);
    sim::SimConfig c = config(6.0);
    c.end_on_lock = false;
    const auto r = sim::run_closed_loop(c, world, ecu);
    EXPECT_TRUE(r.metrics.synchronized);
    EXPECT_NEAR(r.metrics.t_final_s, 6.0, 1e-9);
  }
}

// A non-finite plant state ends the run as a failure, also after every lock engaged (during
// the hold): never reported as synchronized.
TEST(Runner, NonFinitePlantIsAFailureEvenAfterTheLocks) {
  for (const double at_s : {1.2, 2.5}) {  // before the locks (1.5 s), during the hold
    ToyParams p;
    p.non_finite_at_s = at_s;
    ToyWorld world(p);
    ScriptedEcu ecu(1.0);
    const auto r = sim::run_closed_loop(config(), world, ecu);
    EXPECT_EQ(r.metrics.end, sim::EndReason::plant_fault) << at_s;
    EXPECT_FALSE(r.metrics.synchronized) << at_s;
    EXPECT_EQ(sim::failure_reason(r.metrics), "plant:non_finite") << at_s;
    EXPECT_NEAR(r.metrics.t_final_s, at_s, 1e-9) << at_s;
  }
}

TEST(Runner, HandLocks) {
  {  // held requests open the window at t = 0 with no controller
    ToyWorld world(ToyParams{});
    sim::NoController none;
    sim::SimConfig c = config();
    c.lock_request = {true, true, true};
    const auto r = sim::run_closed_loop(c, world, none);
    EXPECT_TRUE(r.metrics.synchronized);
    EXPECT_NEAR(r.metrics.t_start_s, 0.0, 0.0);
    EXPECT_NEAR(r.metrics.t_end_s, 0.5, 1e-12);
  }
  {  // locked at start and held: synchronized at t = 0, window of zero length
    ToyParams p;
    p.locked_at_start = {true, true, true};
    ToyWorld world(p);
    sim::NoController none;
    sim::SimConfig c = config();
    c.lock_at_start = {true, true, true};
    c.hold_after_lock_s = 4.0;
    const auto r = sim::run_closed_loop(c, world, none);
    EXPECT_TRUE(r.metrics.synchronized);
    EXPECT_EQ(r.metrics.t_sync_s, 0.0);
    EXPECT_EQ(r.metrics.jerk_rms_mps3, 0.0);
    EXPECT_NEAR(r.metrics.t_final_s, 4.0, 1e-12);
    // The request was held: the lock stayed engaged to the end.
    const int col = r.trace.column("lock_iw_rear");
    ASSERT_GE(col, 0);
    EXPECT_EQ(r.trace.at(r.trace.rows() - 1, static_cast<std::size_t>(col)), 1.0);
  }
  {  // locked by hand from the start, then rolls to a stop: not synchronized (issue 13)
    for (bool end_on_lock : {true, false}) {
      ToyParams p;
      p.locked_at_start = {true, true, true};
      p.decel_mps2 = 11.0;                   // stops after 1 s, before hold_after_lock_s = 4 s
      if (!end_on_lock) p.decel_mps2 = 1.1;  // stops after 10 s, inside duration_s
      ToyWorld world(p);
      sim::NoController none;
      sim::SimConfig c = config(20.0);
      c.lock_at_start = {true, true, true};
      c.hold_after_lock_s = 4.0;
      c.end_on_lock = end_on_lock;
      const auto r = sim::run_closed_loop(c, world, none);
      EXPECT_FALSE(r.metrics.synchronized) << end_on_lock;
      EXPECT_EQ(r.metrics.end, sim::EndReason::stopped) << end_on_lock;
      EXPECT_EQ(sim::failure_reason(r.metrics), "stopped") << end_on_lock;
      EXPECT_TRUE(std::isnan(r.metrics.t_sync_s)) << end_on_lock;
    }
  }
}

TEST(Runner, TraceLayoutDecimationAndDeterminism) {
  ToyWorld world(ToyParams{});
  ScriptedEcu ecu(1.0);
  sim::SimConfig c = config();
  c.trace_decimation = 20;
  const auto r = sim::run_closed_loop(c, world, ecu);
  // 3.5 s at 20 ms: rows at 0, 0.02, ..., 3.5.
  EXPECT_EQ(r.trace.rows(), 176u);
  EXPECT_EQ(r.trace.names().front(), "t");
  EXPECT_EQ(r.trace.names().back(), "phase");
  EXPECT_EQ(r.trace.names(), sim::trace_column_names({"est_t", "ref_2t"}));
  const auto t = r.trace.column_values(0);
  EXPECT_NEAR(t[1], 0.02, 1e-15);
  EXPECT_NEAR(t.back(), 3.5, 1e-12);
  const auto ref = r.trace.column_values(static_cast<std::size_t>(r.trace.column("ref_2t")));
  EXPECT_NEAR(ref[100], 4.0, 1e-12);  // tick at 2.0 s
  std::ostringstream a, b;
  r.trace.write_csv(a);
  EXPECT_NE(a.str().find(",sync_ia\n"), std::string::npos);
  EXPECT_NE(a.str().find(",done\n"), std::string::npos);
  // The same instances rerun (reset inside) give the same bytes; a run without a trace
  // gives the same metrics.
  const auto r2 = sim::run_closed_loop(c, world, ecu);
  r2.trace.write_csv(b);
  EXPECT_EQ(a.str(), b.str());
  const auto r3 = sim::run_closed_loop(c, world, ecu, {.record_trace = false});
  EXPECT_EQ(r3.trace.rows(), 0u);
  EXPECT_EQ(r3.metrics.brake_impulse_Nms, r.metrics.brake_impulse_Nms);
  EXPECT_EQ(r3.metrics.t_end_s, r.metrics.t_end_s);
}

TEST(Runner, NoAllocationPerStep) {
  // Allocations happen only while setting up: a run three times as long allocates the same
  // number of times.
  ASSERT_TRUE(difflock::test::allocation_counting_active());
  ToyParams p;
  p.engage_after_s = 1e9;
  ToyWorld world(p);
  ScriptedEcu ecu(1.0);
  std::int64_t counts[2];
  for (int i = 0; i < 2; ++i) {
    const sim::SimConfig c = config(i == 0 ? 5.0 : 15.0);
    difflock::test::AllocationCounter counter;
    const auto r = sim::run_closed_loop(c, world, ecu);
    counts[i] = counter.count();
    EXPECT_EQ(sim::failure_reason(r.metrics), "timeout");
  }
  EXPECT_EQ(counts[0], counts[1]);
}

TEST(SimConfig, RejectsStepThatDoesNotDivideThePeriod) {
  auto doc = difflock::parse_config_string("[sim]\nh_s = 0.003\n", "s.toml");
  const difflock::ConfigTable root(doc);
  EXPECT_EQ(message_of([&] { sim::sim_config_from(root.table("sim")); }),
            "s.toml:2: key 'sim.h_s': the plant step 0.0030000000000000001 s must divide "
            "sim.ecu_period_s = 0.01 s (ratio 3.3333333333333335 is not an integer)");
  auto ok = difflock::parse_config_string("[sim]\nh_s = 0.0005\nlock_at_start = [\"ia\"]\n", "s");
  const sim::SimConfig c = sim::sim_config_from(difflock::ConfigTable(ok).table("sim"));
  EXPECT_EQ(c.steps_per_tick(), 20);
  EXPECT_EQ(c.trace_decimation, 20);
  EXPECT_TRUE(c.lock_at_start[0]);
  EXPECT_FALSE(c.lock_at_start[1]);
  auto bad = difflock::parse_config_string("[sim]\nlock_request = [\"ia\", \"iw_rea\"]\n", "s");
  EXPECT_NE(message_of([&] {
              sim::sim_config_from(difflock::ConfigTable(bad).table("sim"));
            }).find("did you mean 'iw_rear'"),
            std::string::npos);
}

TEST(SimConfig, RoundTripsThroughToml) {
  sim::SimConfig c;
  c.h_s = 5e-4;
  c.duration_s = 12.5;
  c.controller = "smc";
  c.lock_request = {false, true, true};
  c.trace_decimation = 7;
  toml::table t;
  sim::to_config(c, t);
  toml::table root;
  root.insert("sim", t);
  const auto doc = difflock::parse_config_string(difflock::to_toml_string(root), "rt");
  const sim::SimConfig back = sim::sim_config_from(difflock::ConfigTable(doc).table("sim"));
  EXPECT_EQ(back.h_s, c.h_s);
  EXPECT_EQ(back.duration_s, c.duration_s);
  EXPECT_EQ(back.controller, c.controller);
  EXPECT_EQ(back.lock_request, c.lock_request);
  EXPECT_EQ(back.trace_decimation, c.trace_decimation);
}
