// Driver supervision (issue 16 item 3), at the supervisor: the three options of
// SupervisorConfig, each off by default (the thesis), each with its invariant:
//  - spin_gone_time_s: a synchronization whose spin-out has gone (measured differences
//    below the activation threshold, the brakes not holding the spun side back, the wheels
//    turning together below the window on the clutch's time scale) is released after that
//    time plus the averaging's settling (the phase back to inactive, reason spin_gone),
//    requesting no lock it had not got, and re-arms: the next spin-out activates again;
//    one whose brakes still hold a spinning wheel back never is, nor one whose difference
//    keeps coming into the window (loose gravel: the clutch can still lock it);
//  - window_entry_faults: the silent-lock-switch check ends in not_synchronized, never
//    lock_switch_fault, when the measured difference never held the window (an estimate
//    inside it while the wheels are not); with the measured difference inside the window
//    long enough for the clutch, a silent switch is still a lock_switch_fault;
//  - the latched driver speed (driver_speed_bound_mps; the engine limit itself is
//    checked in closed loop, tests/sim/test_driver_supervision.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "difflock/control/supervisor.hpp"
#include "difflock/control/tuning.hpp"

namespace dc = difflock::control;

namespace {

constexpr double kR = 0.5;
constexpr double kTs = 0.01;

/// Wheel speeds with the given measured differences [ia, iw_front, iw_rear] on a truck at
/// v; the estimate sees `est` (the same unless given).
dc::SupervisorInput input(double t, double v, std::array<double, 3> meas,
                          std::array<double, 3> est) {
  dc::SupervisorInput in;
  in.t_s = t;
  const double avg = 1.1 * v / kR;
  const auto [a, f, r] = meas;
  in.wheel_speed_radps = {avg + a / 2 + f / 2, avg + a / 2 - f / 2, avg - a / 2 + r / 2,
                          avg - a / 2 - r / 2};
  for (int i = 0; i < 4; ++i)  // sensor noise: no two readings bitwise equal
    in.wheel_speed_radps[static_cast<std::size_t>(i)] += 1e-3 * std::sin(37.0 * t + i);
  in.speed_mps = v;
  in.est_omega << avg, est[0], est[1], est[2];
  in.est_speed_mps = v;
  in.driver_engine_request_Nm = 1000.0;
  return in;
}

dc::SupervisorInput input(double t, double v, std::array<double, 3> d) {
  return input(t, v, d, d);
}

struct Ending {
  dc::SupervisorOutput out;
  double t_s = 0.0;
  double t_active_s = 0.0;
};

/// Activates on a 5 rad/s front-wheel spin (iw_front +, so wheel 1 is ahead), then from
/// t = 0.5 s the spin is gone: every difference `after` rad/s (a function of time) with
/// `brakes` commanded. Stops at the first release (or abort) after the activation.
template <class After>
Ending release_case(const dc::SupervisorConfig& c, std::array<double, 4> brakes, double seconds,
                    After after) {
  dc::Supervisor s(c, kR);
  Ending e;
  double t_activation = 0.0;
  for (int k = 0; k * kTs <= seconds; ++k) {
    const double t = k * kTs;
    const bool spinning = t < 0.5;
    const double d = after(t);
    auto in = input(t, 5.0, spinning ? std::array{2.5, 5.0, 0.1} : std::array{d, d, d});
    if (!spinning) in.brake_command_Nm = brakes;
    const dc::Phase before = s.phase();
    s.step(in, e.out);
    if (before == dc::Phase::inactive && e.out.phase != dc::Phase::inactive) t_activation = t;
    e.t_s = t;
    e.t_active_s = t - t_activation;
    if (before != dc::Phase::inactive && !e.out.controlling) break;
  }
  return e;
}

/// The wheels turn together after the patch: 0.05 rad/s apart (the controller's brakes
/// cannot open the difference on dry road).
Ending release_case(const dc::SupervisorConfig& c, std::array<double, 4> brakes, double seconds) {
  return release_case(c, brakes, seconds, [](double) { return 0.05; });
}

}  // namespace

TEST(DriverSupervision, OffByDefault) {
  const dc::SupervisorConfig c;
  EXPECT_EQ(c.spin_gone_time_s, 0.0);
  EXPECT_EQ(c.driver_speed_bound_mps, 0.0);
  EXPECT_FALSE(c.window_entry_faults);
}

