// The integrated-random-walk force model against the thesis's random walk in closed loop on
// the plant (issue 16 item 2): RMS error and lag (force_tracking.hpp) of the estimated
// transformed force differences F̃_ia, F̃_iw_front, F̃_iw_rear against the plant's true tire
// forces mapped by the same transform (F̃ = T F, T of estimation/model.cpp).
//
// Runs: the ECU with its activation threshold out of reach (supervisor.omega_controller_radps
// = 100, never activated: checked), so the estimate acts on nothing and both models see the
// identical plant trajectory (same wheels, same noise; checked): the comparison is of the
// estimators alone. Window: the rows at ECU ticks (the estimate at t_k against the truth at t_k)
// from the steer axle reaching the low-friction section (road.start_m) to the first lock engagement
// or the end of the run. Lag searched over 0..300 ms.
//
// Assertions: on split-mu and on gravel the new model's pooled lag is at least 15 % lower
// (measured: 25 % on split-mu, 31 % on gravel), and its RMS error at most 15 % higher
// (measured: +10 % split-mu, +5 % gravel). The RMS error is NOT "not worse": at the same
// noise bandwidth a force model with one more integrator trades error below ~2 Hz (where it
// is 2-4 times smaller) for gain peaking above it (|F̂/F| up to 1.5 at 2-3 Hz against 0.8),
// and the plant's true force differences carry about half their variance above 2 Hz (tire
// relaxation, shaft compliance and the gravel's 1 m friction texture at 4 m/s), which neither
// filter follows (Bode's sensitivity integral: less lag at equal bandwidth costs peaking).
// The 15 % bound pins that measured trade-off so that a regression shows; it is not tuned to
// pass a claim. The numbers of every case are printed.
//
// Roads: split-mu, and 20 gravel seeds (left 1000 + 2i, right +1, i = 0..19: the robustness
// campaign's convention), pooled; the lag also on every seed. 0.5 s in Release. The printed
// table is the one of the report:
//   ./build/tests/estimation/test_estimator_comparison
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "difflock/estimation/force_tracking.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

namespace sim = difflock::sim;
using difflock::estimation::ForceTracking;

