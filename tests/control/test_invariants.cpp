// Property tests of the run-time invariants (issue 7 item 3), over thousands of random
// cases with fixed seeds:
//  - each controller (LQR, MPC, SMC) with random tunings, on random estimates, references
//    and limits in both IA configurations, as a sequence of ticks (warm starts,
//    integrators): every request finite and inside [u_min, u_max];
//  - the ECU (estimator + supervisor + controller) for every controller and engine mode on
//    random spin-outs with noisy, jumping and occasionally faulty signals: brakes in
//    [0, capacity] and 0 unless synchronizing, the engine request finite, ≥ 0 and inside
//    the engine mode's limits recomputed here from the inputs;
//  - the supervisor on random measured and estimated signals: a lock requested for an open
//    differential only while synchronizing with |estimated difference| in (ω_lb, ω_ub).
// Plus the regression of fuzz finding open-nan-brake-tick0 (SMC, driver_hold, tick 0).
// With DIFFLOCK_CHECK_INVARIANTS (scripts/sanitize.sh) the library's own per-tick checks
// run on the same cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "difflock/control/controller.hpp"
#include "difflock/control/ecu.hpp"
#include "difflock/control/supervisor.hpp"
#include "difflock/test/random_inputs.hpp"

using namespace difflock::control;

namespace {

using difflock::test::log_uniform;
using difflock::test::uniform;

ControlConfig random_tuning(std::mt19937_64& rng, ControllerKind kind) {
  ControlConfig c;
  c.controller = kind;
  for (double& q : c.lqr.q)
    q = log_uniform(rng, 1e-2, 1e8);
  for (double& r : c.lqr.r)
    r = log_uniform(rng, 1e-4, 1e2);
  c.lqr.integral_limit_rads = log_uniform(rng, 1e-2, 1e2);
  for (double& q : c.mpc.q)
    q = log_uniform(rng, 1e-2, 1e11);
  for (double& r : c.mpc.r)
    r = log_uniform(rng, 1e-4, 1e2);
  for (double& k : c.smc.k)
    k = uniform(rng, 0.0, 200.0);
  for (double& q : c.smc.q)
    q = log_uniform(rng, 1e-3, 1e5);
  c.smc.phi_radps = log_uniform(rng, 1e-2, 10.0);
  c.smc.effort_eps = log_uniform(rng, 1e-12, 1e-3);
  return c;
}

/// Random limits as the ECU forms them: engine [lo, hi] by a random engine mode (incl.
/// the fixed driver_hold box lo == hi), brakes [0, capacity].
void random_limits(std::mt19937_64& rng, Vec5& lo, Vec5& hi) {
  const double emax = uniform(rng, 0.0, 1e4);
  const double driver = uniform(rng, 0.0, emax);
  switch (std::uniform_int_distribution<int>(0, 3)(rng)) {
    case 0:
      lo(0) = hi(0) = 0.0;
      break;
    case 1:
      lo(0) = hi(0) = driver;
      break;
    case 2:
      lo(0) = 0.0;
      hi(0) = emax;
      break;
    default:
      lo(0) = 0.0;
      hi(0) = driver;
      break;
  }
  const double cap = log_uniform(rng, 1e2, 1e5);
  for (int i = 1; i < kInputs; ++i) {
    lo(i) = 0.0;
    hi(i) = cap;
  }
}

template <int N>
ControlProblem<N> random_problem(std::mt19937_64& rng) {
  ControlProblem<N> p;
  const double v = uniform(rng, 0.0, 25.0);
  for (int i = 0; i < N; ++i) {
    const double scale = i == 0 ? 60.0 : 30.0;
    p.omega(i) = (i == 0 ? v / 0.5 : 0.0) + uniform(rng, -scale, scale);
    p.force(i) = uniform(rng, -1e5, 1e5);
    p.ref(i) = i == 0 ? 1.2 * v / 0.5 : uniform(rng, -1.5, 1.5);
  }
  // Now and then an extreme (but finite) estimate, as a diverging estimator would give.
  if (uniform(rng, 0.0, 1.0) < 0.02) p.omega(N - 1) = uniform(rng, -1e12, 1e12);
  if (uniform(rng, 0.0, 1.0) < 0.02) p.force(0) = uniform(rng, -1e15, 1e15);
  p.ref_avg_rate = uniform(rng, -20.0, 20.0);
  random_limits(rng, p.u_min, p.u_max);
  return p;
}

template <int N>
void expect_within(const ControlProblem<N>& p, const Vec5& u, const StepInfo& info,
                   const char* what, int tuning, int tick) {
  for (int i = 0; i < kInputs; ++i) {
    ASSERT_TRUE(std::isfinite(u(i))) << what << " tuning " << tuning << " tick " << tick;
    ASSERT_GE(u(i), p.u_min(i)) << what << " tuning " << tuning << " tick " << tick << " i " << i;
    ASSERT_LE(u(i), p.u_max(i)) << what << " tuning " << tuning << " tick " << tick << " i " << i;
  }
  ASSERT_NE(info.status, ControllerStatus::idle);
}

constexpr int kTunings = 40;          // per controller
constexpr int kTicksPerTuning = 150;  // -> 3 × 40 × 150 = 18 000 steps

}  // namespace

