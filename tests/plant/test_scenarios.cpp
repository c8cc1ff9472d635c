// The two thesis scenarios without control: spin-out on split-mu, climbing when locked
// by hand, and the step-size convergence study that fixes the default h.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "scenario.hpp"

namespace difflock::plant {
namespace {

using testing::Scenario;

double ice_entry_time(const Plant& p, double v) {
  // The front tandem axle reaches start_m (the truck holds v until then).
  double front_driven = -1e9;
  for (const auto& a : p.layout().axles) {
    if (a.driven) front_driven = std::max(front_driven, a.offset_m);
  }
  return (p.road().start_m() - p.config().x0_m - front_driven) / v;
}

TEST(SplitMu, LeftWheelsSpinUpAndTheTruckDecelerates) {
  Scenario s;
  Plant p = testing::make_plant(s);
  const double v0 = testing::entry_speed_mps(s);
  const double t_ice = ice_entry_time(p, v0);
  double t_spin = -1.0;
  testing::run(p, s, t_ice + 10.0, [&](Plant& q) {
    const auto& y = q.outputs();
    const bool spin =
        y.omega_radps[0] - y.omega_radps[1] > 3.0 && y.omega_radps[2] - y.omega_radps[3] > 3.0;
    if (spin && t_spin < 0) t_spin = y.t_s;
  });
  ASSERT_GT(t_spin, t_ice);
  EXPECT_LT(t_spin - t_ice, 2.0);
  std::printf(
      "split-mu open: ice at %.3f s, both left wheels +3 rad/s at %.3f s; v(%.1f s) = %.3f m/s\n",
      t_ice, t_spin, p.outputs().t_s, p.outputs().v_mps);
  EXPECT_LT(p.outputs().v_mps, v0 - 2.0);
  EXPECT_LT(p.outputs().a_mps2, -0.2);
}

TEST(SplitMu, AllLockedByHandItClimbs) {
  Scenario s;
  s.locks = 7;
  Plant p = testing::make_plant(s);
  const double v0 = testing::entry_speed_mps(s);
  double v_min = v0;
  testing::run(p, s, 15.0, [&](Plant& q) { v_min = std::min(v_min, q.outputs().v_mps); });
  EXPECT_GT(v_min, 0.99 * v0);
  EXPECT_NEAR(p.outputs().v_mps, v0, 0.01 * v0);
  EXPECT_GT(p.outputs().x_m, 150.0);
  EXPECT_EQ(p.outputs().mu[0], 0.1);  // really on the ice
}

// The step-size study that fixes the default h: the relative error of v and every wheel speed
// at 10 s (open loop, PI driver) against a reference run at h = 1/16 ms.
//
// The scheme before issue 13's speed work (symplectic Euler with the tire forces of the step's
// start, implicit-Euler slip relaxation, the previous step's acceleration in the loads) was
// first order; at its default h = 1 ms the error against the same reference was
//   split-mu 9.09e-5, gravel 2.43e-3   (2 ms: 1.91e-4 / 4.98e-3; 0.5 ms: 4.21e-5 / 1.12e-3).
// The staggered scheme (plant.hpp, "Integration") takes the tire forces, loads, friction and
// resistance at the middles of the steps and relaxes the slips with the exact exponential:
// second order on split-mu; on gravel the friction map (kinks every 0.1 m at a few cm of
// relaxation length) and the loose-surface switch of rolling resistance leave a first-order
// part, so there the order lies between one and two. The default h = 2.5 ms is the largest
// divisor of the 10 ms ECU period whose error stays below the old default's on both roads,
// which this test asserts (the old default's errors are the bounds); it also asserts that
// every halving of h at least halves the error (ratio >= 1.6, as the old test did for the
// step changes) and, on split-mu, the second order (ratio >= 3).
TEST(Convergence, TheDefaultStepIsAsAccurateAsTheOldOneAndHalvingConverges) {
  struct Road {
    const char* name;
    double old_default_error;  // the first-order scheme at h = 1 ms (above)
    double min_ratio;          // error(h) / error(h/2)
  };
  for (const Road& road : {Road{"split_mu", 9.09e-5, 3.0}, Road{"gravel", 2.43e-3, 1.6}}) {
    const auto final_state = [&](double h) {
      Scenario s;
      s.road = road.name;
      s.h_s = h;
      Plant p = testing::make_plant(s);
      testing::run(p, s, 10.0, [](Plant&) {});
      return p.outputs();
    };
    const PlantOutputs ref = final_state(1.0 / 16000.0);
    const auto error = [&](const PlantOutputs& y) {
      double rel = std::fabs(y.v_mps - ref.v_mps) / std::fabs(ref.v_mps);
      for (int i = 0; i < y.n_wheels; ++i) {
        const auto k = static_cast<std::size_t>(i);
        rel = std::max(
            rel, std::fabs(y.omega_radps[k] - ref.omega_radps[k]) / std::fabs(ref.omega_radps[k]));
      }
      return rel;
    };
    const double h_default = PlantConfig{}.h_s;
    double prev = 0.0;
    for (double h : {h_default, h_default / 2, h_default / 4}) {
      const double e = error(final_state(h));
      std::printf("%s: h = %.4g ms: max relative error of v and wheel speeds at 10 s = %.3e\n",
                  road.name, h * 1e3, e);
      if (h == h_default) {
        EXPECT_LT(e, road.old_default_error) << road.name << " at the default h";
      } else {
        EXPECT_GT(prev / e, road.min_ratio) << road.name << " h = " << h;
      }
      prev = e;
    }
  }
}

}  // namespace
}  // namespace difflock::plant
