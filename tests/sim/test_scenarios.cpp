// Scenario layer and the truck world through the runner: built-in scenarios, layering and
// located errors, resolved config reproducing the trace bit for bit, and the closed-loop
// physics acceptance of issue 4 (split-mu spin-up without control, climbing when locked).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/test/alloc_counter.hpp"

namespace sim = difflock::sim;
using difflock::ConfigDocument;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const difflock::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string csv_of(const sim::RunResult& r) {
  std::ostringstream os;
  r.trace.write_csv(os);
  return os.str();
}

sim::RunResult run_with(const char* scenario, const std::vector<std::string>& sets) {
  ConfigDocument doc = sim::load_scenario(scenario);
  sim::apply_overrides(doc, sets);
  return sim::run(sim::prepare(doc));
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(DIFFLOCK_BINARY_DIR) / "test_sim_tmp";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST(Scenarios, BuiltInsAreTheShippedFiles) {
  EXPECT_EQ(sim::builtin_scenario_names(), (std::vector<std::string>{"gravel", "split-mu"}));
  for (const auto& name : sim::builtin_scenario_names()) {
    std::ifstream f(std::filesystem::path(DIFFLOCK_SOURCE_DIR) / "configs/scenarios" /
                    (name + ".toml"));
    std::stringstream ss;
    ss << f.rdbuf();
    EXPECT_EQ(ss.str(), std::string(*sim::builtin_scenario_text(name))) << name;
  }
  const sim::PreparedScenario sm = sim::prepare(sim::load_scenario("split-mu"));
  EXPECT_EQ(sm.scenario.gear, 9);
  EXPECT_DOUBLE_EQ(sm.scenario.entry_speed_kmh, 40.0);
  const sim::PreparedScenario gr = sim::prepare(sim::load_scenario("gravel"));
  EXPECT_EQ(gr.scenario.gear, 6);
  EXPECT_DOUBLE_EQ(gr.scenario.entry_speed_kmh, 15.0);
}

TEST(Scenarios, ErrorsNameFileLineAndKey) {
  EXPECT_NE(message_of([] { sim::load_scenario("split-nu"); }).find("did you mean 'split-mu'"),
            std::string::npos);
  const auto f = temp_file("bad_key.toml", "base = \"split-mu\"\n\n[truck]\nmass_kgg = 1\n");
  EXPECT_EQ(message_of([&] { sim::prepare(sim::load_scenario(f.string())); }),
            f.string() + ":4: key 'truck.mass_kgg': unknown key (did you mean 'mass_kg'?)");
  // A value inherited from the built-in base keeps the built-in's name and line.
  ConfigDocument d = sim::load_scenario(temp_file("base.toml", "base = \"gravel\"\n").string());
  difflock::apply_override(d, "sim.h_s=0.003");
  EXPECT_NE(message_of([&] { sim::prepare(d); }).find("--set:1: key 'sim.h_s': the plant step"),
            std::string::npos);
  const auto g = temp_file("bad_base.toml", "base = \"gravl\"\n");
  EXPECT_NE(message_of([&] { sim::load_scenario(g.string()); })
                .find(":1: key 'base': expected one of gravel|split-mu, got 'gravl' (did you mean "
                      "'gravel'?)"),
            std::string::npos);
#if !defined(DIFFLOCK_SIM_WITH_CONTROL)
  // Without the controller core its tables are unknown and its names unavailable.
  ConfigDocument t = sim::load_scenario("split-mu");
  difflock::apply_override(t, "lqr.q1=3");
  EXPECT_NE(message_of([&] { sim::prepare(t); }).find("key 'lqr': unknown key"), std::string::npos);
  ConfigDocument c = sim::load_scenario("split-mu");
  difflock::apply_override(c, "sim.controller=smc");
  EXPECT_NE(message_of([&] { sim::prepare(c); }).find("not available"), std::string::npos);
#endif
}

TEST(Scenarios, ResolvedConfigReproducesTheTraceBitForBit) {
  for (const char* name : {"split-mu", "gravel"}) {
    ConfigDocument doc = sim::load_scenario(name);
    sim::apply_overrides(doc, {"sim.duration_s=8", "sensors.seed=11", "sim.trace_decimation=7"});
    const sim::PreparedScenario prep = sim::prepare(doc);
    const std::string first = csv_of(sim::run(prep));
    const auto file =
        temp_file(std::string(name) + "_resolved.toml", difflock::to_toml_string(prep.resolved));
    const sim::PreparedScenario again = sim::prepare(sim::load_scenario(file.string()));
    EXPECT_EQ(difflock::to_toml_string(again.resolved), difflock::to_toml_string(prep.resolved));
    const std::string second = csv_of(sim::run(again));
    EXPECT_GT(first.size(), 10000u);
    EXPECT_EQ(first, second) << name;
    // And the seed matters: another sensor seed gives another trace.
    ConfigDocument other = sim::load_scenario(file.string());
    difflock::apply_override(other, "sensors.seed=12");
    EXPECT_NE(csv_of(sim::run(sim::prepare(other))), first);
  }
}

TEST(Scenarios, SplitMuSpinsUpWithoutControlAndClimbsLockedByHand) {
  // Without control the left (ice) wheels spin up and the truck loses speed on the grade.
  const sim::RunResult open = run_with("split-mu", {"sim.duration_s=12"});
  const auto& tr = open.trace;
  const std::size_t last = tr.rows() - 1;
  const auto col = [&](const char* n) { return static_cast<std::size_t>(tr.column(n)); };
  EXPECT_GT(tr.at(last, col("omega_1")) - tr.at(last, col("omega_2")), 10.0);
  EXPECT_GT(tr.at(last, col("omega_3")) - tr.at(last, col("omega_4")), 10.0);
  EXPECT_LT(tr.at(last, col("v")), 40.0 / 3.6 - 2.0);
  EXPECT_EQ(sim::failure_reason(open.metrics), "never_activated");
  // With all three locked by hand at the start the truck holds its speed up the hill.
  const sim::RunResult locked =
      run_with("split-mu", {"sim.duration_s=12", "sim.end_on_lock=false", "sim.trace_decimation=1",
                            "sim.lock_at_start=[\"ia\",\"iw_front\",\"iw_rear\"]"});
  const auto& lt = locked.trace;
  const std::size_t l = lt.rows() - 1;
  EXPECT_TRUE(locked.metrics.synchronized);
  EXPECT_NEAR(lt.at(l, col("v")), 40.0 / 3.6, 0.3);
  EXPECT_EQ(lt.at(l, col("lock_ia")), 1.0);
  EXPECT_GT(lt.at(l, col("x")), 120.0);  // past the start of the split section
  // The locks hold the differential-side nodes together: no speed difference across any
  // dog clutch (rounding; the plant projects onto the constraints every 64 steps).
  const double scale = lt.at(l, col("omega_1"));
  for (const char* d : {"lock_dw_ia", "lock_dw_iw_front", "lock_dw_iw_rear"})
    for (std::size_t row = 0; row < lt.rows(); ++row)
      ASSERT_LE(std::fabs(lt.at(row, col(d))), 1e-9 * scale) << d << " row " << row;
  // The wheel ends hang on them by their half shafts, linear spring-dampers T_i = k theta_i +
  // c dtheta_i/dt with dtheta_i/dt = w_node - w_i, so with the nodes locked together the twist
  // difference theta_4 - theta_1 is the integral of w_1 - w_4. The plant integrates it with
  // the trapezoidal rule and reports T_i as the mean over each step, k (theta_i at the middle
  // of the step) + c (mean twist rate), so at the end of a step
  //   k (theta_4 - theta_1) = (T_4 - T_1) - (c - k h / 2) mean(w_1 - w_4 over the step),
  // which must equal k times the trapezoid sum of w_1 - w_4 over the rows (one per step).
  const double k = 40000.0, c = 140.0, h = sim::SimConfig{}.h_s;  // configs/truck.toml, sim.h_s
  const auto w14 = [&](std::size_t row) {
    return lt.at(row, col("omega_1")) - lt.at(row, col("omega_4"));
  };
  const auto twist = [&](std::size_t row) {
    const double mean = 0.5 * (w14(row - 1) + w14(row));
    return (lt.at(row, col("T_halfshaft_4")) - lt.at(row, col("T_halfshaft_1")) -
            (c - 0.5 * k * h) * mean) /
           k;
  };
  const std::size_t first = 100;  // after the hand-lock impact has rung out a little
  double integral = 0.0, worst = 0.0, largest = 0.0;
  for (std::size_t row = first + 1; row <= l; ++row) {
    integral += 0.5 * (w14(row - 1) + w14(row)) * (lt.at(row, 0) - lt.at(row - 1, 0));
    const double predicted = twist(row) - twist(first);
    worst = std::max(worst, std::fabs(integral - predicted));
    largest = std::max(largest, std::fabs(predicted));
  }
  std::printf("locked split-mu: twist difference up to %.3g rad, half-shaft law off by %.3g rad\n",
              largest, worst);
  EXPECT_GT(largest,
            1e-3);  // the left (ice) and right (wet) half shafts do carry different torques
  // Rounding, and the half-shaft stubs' equality between projections.
  EXPECT_LT(worst, 1e-6 * largest);
}

TEST(Scenarios, FirstTraceRowIsTheRealState) {
  // Row 0 is the steady start itself (issue 13: it used to show mu = 0 under a 6.9 kN
  // force): the friction under each wheel, forces within it, the engine and clutch state.
  const sim::RunResult r = run_with("split-mu", {"sim.duration_s=1"});
  const sim::Trace& tr = r.trace;
  ASSERT_GT(tr.rows(), 1u);
  const auto col = [&](const std::string& n) { return static_cast<std::size_t>(tr.column(n)); };
  EXPECT_EQ(tr.at(0, col("t")), 0.0);
  for (int i = 1; i <= 4; ++i) {
    const std::string n = std::to_string(i);
    EXPECT_EQ(tr.at(0, col("mu_" + n)), 1.0) << "dry approach, MathWorks D";
    EXPECT_GT(tr.at(0, col("F_" + n)), 0.0);
    EXPECT_LE(tr.at(0, col("F_" + n)), tr.at(0, col("mu_" + n)) * tr.at(0, col("Fz_" + n)));
  }
  EXPECT_NEAR(tr.at(0, col("engine_speed_rpm")), tr.at(1, col("engine_speed_rpm")), 1.0);
  EXPECT_GT(tr.at(0, col("engine_speed_rpm")), 1000.0);
  EXPECT_EQ(tr.at(0, col("clutch_engaged")), 1.0);
  EXPECT_EQ(tr.at(0, col("clutch_slip_radps")), 0.0);
}

TEST(Scenarios, HandLockRequestsEngageOnlyThroughTheWindow) {
  // The thesis's motivation: requests held from t = 0 without synchronization. The IA
  // difference drifts slowly through the window and its clutch engages after the split
  // section begins; the IW differences shoot through the window faster than the sleeve
  // travel (0.2 s), so those clutches never engage and the run times out.
  const sim::RunResult r = run_with(
      "split-mu", {"sim.duration_s=10", "sim.lock_request=[\"ia\",\"iw_front\",\"iw_rear\"]"});
  const sim::Metrics& m = r.metrics;
  EXPECT_TRUE(m.activated);
  EXPECT_EQ(m.t_start_s, 0.0);
  EXPECT_FALSE(m.synchronized);
  EXPECT_EQ(sim::failure_reason(m), "timeout");
  EXPECT_GT(m.lock_times_s[0], 1.0);
  EXPECT_TRUE(std::isnan(m.lock_times_s[1]));
  EXPECT_TRUE(std::isnan(m.lock_times_s[2]));
  EXPECT_GT(m.shock_energy_J, 0.0);
}

TEST(Scenarios, JerkAndEffortConvergeUnderStepHalving) {
  // The window metrics come from the plant's true signals at the plant step; refining h must
  // converge them (the jerk is not step noise: a jump in a would scale 1/h). With the
  // compliant shafts a lock engagement is a finite-rate torque shunt: the plastic impact
  // takes only the differential-side inertias. The jerk weighs the driveline's torsional
  // modes by their frequency squared, so it converges slowly, but toward the finest step with
  // every halving. Measured with the staggered scheme (plant.hpp), halving from the default
  // h = 2.5 ms: jerk 0.827, 0.857, 0.868, 0.873, 0.879 m/s^3 and IA lock impact loss 0.8674,
  // 0.8749, 0.8751, 0.8751, 0.8760 J at h = 2.5 .. 0.156 ms. The jerk at the default step is
  // 5.9 % below the finest step's (the first-order scheme at its default h = 1 ms: 4.1 %), so
  // the 5 % bound holds from h = 1.25 ms on. The loss is no longer first order (the old test's
  // halving ratios 1.6..2.6): it is within 0.1 % from 1.25 ms on, where the engagement
  // instant's step quantization is left; asserted: every finer step is closer to the finest
  // than the default step.
  constexpr int kSteps = 5;
  const double h0 = sim::SimConfig{}.h_s;
  double jerk[kSteps], engine[kSteps], shock[kSteps], hs[kSteps];
  for (int i = 0; i < kSteps; ++i) {
    hs[i] = h0 / static_cast<double>(1 << i);
    char step[64];
    std::snprintf(step, sizeof step, "sim.h_s=%.17g", hs[i]);
    ConfigDocument doc = sim::load_scenario("split-mu");
    sim::apply_overrides(
        doc, {step, "sim.duration_s=6", "sim.lock_request=[\"ia\",\"iw_front\",\"iw_rear\"]"});
    const sim::RunResult r = sim::run(sim::prepare(doc), {.record_trace = false});
    jerk[i] = r.metrics.jerk_rms_mps3;
    engine[i] = r.metrics.engine_impulse_Nms;
    shock[i] = r.metrics.shock_energy_J;
    std::printf("%s: jerk %.4f m/s^3, IA lock impact loss %.5f J\n", step, jerk[i], shock[i]);
    EXPECT_GT(jerk[i], 0.05);
  }
  const double finest = jerk[kSteps - 1];
  for (int i = 1; i + 1 < kSteps; ++i) {
    EXPECT_LT(std::fabs(jerk[i] - finest), std::fabs(jerk[i - 1] - finest)) << hs[i];
  }
  EXPECT_NEAR(jerk[1], finest, 0.05 * finest) << "h = default / 2";
  for (int i = 1; i + 1 < kSteps; ++i) {
    EXPECT_LT(std::fabs(shock[i] - shock[kSteps - 1]), std::fabs(shock[0] - shock[kSteps - 1]))
        << hs[i];
  }
  EXPECT_NEAR(engine[2], engine[3], 1e-3 * engine[3]);
}

TEST(Scenarios, TruckLoopDoesNotAllocatePerStep) {
  ASSERT_TRUE(difflock::test::allocation_counting_active());
  ConfigDocument doc = sim::load_scenario("gravel");
  sim::apply_overrides(doc, {"sim.end_on_lock=false"});
  const sim::PreparedScenario prep = sim::prepare(doc);
  auto world = prep.plant->create(prep.sim.h_s, prep.sim.lock_at_start);
  auto ecu = prep.controller->create();
  std::int64_t counts[2];
  for (int i = 0; i < 2; ++i) {
    sim::SimConfig c = prep.sim;
    c.duration_s = i == 0 ? 2.0 : 6.0;
    difflock::test::AllocationCounter counter;
    const sim::RunResult r = sim::run_closed_loop(c, *world, *ecu);
    counts[i] = counter.count();
    EXPECT_NEAR(r.metrics.t_final_s, c.duration_s, 1e-6);
  }
  EXPECT_EQ(counts[0], counts[1]);
}

TEST(Scenarios, OnePreparedScenarioRunsConcurrently) {
  // Re-entrancy: threads sharing one PreparedScenario get exactly the sequential result.
  ConfigDocument doc = sim::load_scenario("gravel");
  sim::apply_overrides(doc, {"sim.duration_s=5"});
  const sim::PreparedScenario prep = sim::prepare(doc);
  const std::string expected = csv_of(sim::run(prep));
  std::vector<std::string> got(4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < got.size(); ++i)
    threads.emplace_back([&, i] { got[i] = csv_of(sim::run(prep)); });
  for (auto& t : threads)
    t.join();
  for (const auto& g : got)
    EXPECT_EQ(g, expected);
}

TEST(Scenarios, RoadsAgreeWithThePlantsRoadFiles) {
  // configs/roads/<road>.toml (plant) and the [road] of each built-in scenario describe the
  // same thesis road: the resolved road tables must agree, so the two cannot drift apart.
  const std::pair<const char*, const char*> pairs[] = {{"split-mu", "split_mu"},
                                                       {"gravel", "gravel"}};
  for (const auto& [scenario, road] : pairs) {
    const sim::PreparedScenario prep = sim::prepare(sim::load_scenario(scenario));
    ConfigDocument doc = sim::load_scenario(scenario);
    ConfigDocument road_doc =
        difflock::load_config_file(std::filesystem::path(DIFFLOCK_SOURCE_DIR) / "configs/roads" /
                                   (std::string(road) + ".toml"));
    doc.root.erase("road");
    sim::merge_into(doc.root, std::move(road_doc.root));
    const sim::PreparedScenario from_road_file = sim::prepare(doc);
    EXPECT_EQ(difflock::to_toml_string(*from_road_file.resolved["road"].as_table()),
              difflock::to_toml_string(*prep.resolved["road"].as_table()))
        << scenario;
  }
}