TEST(ControllerInvariants, RandomStatesReferencesLimitsAndTuningsStayWithinLimits) {
  const difflock::estimation::VehicleParams vehicle;
  const auto open = ecu_model(vehicle, false);
  const auto locked = ecu_model(vehicle, true);
  std::mt19937_64 rng(20261214);
  for (ControllerKind kind : {ControllerKind::lqr, ControllerKind::mpc, ControllerKind::smc}) {
    int qp_failed = 0;
    int steps = 0;
    for (int t = 0; t < kTunings; ++t) {
      const ControlConfig cfg = random_tuning(rng, kind);
      const double Ts = log_uniform(rng, 1e-3, 5e-2);
      const auto ctrl = make_controller(cfg, open, locked, Ts);
      ASSERT_NE(ctrl, nullptr);
      bool ia_locked = false;
      for (int k = 0; k < kTicksPerTuning; ++k) {
        if (uniform(rng, 0.0, 1.0) < 0.05) ia_locked = !ia_locked;  // both configurations
        if (uniform(rng, 0.0, 1.0) < 0.01) ctrl->reset();
        Vec5 u = Vec5::Constant(std::numeric_limits<double>::quiet_NaN());
        StepInfo info;
        if (!ia_locked) {
          const auto p = random_problem<4>(rng);
          info = ctrl->step(p, u);
          expect_within<4>(p, u, info, to_string(kind).data(), t, k);
        } else {
          const auto p = random_problem<3>(rng);
          info = ctrl->step(p, u);
          expect_within<3>(p, u, info, to_string(kind).data(), t, k);
        }
        if (info.status == ControllerStatus::qp_failed) ++qp_failed;
        ++steps;
      }
    }
    // The QPs are strictly convex for every accepted tuning: a failure would be a bug
    // (only the extreme 2 % estimates may overflow into bad_input).
    EXPECT_EQ(qp_failed, 0) << to_string(kind);
    EXPECT_EQ(steps, kTunings * kTicksPerTuning);
  }
}

// ---------------------------------------------------------------------------------------
// ECU: every controller × engine mode on random spin-outs.

namespace {

struct EngineBox {
  double lo, hi;
};

/// The engine limits of ecu.hpp, recomputed from the inputs (the test's own oracle).
EngineBox engine_box(EngineMode mode, LimitReference ref, const EcuInput& in, double hold) {
  const double emax =
      std::isfinite(in.engine_max_torque_Nm) ? std::max(0.0, in.engine_max_torque_Nm) : 0.0;
  const double driver = std::isfinite(in.driver_engine_request_Nm)
                            ? std::clamp(in.driver_engine_request_Nm, 0.0, emax)
                            : 0.0;
  switch (mode) {
    case EngineMode::zero:
      return {0.0, 0.0};
    case EngineMode::driver_hold: {
      const double h = std::isfinite(hold) ? std::clamp(hold, 0.0, emax) : 0.0;
      return {h, h};
    }
    case EngineMode::free:
      return {0.0, emax};
    case EngineMode::limit_only:
      if (ref == LimitReference::held)
        return {0.0, std::isfinite(hold) ? std::clamp(hold, 0.0, emax) : 0.0};
      return {0.0, driver};
  }
  return {0.0, 0.0};
}

}  // namespace

