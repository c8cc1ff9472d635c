// Sensors (seeded white noise with the configured deviations), the PI driver, and a
// user friction map used end to end by the plant.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "difflock/plant/sensors.hpp"
#include "scenario.hpp"

namespace difflock::plant {
namespace {

TEST(Sensors, NoiseHasTheConfiguredDeviationAndIsReproducible) {
  PlantOutputs y;
  y.n_wheels = 4;
  y.v_mps = 10.0;
  for (auto& w : y.omega_radps)
    w = 20.0;
  y.locks = 5;
  Sensors a(SensorParams{}), b(SensorParams{});
  const int n = 50000;
  double s1 = 0.0, s2 = 0.0, v1 = 0.0, v2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const SensorReading r = a.sample(y, 0.1);
    const SensorReading q = b.sample(y, 0.1);
    ASSERT_EQ(r.wheel_speed_radps[2], q.wheel_speed_radps[2]);
    ASSERT_EQ(r.locks_engaged, 5u);
    ASSERT_EQ(r.grade_rad, 0.1);
    const double e = r.wheel_speed_radps[1] - 20.0, ev = r.vehicle_speed_mps - 10.0;
    s1 += e;
    s2 += e * e;
    v1 += ev;
    v2 += ev * ev;
  }
  // 5 standard errors of the sample standard deviation (sigma / sqrt(2n)).
  EXPECT_NEAR(std::sqrt(s2 / n - (s1 / n) * (s1 / n)), 0.05, 5.0 * 0.05 / std::sqrt(2.0 * n));
  EXPECT_NEAR(std::sqrt(v2 / n - (v1 / n) * (v1 / n)), 0.02, 5.0 * 0.02 / std::sqrt(2.0 * n));
  EXPECT_NEAR(s1 / n, 0.0, 5.0 * 0.05 / std::sqrt(n));
}

TEST(Driver, HoldsTheEntrySpeedAfterALoadStep) {
  // On the dry approach with a heavier truck than the steady state was set for, the PI
  // driver pulls the speed back to the reference without steady-state error.
  testing::Scenario s;
  RoadParams rp;
  rp.start_m = 1e6;  // dry all the way
  PlantConfig cfg;
  cfg.gear = 9;
  Plant p(TruckParams{}, Road(rp), cfg);
  const double v0 = testing::entry_speed_mps(s);
  p.init_steady_state(v0);
  Driver d;
  d.init(v0, 0.8 * p.steady_state_engine_torque_Nm());  // 20 % short: the truck slows first
  PlantInput in;
  double v_min = v0;
  for (int k = 0; k < 60000; ++k) {
    if (k % 10 == 0)
      in.engine_request_Nm = d.step(p.outputs().v_mps, 0.01, p.outputs().engine_limit_Nm);
    p.step(in);
    v_min = std::min(v_min, p.outputs().v_mps);
  }
  EXPECT_LT(v_min, v0 - 0.05);
  EXPECT_NEAR(p.outputs().v_mps, v0, 1e-3);
  EXPECT_NEAR(d.request_Nm(), p.steady_state_engine_torque_Nm(),
              0.01 * p.steady_state_engine_torque_Nm());
}

TEST(FrictionMapRoad, PlantReadsTheUserMapPerTrackAndAxle) {
  const auto path = std::filesystem::temp_directory_path() / "difflock_plant_user_map.csv";
  std::ofstream(path) << "distance_m,mu_left,mu_right\n0,0.3,0.6\n1000,0.3,0.6\n";
  RoadParams rp;
  rp.type = "map";
  rp.map_file = path.filename().string();
  rp.map_surface = "wet";
  const Road road(rp, path.parent_path());
  std::filesystem::remove(path);
  EXPECT_EQ(road.at(25.0, Track::left).mu, 0.3);
  EXPECT_EQ(road.at(25.0, Track::right).mu, 0.6);
  EXPECT_EQ(road.at(5.0, Track::right).mu, 1.0);  // dry approach before start_m
  PlantConfig cfg;
  cfg.gear = 9;
  Plant p(TruckParams{}, road, cfg);
  p.init_steady_state(10.0);
  PlantInput in;
  in.engine_request_Nm = p.steady_state_engine_torque_Nm();
  // x at which the front tandem axle (offset -3.815 m) reaches 20 m, the rear one not yet.
  while (p.outputs().x_m < 20.0 + 3.815 + 0.3)
    p.step(in);
  EXPECT_EQ(p.outputs().mu[0], 0.3);
  EXPECT_EQ(p.outputs().mu[1], 0.6);
  EXPECT_EQ(p.outputs().mu[2], 1.0);  // rear axle still 1.37 m behind, on the approach
  while (p.outputs().x_m < 20.0 + 5.185 + 0.3)
    p.step(in);
  EXPECT_EQ(p.outputs().mu[2], 0.3);
}

}  // namespace
}  // namespace difflock::plant
