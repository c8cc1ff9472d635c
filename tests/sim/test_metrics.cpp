// Metrics window on closed-form signals (thesis (4.2)-(4.6)).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "difflock/sim/metrics.hpp"

namespace sim = difflock::sim;

namespace {

struct Window {
  double jerk_rms, engine, brake, v_loss, t_sync, shock, peak_yaw, peak_brake;
};

// a(t) = A sin(w t), v(t) = v0 + A/w (1 - cos w t), T_e = c, T_bi = i * t, M_z = -2 t,
// shock energy rising linearly. Window [t0, t0 + T].
Window evaluate(double h, double T) {
  constexpr double A = 0.8, w = 2.0 * M_PI * 1.5, v0 = 11.0, c = 1500.0, t0 = 0.5;
  const auto truth = [&](double t) {
    sim::PlantTruth tr;
    tr.t_s = t;
    const double s = t - t0;
    tr.a_mps2 = A * std::sin(w * s);
    tr.v_mps = v0 + A / w * (1.0 - std::cos(w * s));
    tr.T_e_Nm = c;
    for (int i = 0; i < 4; ++i)
      tr.T_b_Nm[i] = (i + 1) * s;
    tr.yaw_moment_Nm = -2.0 * s;
    tr.shock_energy_J = 10.0 + 3.0 * s;
    return tr;
  };
  sim::MetricsWindow win;
  win.open(truth(t0));
  const long long n = std::llround(T / h);
  for (long long k = 1; k <= n; ++k)
    win.add_step(truth(t0 + static_cast<double>(k) * h), h);
  win.close(truth(t0 + static_cast<double>(n) * h));
  sim::Metrics m;
  win.write(m, true);
  return {m.jerk_rms_mps3, m.engine_impulse_Nms, m.brake_impulse_Nms,  m.v_loss_mps,
          m.t_sync_s,      m.shock_energy_J,     m.peak_yaw_moment_Nm, m.peak_brake_torque_Nm};
}

}  // namespace

TEST(Metrics, ClosedFormSignals) {
  constexpr double A = 0.8, w = 2.0 * M_PI * 1.5;
  const double T = 2.0;  // three full periods
  const Window m = evaluate(1e-3, T);
  // (4.4): jerk = A w cos(w t); its RMS over whole periods is A w / sqrt(2).
  EXPECT_NEAR(m.jerk_rms, A * w / std::sqrt(2.0), 1e-4 * A * w);
  // (4.6) constant torque, (4.5) linear torques: the trapezoid rule is exact.
  EXPECT_NEAR(m.engine, 1500.0 * T, 1e-9);
  EXPECT_NEAR(m.brake, (1 + 2 + 3 + 4) * T * T / 2.0, 1e-9);
  // (4.3) over whole periods v returns to v0; (4.2).
  EXPECT_NEAR(m.v_loss, 0.0, 1e-9);
  EXPECT_NEAR(m.t_sync, T, 1e-12);
  EXPECT_NEAR(m.shock, 3.0 * T, 1e-9);
  EXPECT_NEAR(m.peak_yaw, 2.0 * T, 1e-9);
  EXPECT_NEAR(m.peak_brake, 4.0 * T, 1e-9);
}

TEST(Metrics, JerkConvergesUnderStepHalving) {
  // The backward-difference jerk converges to the exact RMS as h shrinks (O(h^2) for a
  // smooth acceleration): halving h must shrink the error at least threefold.
  constexpr double A = 0.8, w = 2.0 * M_PI * 1.5;
  const double exact = A * w / std::sqrt(2.0);
  double prev_err = 0.0;
  for (double h : {4e-3, 2e-3, 1e-3, 5e-4}) {
    const double err = std::abs(evaluate(h, 2.0).jerk_rms - exact);
    if (prev_err > 0.0) {
      EXPECT_LT(err, prev_err / 3.0) << "h = " << h;
    }
    prev_err = err;
  }
}

TEST(Metrics, JsonKeysAndNulls) {
  sim::Metrics m;  // never activated, timed out
  m.end = sim::EndReason::timeout;
  const nlohmann::json j = sim::to_json(m);
  for (const char* key :
       {"synchronized", "failure", "t_start_s", "t_end_s", "t_sync_s", "v_loss_mps",
        "jerk_rms_mps3", "brake_impulse_Nms", "engine_impulse_Nms", "lock_times_s",
        "shock_energy_J", "peak_yaw_moment_Nm", "peak_brake_torque_Nm", "peak_brake_request_Nm",
        "overspeed_max_mps", "abort_reason"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j.size(), 16u);
  EXPECT_TRUE(j["abort_reason"].is_null());
  EXPECT_EQ(j["failure"], "never_activated");
  EXPECT_TRUE(j["t_sync_s"].is_null());
  EXPECT_TRUE(j["lock_times_s"]["iw_rear"].is_null());
  m.activated = true;
  EXPECT_EQ(sim::failure_reason(m), "timeout");
  m.end = sim::EndReason::aborted;
  m.abort_reason = difflock::control::AbortReason::wheel_speed_fault;
  EXPECT_EQ(sim::failure_reason(m), "aborted:wheel_speed_fault");
  EXPECT_EQ(sim::to_json(m)["abort_reason"], "wheel_speed_fault");
  // All clutches engaged before the abort: not a failure, but the reason is still reported.
  m.synchronized = true;
  EXPECT_TRUE(sim::to_json(m)["failure"].is_null());
  EXPECT_EQ(sim::to_json(m)["abort_reason"], "wheel_speed_fault");
}
