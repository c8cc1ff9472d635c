// Supervisor robustness (issue 7 items 2 and 3): the plausibility checks between signals
// catch the faults the simulator injects (dropout, stuck sensor, speed bias, silent lock
// switch) and nothing on healthy signals; and, over thousands of random input sequences and
// configurations, the supervisor never requests a lock for an open differential outside
// the window, releases everything when aborted, and latches the abort.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "difflock/control/supervisor.hpp"
#include "difflock/control/tuning.hpp"

namespace dc = difflock::control;

namespace {

constexpr double kR = 0.5;
constexpr double kTs = 0.01;

dc::SupervisorInput healthy(double t, double v, double d_ia, double d_f, double d_r) {
  dc::SupervisorInput in;
  in.t_s = t;
  const double avg = 1.2 * v / kR;  // spinning: 20 % slip on average
  in.wheel_speed_radps = {avg + d_ia / 2 + d_f / 2, avg + d_ia / 2 - d_f / 2,
                          avg - d_ia / 2 + d_r / 2, avg - d_ia / 2 - d_r / 2};
  // Sensor noise: no two readings are bitwise equal.
  for (int i = 0; i < 4; ++i)
    in.wheel_speed_radps[static_cast<std::size_t>(i)] += 1e-3 * std::sin(37.0 * t + i);
  in.speed_mps = v;
  in.est_omega << avg, d_ia, d_f, d_r;
  in.est_speed_mps = v;
  in.driver_engine_request_Nm = 1000.0;
  return in;
}

/// Steps a synchronizing supervisor (activated by a large IA difference) for `seconds`,
/// applying `fault` to every input from `t_fault` on; returns the last output.
template <class Fault>
dc::SupervisorOutput run(dc::Supervisor& s, double seconds, double t_fault, Fault fault,
                         double d_ia = 5.0) {
  dc::SupervisorOutput out;
  for (int k = 0; k * kTs <= seconds; ++k) {
    const double t = k * kTs;
    const double v = 4.0 + 0.5 * t;  // accelerating truck: wheels change
    dc::SupervisorInput in = healthy(t, v, d_ia, 0.3, -0.3);
    if (t >= t_fault) fault(in);
    s.step(in, out);
    if (out.phase == dc::Phase::aborted) return out;
  }
  return out;
}

}  // namespace

TEST(SupervisorPlausibility, HealthySignalsNeverAbort) {
  dc::Supervisor s(dc::SupervisorConfig{}, kR);
  const auto out = run(s, 10.0, 1e9, [](dc::SupervisorInput&) {});
  EXPECT_EQ(out.phase, dc::Phase::sync_ia);
  EXPECT_EQ(out.abort_reason, dc::AbortReason::none);
}

TEST(SupervisorPlausibility, DroppedOutWheelSensorAbortsAfterThePlausibilityTime) {
  dc::SupervisorConfig c;
  dc::Supervisor s(c, kR);
  dc::SupervisorOutput out;
  double t_abort = -1.0;
  for (int k = 0; k < 200 && out.phase != dc::Phase::aborted; ++k) {
    dc::SupervisorInput in = healthy(k * kTs, 6.0, 5.0, 0.0, 0.0);
    if (k >= 50) in.wheel_speed_radps[2] = 0.0;
    s.step(in, out);
    t_abort = in.t_s;
  }
  EXPECT_EQ(out.abort_reason, dc::AbortReason::wheel_speed_fault);
  EXPECT_NEAR(t_abort, 0.5 + c.plausibility_time_s, 1.5 * kTs);
  EXPECT_FALSE(out.controlling);
}

TEST(SupervisorPlausibility, StuckWheelSensorAborts) {
  dc::Supervisor s(dc::SupervisorConfig{}, kR);
  double stuck = 0.0;
  const auto out = run(s, 5.0, 1.0, [&](dc::SupervisorInput& in) {
    if (stuck == 0.0) stuck = in.wheel_speed_radps[1];
    in.wheel_speed_radps[1] = stuck;
  });
  EXPECT_EQ(out.phase, dc::Phase::aborted);
  EXPECT_EQ(out.abort_reason, dc::AbortReason::wheel_speed_fault);
}

TEST(SupervisorPlausibility, UnchangedReadingsOfASteadyTruckAreNotStuck) {
  // A noiseless, quantized sensor at constant speed repeats itself; with the other wheels
  // steady too, that is not a fault.
  dc::Supervisor s(dc::SupervisorConfig{}, kR);
  dc::SupervisorOutput out;
  for (int k = 0; k < 300; ++k) {
    dc::SupervisorInput in = healthy(0.0, 6.0, 1.0, 0.0, 0.0);
    in.wheel_speed_radps = {14.5, 14.5, 13.5, 13.5};
    in.t_s = k * kTs;
    s.step(in, out);
  }
  EXPECT_EQ(out.phase, dc::Phase::inactive);
}