TEST(EcuInvariants, EveryControllerAndEngineModeKeepsRequestsWithinLimits) {
  constexpr int kEpisodes = 12;  // per controller and mode
  constexpr int kTicks = 250;    // -> 3 × 4 × 12 × 250 = 36 000 ticks
  std::mt19937_64 rng(7001);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  long synchronizing = 0;
  for (ControllerKind kind : {ControllerKind::lqr, ControllerKind::mpc, ControllerKind::smc}) {
    for (EngineMode mode :
         {EngineMode::zero, EngineMode::driver_hold, EngineMode::free, EngineMode::limit_only}) {
      EcuDesign d;
      d.config = random_tuning(rng, kind);
      d.config.engine.mode = mode;
      // The thesis's options and difflock's departures (issue 14) both keep the limits.
      const bool thesis = std::uniform_int_distribution<int>(0, 1)(rng) == 1;
      d.config.engine.limit_reference = thesis ? LimitReference::held : LimitReference::live;
      d.config.lqr.feedforward = thesis ? LqrFeedforward::pinv_saturate : LqrFeedforward::allocated;
      d.config.lqr.integral_clamp = !thesis;
      Ecu ecu(d);
      const double cap = d.vehicle.brake_capacity_Nm;
      for (int e = 0; e < kEpisodes; ++e) {
        ecu.reset();
        const double v0 = uniform(rng, 1.0, 20.0);
        const double spin = uniform(rng, 0.0, 15.0);
        const int spin_wheel = std::uniform_int_distribution<int>(0, 3)(rng);
        const double emax = uniform(rng, 0.0, 8000.0);
        double driver = uniform(rng, 0.0, 1.2 * emax);
        double last_driver = driver;
        double hold = driver;
        bool was_syncing = false;
        EcuInput in;
        EcuOutput out;
        std::array<bool, kDifferentials> engaged{};
        for (int k = 0; k < kTicks; ++k) {
          in.t_s = 0.01 * k;
          const double v = v0 + 0.002 * k;
          for (int w = 0; w < 4; ++w) {
            double ws = v / 0.5 + 0.3 * normal(rng) + (w == spin_wheel ? spin : 0.0);
            if (uniform(rng, 0.0, 1.0) < 0.01) ws += 50.0 * normal(rng);  // large innovation
            if (uniform(rng, 0.0, 1.0) < 5e-4) ws = nan;                  // sensor fault
            in.wheel_speed_radps[static_cast<std::size_t>(w)] = ws;
          }
          in.speed_mps = v + 0.05 * normal(rng);
          in.grade_rad = uniform(rng, -0.2, 0.2);
          driver = std::max(0.0, driver + 200.0 * normal(rng));
          in.driver_engine_request_Nm = driver;
          in.engine_max_torque_Nm = emax;
          in.engine_torque_Nm = out.engine_request_Nm;
          for (int dd = 0; dd < kDifferentials; ++dd) {
            const auto i = static_cast<std::size_t>(dd);
            if (out.lock_request[i] && uniform(rng, 0.0, 1.0) < 0.3) engaged[i] = true;
          }
          in.lock_engaged = engaged;
          ecu.tick(in, out);
          const bool syncing = out.phase == Phase::sync_ia || out.phase == Phase::sync_iw;
          if (syncing && !was_syncing) hold = last_driver;  // latched the tick before
          if (syncing && k == 0) hold = in.driver_engine_request_Nm;
          was_syncing = syncing || out.phase != Phase::inactive;
          last_driver = in.driver_engine_request_Nm;
          for (double b : out.brake_request_Nm) {
            ASSERT_TRUE(std::isfinite(b));
            ASSERT_GE(b, 0.0);
            ASSERT_LE(b, cap);
            if (!syncing) {
              ASSERT_EQ(b, 0.0);
            }
          }
          ASSERT_TRUE(std::isfinite(out.engine_request_Nm));
          ASSERT_GE(out.engine_request_Nm, 0.0);
          if (out.engine_override) {
            ASSERT_TRUE(syncing);
            ++synchronizing;
            const EngineBox box = engine_box(mode, d.config.engine.limit_reference, in, hold);
            ASSERT_GE(out.engine_request_Nm, box.lo)
                << to_string(kind) << " mode " << static_cast<int>(mode);
            ASSERT_LE(out.engine_request_Nm, box.hi)
                << to_string(kind) << " mode " << static_cast<int>(mode);
          }
        }
      }
    }
  }
  EXPECT_GT(synchronizing, 3000);  // the cases really exercise the controllers
}

