// Supervisor: activation, sequence, window requests, references/policies, abort reasons.
#include <gtest/gtest.h>

#include <cmath>

#include "difflock/control/supervisor.hpp"

using namespace difflock::control;

namespace {

constexpr double kR = 0.5;

// Input with wheel speeds from transformed differences and the estimate equal to them.
SupervisorInput make_in(double t, double v, double d_ia, double d_f, double d_r) {
  SupervisorInput in;
  in.t_s = t;
  const double avg = v / kR;
  in.wheel_speed_radps = {avg + d_ia / 2 + d_f / 2, avg + d_ia / 2 - d_f / 2,
                          avg - d_ia / 2 + d_r / 2, avg - d_ia / 2 - d_r / 2};
  in.speed_mps = v;
  in.est_omega << avg, d_ia, d_f, d_r;
  in.est_speed_mps = v;
  in.est_accel_mps2 = -0.3;
  in.driver_engine_request_Nm = 1000.0 + t;  // changes every tick
  return in;
}

}  // namespace

TEST(Supervisor, FullSequenceKeepSign) {
  Supervisor s(SupervisorConfig{}, kR);
  SupervisorOutput out;
  s.step(make_in(0.00, 10.0, 0.5, -2.9, 1.0), out);
  EXPECT_EQ(out.phase, Phase::inactive);
  EXPECT_FALSE(out.controlling);
  s.step(make_in(0.01, 10.0, 0.5, -3.1, 1.0), out);  // |iw_front| > 3 activates
  ASSERT_EQ(out.phase, Phase::sync_ia);
  EXPECT_TRUE(out.controlling);
  EXPECT_DOUBLE_EQ(out.driver_hold_Nm, 1000.0);  // request of the tick before activation
  EXPECT_NEAR(out.ref(0), 1.2 * 10.0 / kR, 1e-12);
  EXPECT_NEAR(out.ref_avg_rate, 1.2 * -0.3 / kR, 1e-12);
  EXPECT_DOUBLE_EQ(out.ref(1), 0.85);   // ia was +0.5
  EXPECT_DOUBLE_EQ(out.ref(2), -0.85);  // iw_front was negative: keeps its sign
  EXPECT_DOUBLE_EQ(out.ref(3), 0.85);
  EXPECT_TRUE(out.lock_request[0]);  // ia = 0.5 is already inside the window
  s.step(make_in(0.02, 10.0, 1.7, -3.0, 1.0), out);
  EXPECT_FALSE(out.lock_request[0]);  // above ω_ub
  s.step(make_in(0.03, 10.0, 0.1, -3.0, 1.0), out);
  EXPECT_FALSE(out.lock_request[0]);  // below ω_lb (tooth-on-tooth)
  s.step(make_in(0.04, 10.0, -0.9, -3.0, 1.0), out);
  EXPECT_TRUE(out.lock_request[0]);   // |Δ| inside, either side
  EXPECT_FALSE(out.lock_request[1]);  // IW never requested during sync_ia
  EXPECT_FALSE(out.lock_request[2]);
  SupervisorInput in = make_in(0.05, 10.0, 0.0, -1.0, 5.0);
  in.lock_engaged = {true, false, false};
  s.step(in, out);
  ASSERT_EQ(out.phase, Phase::sync_iw);
  EXPECT_TRUE(out.lock_request[0]);
  EXPECT_TRUE(out.lock_request[1]);   // 1.0 inside
  EXPECT_FALSE(out.lock_request[2]);  // 5.0 outside
  EXPECT_DOUBLE_EQ(out.ref(1), 0.0);
  in = make_in(0.06, 10.0, 0.0, 0.0, 0.6);
  in.lock_engaged = {true, true, false};
  s.step(in, out);
  EXPECT_EQ(out.phase, Phase::sync_iw);
  EXPECT_DOUBLE_EQ(out.ref(2), 0.0);  // engaged IW: reference 0
  EXPECT_TRUE(out.lock_request[1]);
  EXPECT_TRUE(out.lock_request[2]);
  in.lock_engaged = {true, true, true};
  in.t_s = 0.07;
  s.step(in, out);
  EXPECT_EQ(out.phase, Phase::done);
  EXPECT_FALSE(out.controlling);
  EXPECT_TRUE(out.lock_request[0] && out.lock_request[1] && out.lock_request[2]);
  // Latched.
  s.step(make_in(0.08, 10.0, 0.0, 9.0, 9.0), out);
  EXPECT_EQ(out.phase, Phase::done);
}