TEST(SupervisorPlausibility, PositiveSpeedBiasAbortsWithSpeedFault) {
  dc::Supervisor s(dc::SupervisorConfig{}, kR);
  const auto out = run(s, 5.0, 1.0, [](dc::SupervisorInput& in) { in.speed_mps += 4.0; });
  EXPECT_EQ(out.abort_reason, dc::AbortReason::speed_fault);
}

TEST(SupervisorPlausibility, SilentLockSwitchAbortsAfterTheTimeout) {
  dc::SupervisorConfig c;
  dc::Supervisor s(c, kR);
  dc::SupervisorOutput out;
  // The IA difference sits inside the window and the request is held, but the switch never
  // reports: the clutch engaged (difference -> 0) or the switch is broken either way.
  double t = 0.0;
  for (int k = 0; k < 1000 && out.phase != dc::Phase::aborted; ++k) {
    t = k * kTs;
    const double d_ia = k == 0 ? 5.0 : (t < 0.5 ? 0.8 : 0.0);
    s.step(healthy(t, 6.0, d_ia, 0.0, 0.0), out);
  }
  EXPECT_EQ(out.abort_reason, dc::AbortReason::lock_switch_fault);
  EXPECT_NEAR(t, 0.5 + c.lock_switch_timeout_s, 2 * kTs);
  EXPECT_FALSE(out.lock_request[0]);  // withdrawn: the switch says open
}

// The soak's MPC false positive: a request that only flickers (the estimated difference
// crossing the window's lower edge for a few ticks at a time) can never have engaged the
// dog clutch (it needs the request held for lock_engage_time_s), so an open differential
// whose wheels then roll together (difference below ω_lb) is no lock-switch fault; the
// synchronization runs on to its timeout instead.
TEST(SupervisorPlausibility, WheelsRollingTogetherAfterAFlickeringRequestAreNoLockSwitchFault) {
  dc::SupervisorConfig c;
  c.timeout_s = 8.0;
  dc::Supervisor s(c, kR);
  dc::SupervisorOutput out;
  int requested_ticks = 0;
  double t = 0.0;
  for (int k = 0; k < 1000 && out.phase != dc::Phase::aborted; ++k) {
    t = k * kTs;
    // In the window for 5 ticks (0.05 s < 0.2 s) every 0.5 s, below ω_lb otherwise.
    const double d_ia = k == 0 ? 5.0 : (k % 50 < 5 ? 0.5 : 0.05);
    s.step(healthy(t, 6.0, d_ia, 0.0, 0.0), out);
    requested_ticks += out.lock_request[0] ? 1 : 0;
  }
  EXPECT_GT(requested_ticks, 50);  // the request was set, again and again
  EXPECT_EQ(out.abort_reason, dc::AbortReason::timeout);
  EXPECT_NEAR(t, c.timeout_s, 2 * kTs);
}

// A request held long enough to engage (0.3 s > lock_engage_time_s), after which the
// difference falls below ω_lb but later comes back into the window: the lock cannot have
// engaged (a locked differential holds its difference at 0), so again no lock-switch fault.
TEST(SupervisorPlausibility, DifferenceBackInTheWindowRefutesASilentLock) {
  dc::SupervisorConfig c;
  c.timeout_s = 8.0;
  dc::Supervisor s(c, kR);
  dc::SupervisorOutput out;
  double t = 0.0;
  for (int k = 0; k < 1000 && out.phase != dc::Phase::aborted; ++k) {
    t = k * kTs;
    double d_ia = 0.05;  // rolling together
    if (k == 0) d_ia = 5.0;
    if (k >= 10 && k < 40) d_ia = 0.6;    // held 0.3 s
    if (k >= 100 && k < 105) d_ia = 0.3;  // back in the window briefly
    s.step(healthy(t, 6.0, d_ia, 0.0, 0.0), out);
  }
  EXPECT_EQ(out.abort_reason, dc::AbortReason::timeout);
}

TEST(SupervisorPlausibility, NewKeysAreReadValidatedAndWritten) {
  const difflock::ConfigDocument doc = difflock::parse_config_string(
      "[supervisor]\nlock_switch_timeout_s = 3.0\nplausibility_time_s = 0.1\n", "<test>");
  const difflock::ConfigTable root(doc);
  const dc::SupervisorConfig c = dc::read_supervisor(root.table("supervisor"));
  EXPECT_EQ(c.lock_switch_timeout_s, 3.0);
  EXPECT_EQ(c.plausibility_time_s, 0.1);
  toml::table t;
  dc::write_supervisor(c, t);
  EXPECT_EQ(t["lock_switch_timeout_s"].value<double>(), 3.0);
  EXPECT_EQ(t["wheel_stuck_time_s"].value<double>(), c.wheel_stuck_time_s);
  const difflock::ConfigDocument bad =
      difflock::parse_config_string("[supervisor]\nlock_switch_timeout_s = -1.0\n", "<test>");
  EXPECT_THROW(dc::read_supervisor(difflock::ConfigTable(bad).table("supervisor")),
               difflock::InputError);
}