TEST(DriverSupervision, ReleasesWithoutForcingOnceTheSpinIsGoneForTheStatedTime) {
  dc::SupervisorConfig c;
  c.spin_gone_time_s = 1.0;
  c.lock_switch_timeout_s = 10.0;  // the silent switches must not end it first
  // Brakes on the wheels that were behind (2 and the rear axle): the controller trying to
  // create the difference, not holding a spin back.
  const Ending e = release_case(c, {0.0, 800.0, 400.0, 400.0}, 5.0);
  ASSERT_EQ(e.out.phase, dc::Phase::inactive);  // released and re-armed, not latched
  EXPECT_EQ(e.out.abort_reason, dc::AbortReason::spin_gone);
  // Gone from t = 0.5 s on, the averaged front difference (time constant
  // lock_engage_time_s, from 5 rad/s at the activation) below ω_lb after
  // τ ln((5 − 0.05)/(0.2 − 0.05)); released 1 s after that (one tick of slack each).
  const double settle = c.lock_engage_time_s * std::log((5.0 - 0.05) / (c.omega_lb_radps - 0.05));
  EXPECT_GT(e.t_s, 1.5);
  EXPECT_NEAR(e.t_s, 0.5 + settle + 1.0, 3 * kTs);
  EXPECT_FALSE(e.out.controlling);
  for (bool r : e.out.lock_request)
    EXPECT_FALSE(r);  // no lock had engaged: none stays requested
  // Without brakes at all the spin is as gone.
  EXPECT_EQ(release_case(c, {0.0, 0.0, 0.0, 0.0}, 5.0).out.abort_reason,
            dc::AbortReason::spin_gone);
}

TEST(DriverSupervision, AReleaseReArmsForTheNextSpinOut) {
  dc::SupervisorConfig c;
  c.spin_gone_time_s = 1.0;
  c.lock_switch_timeout_s = 10.0;
  dc::Supervisor s(c, kR);
  dc::SupervisorOutput out;
  double t_release = -1.0, t_again = -1.0;
  for (int k = 0; k * kTs <= 6.0; ++k) {
    const double t = k * kTs;
    // A spin-out, the wheels together from 0.5 s, a second spin-out from 4 s on.
    const double f = t < 0.5 ? 5.0 : (t < 4.0 ? 0.05 : 4.0);
    s.step(input(t, 5.0, {0.05, f, 0.05}), out);
    if (t_release < 0.0 && t > 0.5 && out.phase == dc::Phase::inactive) {
      t_release = t;
      EXPECT_EQ(out.abort_reason, dc::AbortReason::spin_gone);
    }
    if (t_release > 0.0 && t_again < 0.0 && out.controlling) {
      t_again = t;
      EXPECT_EQ(out.abort_reason, dc::AbortReason::none);  // a new synchronization
      EXPECT_NEAR(out.t_active_s, 0.0, 1e-12);             // timed from its own start
    }
  }
  ASSERT_GT(t_release, 1.5);
  EXPECT_LT(t_release, 4.0);
  EXPECT_NEAR(t_again, 4.0, kTs + 1e-9);
}

TEST(DriverSupervision, KeepsSynchronizingWhileTheBrakesHoldASpinBack) {
  dc::SupervisorConfig c;
  c.spin_gone_time_s = 1.0;
  c.lock_switch_timeout_s = 10.0;
  c.timeout_s = 4.0;
  // Brake on wheel 1, the one that spun: the difference stays small because the
  // controller holds it back, so the spin-out is still there.
  const Ending e = release_case(c, {900.0, 0.0, 0.0, 0.0}, 6.0);
  EXPECT_EQ(e.out.abort_reason, dc::AbortReason::timeout);
  // And the option off: the thesis's supervisor forces on to its timeout.
  dc::SupervisorConfig off = c;
  off.spin_gone_time_s = 0.0;
  EXPECT_EQ(release_case(off, {0.0, 800.0, 400.0, 400.0}, 6.0).out.abort_reason,
            dc::AbortReason::timeout);
}

TEST(DriverSupervision, KeepsSynchronizingADifferenceThatKeepsComingIntoTheWindow) {
  dc::SupervisorConfig c;
  c.spin_gone_time_s = 1.0;
  c.lock_switch_timeout_s = 10.0;
  c.timeout_s = 4.0;
  // Loose gravel: the brakes on the wheels behind hold every difference around the
  // reference, but the road shakes it by ±1 rad/s at 5 Hz, so the clutch has not yet seen
  // the window for its engagement time. The lock can still engage: no release.
  const auto gravel = [](double t) { return 0.85 + std::sin(2.0 * 3.141592653589793 * 5.0 * t); };
  const Ending e = release_case(c, {0.0, 800.0, 400.0, 400.0}, 6.0, gravel);
  EXPECT_EQ(e.out.phase, dc::Phase::aborted);
  EXPECT_EQ(e.out.abort_reason, dc::AbortReason::timeout);
  // Held steadily inside the window it is the same: a difference the clutch can lock.
  const Ending steady =
      release_case(c, {0.0, 800.0, 400.0, 400.0}, 6.0, [](double) { return 0.85; });
  EXPECT_EQ(steady.out.abort_reason, dc::AbortReason::timeout);
}