TEST(Supervisor, YawCancelGivesOppositeIwSigns) {
  SupervisorConfig c;
  c.policy = RefSidePolicy::yaw_cancel;
  Supervisor s(c, kR);
  SupervisorOutput out;
  s.step(make_in(0.0, 8.0, 4.0, 2.0, 0.5), out);
  ASSERT_EQ(out.phase, Phase::sync_ia);
  EXPECT_DOUBLE_EQ(out.ref(2), 0.85);   // larger IW keeps its sign
  EXPECT_DOUBLE_EQ(out.ref(3), -0.85);  // the other takes the opposite one
  Supervisor s2(c, kR);
  s2.step(make_in(0.0, 8.0, 4.0, 0.3, -2.0), out);
  EXPECT_DOUBLE_EQ(out.ref(3), -0.85);
  EXPECT_DOUBLE_EQ(out.ref(2), 0.85);
}

TEST(Supervisor, ActivatesOnIaDifferenceAndSkipsToIwWhenIaLocked) {
  Supervisor s(SupervisorConfig{}, kR);
  SupervisorOutput out;
  s.step(make_in(0.0, 8.0, -3.5, 0.0, 0.0), out);
  EXPECT_EQ(out.phase, Phase::sync_ia);
  EXPECT_DOUBLE_EQ(out.ref(1), -0.85);
  Supervisor s2(SupervisorConfig{}, kR);
  SupervisorInput in = make_in(0.0, 8.0, 0.0, 0.0, 4.0);
  in.lock_engaged = {true, false, false};
  s2.step(in, out);
  EXPECT_EQ(out.phase, Phase::sync_iw);
  // A locked differential's difference does not activate.
  Supervisor s3(SupervisorConfig{}, kR);
  in = make_in(0.0, 8.0, 0.0, 4.0, 0.0);
  in.lock_engaged = {false, true, false};
  s3.step(in, out);
  EXPECT_EQ(out.phase, Phase::inactive);
}

TEST(Supervisor, TimeoutAborts) {
  SupervisorConfig c;
  c.timeout_s = 2.0;
  Supervisor s(c, kR);
  SupervisorOutput out;
  s.step(make_in(1.0, 8.0, 5.0, 0.0, 0.0), out);
  ASSERT_EQ(out.phase, Phase::sync_ia);
  s.step(make_in(3.0, 8.0, 5.0, 0.0, 0.0), out);
  EXPECT_EQ(out.phase, Phase::sync_ia);
  EXPECT_NEAR(out.t_active_s, 2.0, 1e-12);
  s.step(make_in(3.01, 8.0, 1.0, 0.0, 0.0), out);
  EXPECT_EQ(out.phase, Phase::aborted);
  EXPECT_EQ(out.abort_reason, AbortReason::timeout);
  EXPECT_FALSE(out.controlling);
  EXPECT_FALSE(out.lock_request[0]);  // pending request withdrawn
  s.step(make_in(3.02, 8.0, 1.0, 0.0, 0.0), out);
  EXPECT_EQ(out.phase, Phase::aborted);  // latched
  s.reset();
  s.step(make_in(4.0, 8.0, 0.0, 0.0, 0.0), out);
  EXPECT_EQ(out.phase, Phase::inactive);
}

TEST(Supervisor, SensorFaultsAbortWithReason) {
  const double nan = std::nan("");
  struct Case {
    int wheel;  // -1: speed signal
    double value;
    AbortReason reason;
  };
  for (const Case& k :
       {Case{2, nan, AbortReason::wheel_speed_fault},
        Case{0, INFINITY, AbortReason::wheel_speed_fault},
        Case{3, 400.0, AbortReason::wheel_speed_fault}, Case{-1, nan, AbortReason::speed_fault},
        Case{-1, 90.0, AbortReason::speed_fault}}) {
    Supervisor s(SupervisorConfig{}, kR);
    SupervisorOutput out;
    s.step(make_in(0.0, 8.0, 5.0, 0.0, 0.0), out);
    ASSERT_TRUE(out.controlling);
    SupervisorInput in = make_in(0.01, 8.0, 1.0, 0.0, 0.0);
    in.lock_engaged = {true, false, false};
    if (k.wheel >= 0) {
      in.wheel_speed_radps[static_cast<std::size_t>(k.wheel)] = k.value;
    } else {
      in.speed_mps = k.value;
    }
    s.step(in, out);
    EXPECT_EQ(out.phase, Phase::aborted);
    EXPECT_EQ(out.abort_reason, k.reason);
    EXPECT_FALSE(out.controlling);
    EXPECT_TRUE(out.lock_request[0]);  // the engaged IA stays requested
    EXPECT_FALSE(out.lock_request[1]);
  }
}

TEST(Supervisor, ControllerFaultAbort) {
  Supervisor s(SupervisorConfig{}, kR);
  SupervisorOutput out;
  const SupervisorInput in = make_in(0.0, 8.0, 5.0, 0.0, 0.0);
  s.step(in, out);
  s.abort(AbortReason::controller_fault, in, out);
  EXPECT_EQ(out.phase, Phase::aborted);
  EXPECT_EQ(out.abort_reason, AbortReason::controller_fault);
}