// Property test: random configurations and random (often hostile) input sequences.
TEST(SupervisorProperty, NeverRequestsALockOutsideTheWindowAndAbortsSafely) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int aborted_runs = 0, done_runs = 0, requests = 0;
  for (int run_i = 0; run_i < 3000; ++run_i) {
    dc::SupervisorConfig c;
    c.omega_lb_radps = 0.05 + 0.5 * u(rng);
    c.omega_ub_radps = c.omega_lb_radps + 0.1 + 2.0 * u(rng);
    c.omega_ref_radps =
        c.omega_lb_radps + (c.omega_ub_radps - c.omega_lb_radps) * (0.1 + 0.8 * u(rng));
    c.omega_controller_radps = c.omega_ub_radps + 0.1 + 4.0 * u(rng);
    c.timeout_s = 0.5 + 5.0 * u(rng);
    c.policy = u(rng) < 0.5 ? dc::RefSidePolicy::keep_sign : dc::RefSidePolicy::yaw_cancel;
    c.lock_switch_timeout_s = 0.1 + 2.0 * u(rng);
    dc::Supervisor s(c, 0.3 + 0.4 * u(rng));
    dc::SupervisorOutput out;
    std::array<bool, 3> engaged{};
    bool was_aborted = false;
    const int ticks = 50 + static_cast<int>(400 * u(rng));
    const double scale = 0.5 + 8.0 * u(rng);  // typical difference magnitude of this run
    for (int k = 0; k < ticks; ++k) {
      dc::SupervisorInput in;
      in.t_s = k * kTs;
      const double v = 10.0 * u(rng);
      for (auto& w : in.wheel_speed_radps)
        w = v / 0.5 + scale * (u(rng) - 0.5);
      if (u(rng) < 0.002) in.wheel_speed_radps[static_cast<std::size_t>(rng() % 4)] = NAN;
      in.speed_mps = v;
      in.est_omega << v / 0.5, scale * (u(rng) - 0.5), scale * (u(rng) - 0.5),
          scale * (u(rng) - 0.5);
      if (u(rng) < 0.002) in.est_omega(1 + static_cast<int>(rng() % 3)) = INFINITY;
      in.est_speed_mps = v;
      in.est_accel_mps2 = u(rng) - 0.5;
      in.driver_engine_request_Nm = 3000.0 * u(rng);
      // A lock engages (sometimes) while requested; never unlocks.
      for (int d = 0; d < 3; ++d) {
        const auto i = static_cast<std::size_t>(d);
        if (out.lock_request[i] && u(rng) < 0.05) engaged[i] = true;
      }
      in.lock_engaged = engaged;
      s.step(in, out);

      const bool controlling = out.phase == dc::Phase::sync_ia || out.phase == dc::Phase::sync_iw;
      ASSERT_EQ(out.controlling, controlling);
      for (int d = 0; d < 3; ++d) {
        const auto i = static_cast<std::size_t>(d);
        if (!out.lock_request[i] || in.lock_engaged[i]) continue;
        ++requests;
        ASSERT_TRUE(controlling) << "lock requested while " << static_cast<int>(out.phase);
        const double diff = std::abs(in.est_omega(d + 1));
        ASSERT_GT(diff, c.omega_lb_radps) << "run " << run_i << " tick " << k;
        ASSERT_LT(diff, c.omega_ub_radps) << "run " << run_i << " tick " << k;
        if (out.phase == dc::Phase::sync_ia) {
          ASSERT_EQ(d, 0) << "IW requested during sync_ia";
        }
      }
      if (was_aborted) {
        ASSERT_EQ(out.phase, dc::Phase::aborted) << "abort not latched";
      }
      if (out.phase == dc::Phase::aborted) {
        ASSERT_NE(out.abort_reason, dc::AbortReason::none);
        ASSERT_EQ(out.t_active_s, 0.0);
        ASSERT_TRUE(out.ref.isZero());
      }
      was_aborted = out.phase == dc::Phase::aborted;
    }
    aborted_runs += was_aborted ? 1 : 0;
    done_runs += out.phase == dc::Phase::done ? 1 : 0;
  }
  // The generator must reach every branch, or the property says little.
  EXPECT_GT(aborted_runs, 100);
  EXPECT_GT(done_runs, 10);
  EXPECT_GT(requests, 1000);
}