TEST(DriverSupervision, LatchesTheSpeedAtActivation) {
  dc::Supervisor s(dc::SupervisorConfig{}, kR);
  dc::SupervisorOutput out;
  s.step(input(0.0, 4.0, {0.0, 0.0, 0.0}), out);
  EXPECT_EQ(out.driver_speed_mps, 0.0);
  s.step(input(kTs, 4.5, {0.0, 5.0, 0.0}), out);  // activation
  ASSERT_TRUE(out.controlling);
  EXPECT_EQ(out.driver_speed_mps, 4.5);
  s.step(input(2 * kTs, 6.0, {0.0, 5.0, 0.0}), out);
  EXPECT_EQ(out.driver_speed_mps, 4.5);
}

namespace {

/// A lock request held on the estimate (inside the window) while the measured difference
/// is `meas_iwf` on the front axle; every switch silent. Returns the ending.
dc::SupervisorOutput silent_switch_case(bool window_entry_faults, double meas_iwf) {
  dc::SupervisorConfig c;
  c.window_entry_faults = window_entry_faults;
  c.timeout_s = 10.0;
  dc::Supervisor s(c, kR);
  dc::SupervisorOutput out;
  for (int k = 0; k < 1000 && out.phase != dc::Phase::aborted; ++k) {
    const double t = k * kTs;
    // IA locked from the start: synchronizing the IW pair, both alike.
    auto in = k == 0 ? input(t, 5.0, {0.0, 5.0, 5.0})
                     : input(t, 5.0, {0.0, meas_iwf, meas_iwf}, {0.0, 0.85, 0.85});
    in.lock_engaged[0] = true;
    s.step(in, out);
  }
  return out;
}

}  // namespace

TEST(DriverSupervision, NoLockSwitchFaultWithoutWindowEntry) {
  // The estimate sits in the window; the wheels (measured) are 3 rad/s apart: the clutch
  // cannot engage, so its silent switch proves nothing.
  const auto off = silent_switch_case(false, 3.0);
  EXPECT_EQ(off.abort_reason, dc::AbortReason::lock_switch_fault);  // the thesis-era check
  const auto on = silent_switch_case(true, 3.0);
  EXPECT_EQ(on.abort_reason, dc::AbortReason::not_synchronized);
  EXPECT_FALSE(on.controlling);
  EXPECT_FALSE(on.lock_request[1]);
}

TEST(DriverSupervision, ADifferenceThatNeverEntersTheWindowEndsNotSynchronized) {
  // Neither the estimate nor the wheels ever reach the window (a standing error above it):
  // no lock request at all, so the thesis's supervisor waits for its timeout.
  for (bool on : {false, true}) {
    dc::SupervisorConfig c;
    c.window_entry_faults = on;
    c.timeout_s = 10.0;
    dc::Supervisor s(c, kR);
    dc::SupervisorOutput out;
    double t = 0.0;
    for (int k = 0; k < 2000 && out.phase != dc::Phase::aborted; ++k) {
      t = k * kTs;
      auto in = input(t, 5.0, {0.0, k == 0 ? 5.0 : 1.8, 1.8});
      in.lock_engaged[0] = true;
      s.step(in, out);
    }
    EXPECT_EQ(out.abort_reason, on ? dc::AbortReason::not_synchronized : dc::AbortReason::timeout);
    EXPECT_NEAR(t, on ? c.lock_switch_timeout_s : c.timeout_s, 2 * kTs);
  }
}

TEST(DriverSupervision, SilentSwitchAfterWindowEntryIsStillAFault) {
  // Measured difference inside the window all along: the clutch had every chance.
  EXPECT_EQ(silent_switch_case(true, 0.85).abort_reason, dc::AbortReason::lock_switch_fault);
}

