// Dog clutch: engagement only after the window was held for t_engage with the request,
// never at |dw| >= w_ub, tooth-on-tooth waits below w_lb; in the plant too.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>

#include "difflock/plant/dog_clutch.hpp"
#include "difflock/plant/random.hpp"
#include "scenario.hpp"

namespace difflock::plant {
namespace {

constexpr double kDt = 1e-3;

TEST(DogClutch, EngagesExactlyAfterTheWindowWasHeld) {
  DogClutch c(ClutchParams{});
  int steps = 0;
  while (c.update(true, 0.8, kDt) == 0) {
    ++steps;
    ASSERT_LT(steps, 1000);
  }
  EXPECT_EQ(steps + 1, 200);  // 0.2 s at 1 ms: the 200th step closes it
  EXPECT_TRUE(c.engaged());
  EXPECT_EQ(c.update(false, 0.0, kDt), -1);  // releasing the request opens it
  EXPECT_FALSE(c.engaged());
}

TEST(DogClutch, ToothOnToothAndTooFastWait) {
  DogClutch c(ClutchParams{});
  for (int i = 0; i < 5000; ++i)
    ASSERT_EQ(c.update(true, 0.1, kDt), 0);
  EXPECT_EQ(c.state(), ClutchState::waiting_slow);
  for (int i = 0; i < 5000; ++i)
    ASSERT_EQ(c.update(true, -1.5, kDt), 0);  // at w_ub: not inside
  EXPECT_EQ(c.state(), ClutchState::waiting_fast);
  for (int i = 0; i < 5000; ++i)
    ASSERT_EQ(c.update(true, 0.2, kDt), 0);  // at w_lb: not inside
  // Leaving the window restarts the timer.
  for (int i = 0; i < 150; ++i)
    ASSERT_EQ(c.update(true, 1.0, kDt), 0);
  ASSERT_EQ(c.update(true, 2.0, kDt), 0);
  for (int i = 0; i < 199; ++i)
    ASSERT_EQ(c.update(true, 1.0, kDt), 0);
  EXPECT_EQ(c.update(true, 1.0, kDt), 1);
  // Without a request nothing ever engages.
  DogClutch d(ClutchParams{});
  for (int i = 0; i < 5000; ++i)
    ASSERT_EQ(d.update(false, 0.8, kDt), 0);
}

TEST(DogClutch, PropertyNeverEngagesOutsideOrEarly) {
  // Random walks of the speed difference and random request toggles: whenever the clutch
  // engages, the last t_engage of samples were all strictly inside the window with the
  // request held.
  const ClutchParams p{};
  const int need = static_cast<int>(std::lround(p.t_engage_s / kDt));
  Rng rng(2024);
  int engagements = 0;
  for (int run = 0; run < 200; ++run) {
    DogClutch c(p);
    double dw = 3.0 * (rng.uniform() - 0.5) * 2.0;
    bool req = true;
    std::deque<bool> ok;  // inside window and requested, per step
    for (int i = 0; i < 4000; ++i) {
      dw += 0.08 * rng.normal();
      if (rng.uniform() < 0.002) req = !req;
      const bool inside =
          req && std::fabs(dw) > p.omega_lb_radps && std::fabs(dw) < p.omega_ub_radps;
      ok.push_back(inside);
      if (static_cast<int>(ok.size()) > need) ok.pop_front();
      const bool was = c.engaged();
      const int r = c.update(req, dw, kDt);
      if (r == 1) {
        ++engagements;
        ASSERT_FALSE(was);
        ASSERT_LT(std::fabs(dw), p.omega_ub_radps);
        ASSERT_GT(std::fabs(dw), p.omega_lb_radps);
        ASSERT_EQ(static_cast<int>(ok.size()), need);
        for (bool b : ok)
          ASSERT_TRUE(b);
      }
      if (c.engaged()) {
        ASSERT_TRUE(req);
      }
    }
  }
  EXPECT_GT(engagements, 20);  // the property was exercised
}

TEST(DogClutchInPlant, InterAxleLockWaitsThenEngagesInsideTheWindow) {
  // Split-mu without control, the IA lock requested from t = 0: on the dry approach all
  // wheels turn alike (tooth-on-tooth, the request waits); on the ice the front/rear
  // difference of the open tandem stays small, enters the window and the lock closes.
  testing::Scenario s;
  Plant p = testing::make_plant(s);
  Driver driver;
  driver.init(testing::entry_speed_mps(s), p.steady_state_engine_torque_Nm());
  PlantInput in;
  in.engine_request_Nm = p.steady_state_engine_torque_Nm();
  in.lock_request = 1;  // ia
  const ClutchParams cp{};
  const int need = static_cast<int>(std::lround(cp.t_engage_s / s.h_s));
  std::deque<double> history;
  bool engaged = false;
  for (int k = 0; k < 10000 && !engaged; ++k) {
    if (k % 10 == 0)
      in.engine_request_Nm = driver.step(p.outputs().v_mps, 0.01, p.outputs().engine_limit_Nm);
    p.step(in);
    const double dw = p.outputs().speed_difference_radps[0];
    history.push_back(dw);
    if (static_cast<int>(history.size()) > need) history.pop_front();
    if (p.outputs().locks & 1) {
      engaged = true;
      // The clutch decided on the difference before the impact (logged), not the 0 after.
      history.back() = p.clutch_events().last().speed_difference_radps;
      for (double h : history) {
        EXPECT_GT(std::fabs(h), cp.omega_lb_radps);
        EXPECT_LT(std::fabs(h), cp.omega_ub_radps);
      }
    }
  }
  ASSERT_TRUE(engaged);
  const ClutchEventLog& log = p.clutch_events();
  ASSERT_GE(log.size(), 2);
  EXPECT_EQ(log[0].kind, ClutchEventKind::tooth_on_tooth);
  EXPECT_EQ(log[0].diff, 0);
  const ClutchEvent& e = log.last();
  EXPECT_EQ(e.kind, ClutchEventKind::engaged);
  EXPECT_GT(std::fabs(e.speed_difference_radps), cp.omega_lb_radps);
  EXPECT_LT(std::fabs(e.speed_difference_radps), cp.omega_ub_radps);
  EXPECT_GT(e.shock_energy_J, 0.0);
  EXPECT_NEAR(e.shock_energy_J, p.outputs().shock_energy_J, 1e-9);
}

}  // namespace
}  // namespace difflock::plant