// The fuzz finding open-nan-brake-tick0 (fuzz/corpus/fuzz_ecu_tick/regress-nan-brake-tick0):
// SMC in driver_hold mode; on the very first tick a spin-out activates the supervisor
// while the driver's request, the engine maximum, the delivered engine torque and the
// grade are DBL_MAX. The hold box was then [DBL_MAX, DBL_MAX] and the QP's gradient H x
// overflowed, so the brake requests were NaN. Two fixes, both exercised here:
//  - the box QP detects the overflow and reports bad_input with a feasible point (the SMC
//    then gives its safe output and the ECU aborts with controller_fault);
//  - the estimator holds samples beyond kEstimatorMaxMagnitude, so with the original input
//    (delivered torque DBL_MAX) it stays uninitialized and the ECU aborts before the
//    controller runs (wheel_speed_fault: no estimate).
TEST(EcuInvariants, FuzzFindingNanBrakeOnFirstTickWithDriverHold) {
  auto decode = [](int hi, int lo, double a, double b) {
    return a + (b - a) * static_cast<double>(hi << 8 | lo) / 65535.0;  // fuzz_ecu_tick's map
  };
  constexpr double big = std::numeric_limits<double>::max();
  for (bool plausible_torque : {false, true}) {
    for (ControllerKind kind : {ControllerKind::smc, ControllerKind::mpc, ControllerKind::lqr}) {
      EcuDesign d;
      d.config.controller = kind;
      d.config.engine.mode = EngineMode::driver_hold;
      Ecu ecu(d);
      EcuInput in;
      in.t_s = d.Ts_s;
      in.wheel_speed_radps = {decode(0x08, 0x6d, -5.0, 60.0), decode(0x78, 0x5f, -5.0, 60.0),
                              decode(0x68, 0x65, -5.0, 60.0), decode(0x6c, 0x5f, -5.0, 60.0)};
      in.speed_mps = decode(0x70, 0x65, -1.0, 25.0);
      in.lock_engaged = {true, false, true};  // 0x65: ia and iw_rear engaged
      in.grade_rad = plausible_torque ? 0.0 : big;
      in.driver_engine_request_Nm = big;
      in.engine_max_torque_Nm = big;
      in.engine_torque_Nm = plausible_torque ? 1000.0 : big;
      EcuOutput out;
      ecu.tick(in, out);
      const std::string what = std::string(to_string(kind)) + (plausible_torque ? " (QP)" : "");
      for (double b : out.brake_request_Nm) {
        EXPECT_TRUE(std::isfinite(b)) << what;
        EXPECT_GE(b, 0.0) << what;
        EXPECT_LE(b, d.vehicle.brake_capacity_Nm) << what;
      }
      EXPECT_TRUE(std::isfinite(out.engine_request_Nm)) << what;
      if (out.engine_override) {
        EXPECT_EQ(out.engine_request_Nm, big) << what;  // the hold
      }
      if (!plausible_torque) {
        EXPECT_EQ(out.phase, Phase::aborted) << what;
        EXPECT_EQ(out.abort_reason, AbortReason::wheel_speed_fault) << what;
      } else if (kind != ControllerKind::lqr) {
        // The MPC/SMC QPs overflow (their H has entries above 1); the LQR's normalized
        // feedforward QP does not, and it may legitimately hold the engine at DBL_MAX.
        EXPECT_EQ(out.phase, Phase::aborted) << what;
        EXPECT_EQ(out.abort_reason, AbortReason::controller_fault) << what;
        EXPECT_EQ(ecu.diagnostics().controller_status, ControllerStatus::qp_failed) << what;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Supervisor: lock requests only inside the window.

TEST(SupervisorInvariants, LockRequestOnlyInsideTheWindow) {
  constexpr int kConfigs = 60;
  constexpr int kTicks = 400;  // -> 24 000 ticks
  std::mt19937_64 rng(4242);
  std::normal_distribution<double> normal(0.0, 1.0);
  long requested_open = 0;
  long released = 0;
  for (int c = 0; c < kConfigs; ++c) {
    SupervisorConfig cfg;
    cfg.omega_lb_radps = uniform(rng, 0.0, 1.0);
    cfg.omega_ub_radps = cfg.omega_lb_radps + uniform(rng, 0.05, 3.0);
    cfg.omega_ref_radps = uniform(rng, cfg.omega_lb_radps, cfg.omega_ub_radps);
    cfg.omega_controller_radps = cfg.omega_ub_radps + uniform(rng, 0.1, 5.0);
    cfg.policy = c % 2 == 0 ? RefSidePolicy::keep_sign : RefSidePolicy::yaw_cancel;
    cfg.timeout_s = uniform(rng, 0.5, 5.0);
    // Half the configurations with issue 16's driver supervision: a spin_gone release
    // re-arms (inactive again, then a new synchronization) and must never leave a request.
    if (c % 4 >= 2) {
      cfg.spin_gone_time_s = uniform(rng, 0.02, 0.3);
      cfg.window_entry_faults = c % 8 >= 4;
    }
    Supervisor sup(cfg, 0.5);
    SupervisorInput in;
    SupervisorOutput out;
    const double v = uniform(rng, 2.0, 20.0);
    for (int k = 0; k < kTicks; ++k) {
      const bool reset_now = uniform(rng, 0.0, 1.0) < 0.01;
      if (reset_now) sup.reset();
      in.t_s = 0.01 * k;
      for (double& w : in.wheel_speed_radps)
        w = v / 0.5 + 3.0 * std::abs(normal(rng)) * (uniform(rng, 0.0, 1.0) < 0.5 ? 1.0 : -0.3);
      in.speed_mps = v + 0.1 * normal(rng);
      // Estimated differences wander through, into and past the window, independent of
      // the measured ones (a lagging or wrong estimate must not cause a request outside).
      for (int d = 1; d < 4; ++d)
        in.est_omega(d) = (cfg.omega_ub_radps + 0.5) * normal(rng);
      in.est_omega(0) = v / 0.5;
      in.est_speed_mps = v;
      in.est_accel_mps2 = normal(rng);
      for (int d = 0; d < kDifferentials; ++d) {
        const auto i = static_cast<std::size_t>(d);
        const bool quiet = cfg.spin_gone_time_s > 0.0 && (k / 150) % 2 == 1;
        if (out.lock_request[i] && !quiet && uniform(rng, 0.0, 1.0) < 0.2)
          in.lock_engaged[i] = true;
        if (out.phase == Phase::inactive && uniform(rng, 0.0, 1.0) < 0.05)
          in.lock_engaged[i] = false;
      }
      for (double& b : in.brake_command_Nm)
        b = uniform(rng, 0.0, 1.0) < 0.5 ? 0.0 : uniform(rng, 0.0, 5000.0);
      // With the driver supervision, every other 1.5 s the spin-out is gone (the wheels
      // together, brakes released), so releases and re-activations both happen.
      if (cfg.spin_gone_time_s > 0.0 && (k / 150) % 2 == 1) {
        for (double& w : in.wheel_speed_radps)
          w = v / 0.5 + 0.01 * normal(rng);
        in.brake_command_Nm = {};
      }
      const bool was_controlling = out.controlling;
      sup.step(in, out);
      if (was_controlling && !reset_now && out.phase == Phase::inactive) {
        ++released;
        ASSERT_EQ(out.abort_reason, AbortReason::spin_gone) << "config " << c << " tick " << k;
      }
      for (int d = 0; d < kDifferentials; ++d) {
        const auto i = static_cast<std::size_t>(d);
        if (!out.lock_request[i] || in.lock_engaged[i]) continue;
        ++requested_open;
        const double a = std::abs(in.est_omega(d + 1));
        ASSERT_TRUE(out.controlling) << "config " << c << " tick " << k;
        ASSERT_GT(a, cfg.omega_lb_radps) << "config " << c << " tick " << k << " diff " << d;
        ASSERT_LT(a, cfg.omega_ub_radps) << "config " << c << " tick " << k << " diff " << d;
      }
    }
  }
  EXPECT_GT(requested_open, 500);  // requests do happen, so the property is exercised
  EXPECT_GT(released, 5);          // and so do re-armed releases
}