TEST(DriverSupervision, KeysAreReadValidatedAndWritten) {
  const difflock::ConfigDocument doc = difflock::parse_config_string(
      "[supervisor]\nspin_gone_time_s = 1.5\ndriver_speed_bound_mps = 0.5\n"
      "window_entry_faults = true\n",
      "<test>");
  const difflock::ConfigTable root(doc);
  const dc::SupervisorConfig c = dc::read_supervisor(root.table("supervisor"));
  EXPECT_EQ(c.spin_gone_time_s, 1.5);
  EXPECT_EQ(c.driver_speed_bound_mps, 0.5);
  EXPECT_TRUE(c.window_entry_faults);
  const difflock::ConfigDocument bad =
      difflock::parse_config_string("[supervisor]\ndriver_speed_bound_mps = -1.0\n", "<test>");
  EXPECT_THROW(dc::read_supervisor(difflock::ConfigTable(bad).table("supervisor")),
               difflock::InputError);
}

// The speed governor (driver_speed_cap_Nm) against its closed form, and its property on
// the model it is designed for: a truck rolling at constant slip (v̇ = k_e T_e + k_b ΣT_b
// + k_g sin α) whose engine follows the request through a dead time then a first-order
// lag, the request the upper limit (the controller asking for everything). From rest at
// the driver's speed, for masses 20..30 t and grades 0..10 % (the campaign's), the speed
// never exceeds v_d + b, with an estimator that knows the acceleration exactly and with one
// that reads 0 (the rolling model alone must then hold it).
TEST(SpeedGovernor, ClosedFormAndHoldsTheBoundOnTheRollingModel) {
  constexpr double kDead_s = 0.02, kLag_s = 0.12, kBound_mps = 0.5;
  dc::SpeedGovernor g;
  g.lead_s = kDead_s + kLag_s + kTs;
  g.time_constant_s = 4.0 * g.lead_s;
  // Closed form at one point (k_e, k_b, k_g of a 26 t truck: 1.71 / (463 + m r²)).
  g.accel_per_engine_Nm = 2.46e-4;
  g.accel_per_brake_Nm = -g.accel_per_engine_Nm / 3.42;
  g.accel_per_sin_grade = -9.6;
  const double a_roll = 2.46e-4 * 5000.0 - 2.46e-4 / 3.42 * 2000.0 - 9.6 * std::sin(0.05);
  const double a = std::max(0.3, a_roll);
  const double expect =
      5000.0 - a / 2.46e-4 + (0.5 - (0.1 + a * g.lead_s)) / (2.46e-4 * g.time_constant_s);
  EXPECT_NEAR(dc::driver_speed_cap_Nm(g, 0.5, 0.1, 0.3, 5000.0, 2000.0, 0.05), expect, 1e-9);
  EXPECT_EQ(dc::driver_speed_cap_Nm(g, 0.5, NAN, 0.3, 5000.0, 0.0, 0.0), 0.0);
  EXPECT_EQ(dc::driver_speed_cap_Nm(g, 0.5, 5.0, 0.0, 0.0, 0.0, 0.0), 0.0);  // never < 0

  constexpr double kH = 0.0025;  // plant step
  const int per_tick = static_cast<int>(std::lround(kTs / kH));
  const int dead_steps = static_cast<int>(std::lround(kDead_s / kH));
  for (const double mass : {20000.0, 26000.0, 30000.0}) {
    for (const double grade : {0.0, 0.05, 0.10}) {
      for (const bool estimator_knows : {true, false}) {
        const double den = 463.0 + mass * kR * kR;
        g.accel_per_engine_Nm = 3.42 * kR / den;
        g.accel_per_brake_Nm = -kR / den;
        g.accel_per_sin_grade = -mass * 9.81 * kR * kR / den;
        const double sin_a = std::sin(std::atan(grade));
        const double t_hold = -g.accel_per_sin_grade * sin_a / g.accel_per_engine_Nm;
        std::vector<double> line(static_cast<std::size_t>(dead_steps) + 1, t_hold);
        double v = 0.0, te = t_hold, request = t_hold, worst = -1.0;  // v relative to v_d
        for (int k = 0; k < 4000; ++k) {
          const double accel = g.accel_per_engine_Nm * te + g.accel_per_sin_grade * sin_a;
          if (k % per_tick == 0) {
            request = std::min(
                40000.0, dc::driver_speed_cap_Nm(g, kBound_mps, v, estimator_knows ? accel : 0.0,
                                                 te, 0.0, std::atan(grade)));
          }
          line.insert(line.begin(), request);
          const double delayed = line.back();
          line.pop_back();
          te += (1.0 - std::exp(-kH / kLag_s)) * (delayed - te);
          v += kH * (g.accel_per_engine_Nm * te + g.accel_per_sin_grade * sin_a);
          worst = std::max(worst, v);
        }
        EXPECT_LE(worst, kBound_mps) << mass << " kg, grade " << grade;
        EXPECT_GT(worst, 0.9 * kBound_mps) << "the governor lets the truck use its bound";
      }
    }
  }
}
