// The brake-input option of the tire-force estimator (tire_force_kf.hpp, BrakeInput):
//  - actuator_model against the plant's own actuator as the oracle: plant::DelayLagActuator
//    stepped at Ts/kBrakeSubsteps on the same requests (dead time, lag, rate limit), its
//    mean over each ECU period is the torque the estimator takes as applied (to rounding:
//    the two write 1 − e^{−h/lag} differently);
//  - request (the thesis) takes the requests as they are;
//  - a dead time beyond 16 ECU periods or a negative lag is refused at design time (a lag of
//    0, which truck.brake_lag_s allows, follows at once as the plant's actuator does);
//  - run time allocation-free with the model, reset starts it from rest;
//  - the config key's choices are named.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
#include "difflock/estimation/estimator_tuning.hpp"
#include "difflock/estimation/model.hpp"
#include "difflock/estimation/tire_force_kf.hpp"
#include "difflock/plant/actuators.hpp"
#include "difflock/test/alloc_counter.hpp"
#include "estimator_fixture.hpp"

using namespace difflock::estimation;

namespace {

using test_support::Fixture;
using test_support::kTs;

EstimatorTuning actuator_tuning(double dead_s, double lag_s, double rate) {
  EstimatorTuning t;
  t.brake_input = BrakeInput::actuator_model;
  t.brake_dead_time_s = dead_s;
  t.brake_lag_s = lag_s;
  t.brake_rate_limit_Nm_per_s = rate;
  return t;
}

// A request sequence with steps, ramps and releases on four wheels.
Eigen::Vector4d request_at(int k) {
  const double a = (k / 7) % 3 == 0 ? 6000.0 : 500.0;
  return {a, k % 11 < 5 ? 0.0 : 3000.0, 100.0 * (k % 40), k > 60 ? 15000.0 : 0.0};
}

}  // namespace

TEST(BrakeInput, ActuatorModelMatchesThePlantActuator) {
  Fixture f;
  const Eigen::Matrix<double, 5, 1> y =
      (Eigen::Matrix<double, 5, 1>() << 22, 22, 22, 22, 11).finished();
  for (const auto& [dead, lag, rate] :
       {std::tuple{0.010, 0.030, 2e5}, std::tuple{0.030, 0.060, 2e5}, std::tuple{0.0, 0.15, 0.0},
        std::tuple{0.047, 0.01, 5e4}, std::tuple{0.02, 0.0, 2e5}}) {
    TireForceEstimator kf(f.open, f.locked, f.p, actuator_tuning(dead, lag, rate), kTs);
    const double h = kTs / kBrakeSubsteps;
    std::vector<difflock::plant::DelayLagActuator> plant(
        4, difflock::plant::DelayLagActuator(h, dead, lag, rate, 0.0, f.p.brake_capacity_Nm));
    for (auto& a : plant)
      a.reset(0.0);
    double worst = 0.0;
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector4d req = request_at(k);
      Eigen::Matrix<double, 5, 1> u;
      u << 1000.0, req;
      kf.update(y, u, 0.0, false);
      Eigen::Vector4d mean = Eigen::Vector4d::Zero();
      for (int j = 0; j < kBrakeSubsteps; ++j)
        for (int w = 0; w < 4; ++w)
          mean(w) += plant[static_cast<std::size_t>(w)].step(req(w)) / kBrakeSubsteps;
      worst = std::max(worst, (kf.brake_input_Nm() - mean).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-8 * f.p.brake_capacity_Nm) << dead << " " << lag << " " << rate;
  }
}

TEST(BrakeInput, RequestIsTheThesisAndBadActuatorsAreRefused) {
  Fixture f;
  TireForceEstimator kf(f.open, f.locked, f.p, EstimatorTuning{}, kTs);
  const Eigen::Matrix<double, 5, 1> y =
      (Eigen::Matrix<double, 5, 1>() << 22, 22, 22, 22, 11).finished();
  Eigen::Matrix<double, 5, 1> u;
  u << 1000.0, request_at(3);
  kf.update(y, u, 0.0, false);
  EXPECT_EQ(kf.brake_input_Nm(), request_at(3));
  EXPECT_THROW(TireForceEstimator(f.open, f.locked, f.p, actuator_tuning(0.17, 0.03, 0.0), kTs),
               std::invalid_argument);  // > 16 Ts
  EXPECT_THROW(TireForceEstimator(f.open, f.locked, f.p, actuator_tuning(0.01, -0.01, 0.0), kTs),
               std::invalid_argument);
  EXPECT_THROW(TireForceEstimator(f.open, f.locked, f.p, actuator_tuning(0.01, 0.03, -1.0), kTs),
               std::invalid_argument);
}

TEST(BrakeInput, AllocationFreeAndResetStartsFromRest) {
  Fixture f;
  EstimatorTuning t = actuator_tuning(0.03, 0.06, 2e5);
  t.force_model = ForceModel::integrated_random_walk;
  const TireForceEstimator designed(f.open, f.locked, f.p, t, kTs);
  const Eigen::Matrix<double, 5, 1> y =
      (Eigen::Matrix<double, 5, 1>() << 22, 22, 22, 22, 11).finished();
  ASSERT_TRUE(difflock::test::allocation_counting_active());
  difflock::test::AllocationCounter counter;
  TireForceEstimator kf(designed.calibration(), f.p.mass_kg, f.p.gravity_mps2);
  Eigen::Matrix<double, 5, 1> u;
  for (int k = 0; k < 500; ++k) {
    u << 1000.0, request_at(k);
    Eigen::Matrix<double, 5, 1> yk = y;
    if (k == 250) yk(0) = std::nan("");  // held sample: the brake model still advances
    kf.update(yk, u, 0.0, (k / 50) % 2 == 1);
  }
  EXPECT_GT(kf.brake_input_Nm().maxCoeff(), 0.0);
  kf.reset();
  u << 1000.0, 0.0, 0.0, 0.0, 0.0;
  kf.update(y, u, 0.0, false);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(kf.brake_input_Nm(), Eigen::Vector4d::Zero());  // from rest after reset
}

TEST(BrakeInput, ConfigKeyNamed) {
  using difflock::ConfigTable;
  using difflock::parse_config_string;
  EXPECT_EQ(
      from_config(ConfigTable(parse_config_string("brake_input = \"actuator_model\"\n", "<e>")))
          .brake_input,
      BrakeInput::actuator_model);
  EXPECT_EQ(from_config(ConfigTable(parse_config_string("", "<e>"))).brake_input,
            BrakeInput::request);
  try {
    (void)from_config(ConfigTable(parse_config_string("brake_input = \"model\"\n", "<e>")));
    ADD_FAILURE() << "accepted";
  } catch (const difflock::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brake_input"), std::string::npos) << e.what();
  }
}