namespace {

constexpr double kMaxLag_s = 0.3;
constexpr const char* kIrw = "estimator.force_model=\"integrated_random_walk\"";

struct Channels {
  std::vector<std::vector<double>> truth{3}, estimate{3};  // ia, iw_front, iw_rear
  double dt_s = 0.01;
  void append(const Channels& o) {
    for (int c = 0; c < 3; ++c) {
      truth[c].insert(truth[c].end(), o.truth[c].begin(), o.truth[c].end());
      estimate[c].insert(estimate[c].end(), o.estimate[c].begin(), o.estimate[c].end());
    }
  }
};

Channels channels_of(const sim::RunResult& r, double start_m, double Ts) {
  const sim::Trace& tr = r.trace;
  auto col = [&](const char* name) {
    const int c = tr.column(name);
    if (c < 0) throw std::runtime_error(std::string("trace has no column ") + name);
    return static_cast<std::size_t>(c);
  };
  const std::size_t t = col("t"), x = col("x");
  const std::size_t F[4] = {col("F_1"), col("F_2"), col("F_3"), col("F_4")};
  const std::size_t E[3] = {col("est_F_ia"), col("est_F_iw_front"), col("est_F_iw_rear")};
  const std::size_t L[3] = {col("lock_ia"), col("lock_iw_front"), col("lock_iw_rear")};
  Channels ch;
  ch.dt_s = Ts;
  for (std::size_t k = 0; k < tr.rows(); ++k) {
    if (tr.at(k, L[0]) + tr.at(k, L[1]) + tr.at(k, L[2]) > 0.0) break;
    const double ticks = tr.at(k, t) / Ts;
    if (std::abs(ticks - std::round(ticks)) > 1e-6 || tr.at(k, x) < start_m) continue;
    const double f1 = tr.at(k, F[0]), f2 = tr.at(k, F[1]), f3 = tr.at(k, F[2]), f4 = tr.at(k, F[3]);
    const double truth[3] = {0.5 * (f1 + f2 - f3 - f4), f1 - f2, f3 - f4};
    for (int c = 0; c < 3; ++c) {
      ch.truth[c].push_back(truth[c]);
      ch.estimate[c].push_back(tr.at(k, E[c]));
    }
  }
  return ch;
}

Channels run_case(const std::string& scenario, const std::vector<std::string>& sets, bool irw) {
  difflock::ConfigDocument doc = sim::load_scenario(scenario);
  sim::apply_overrides(doc, sets);
  // The ECU runs (estimator included) but never activates: the activation threshold at the
  // top of its range, above any difference these runs reach (checked below).
  difflock::apply_override(doc, "sim.controller=\"smc\"");
  difflock::apply_override(doc, "supervisor.omega_controller_radps=100.0");
  if (irw) difflock::apply_override(doc, kIrw);
  const sim::PreparedScenario prep = sim::prepare(doc);
  const double start_m = prep.resolved["road"]["start_m"].value_or(0.0);
  const sim::RunResult r = sim::run(prep, {.record_trace = true});
  EXPECT_FALSE(r.metrics.activated) << scenario;
  return channels_of(r, start_m, prep.sim.ecu_period_s);
}

ForceTracking track(const Channels& c) {
  return difflock::estimation::force_tracking(c.truth, c.estimate, c.dt_s, kMaxLag_s);
}

std::vector<std::string> gravel_seed(int i) {
  const int s = 1000 + 2 * i;
  return {"road.gravel_seed_left=" + std::to_string(s),
          "road.gravel_seed_right=" + std::to_string(s + 1)};
}

void print(const char* scenario, const char* model, const ForceTracking& t) {
  std::printf("| %-22s | %-22s | %9.0f | %7.1f | %5.3f | %6zu |\n", scenario, model, t.rms_error_N,
              1e3 * t.lag_s, t.correlation, t.samples);
}

void expect_same_truth(const Channels& a, const Channels& b) {
  for (int c = 0; c < 3; ++c)
    EXPECT_EQ(a.truth[c], b.truth[c]) << "channel " << c;
}

void expect_better(const char* label, const ForceTracking& rw, const ForceTracking& irw) {
  print(label, "random_walk", rw);
  print(label, "integrated_random_walk", irw);
  EXPECT_LT(irw.lag_s, 0.85 * rw.lag_s) << label;
  EXPECT_LE(irw.rms_error_N, 1.15 * rw.rms_error_N) << label;
}

}  // namespace

TEST(EstimatorComparison, TrackingSplitMuAndTwentyGravelSeeds) {
  std::printf("| scenario | model | RMS error N | lag ms | corr | samples |\n");
  const Channels srw = run_case("split-mu", {}, false), sirw = run_case("split-mu", {}, true);
  ASSERT_GT(srw.truth[0].size(), 50U);
  expect_same_truth(srw, sirw);
  expect_better("split-mu", track(srw), track(sirw));
  Channels grw, girw;
  for (int i = 0; i < 20; ++i) {
    const Channels a = run_case("gravel", gravel_seed(i), false);
    const Channels b = run_case("gravel", gravel_seed(i), true);
    ASSERT_GT(a.truth[0].size(), 50U);
    expect_same_truth(a, b);
    const std::string label = "gravel " + std::to_string(1000 + 2 * i);
    const ForceTracking ta = track(a), tb = track(b);
    print(label.c_str(), "random_walk", ta);
    print(label.c_str(), "integrated_random_walk", tb);
    EXPECT_LT(tb.lag_s, 0.85 * ta.lag_s) << label;  // the lag on every seed
    grw.append(a);
    girw.append(b);
  }
  expect_better("gravel, 20 seeds pooled", track(grw), track(girw));
}
