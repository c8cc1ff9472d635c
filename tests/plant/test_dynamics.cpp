// Driveline and vehicle dynamics: power balance, constraint drift, open/locked
// differentials, the lock impact, steady start, other layouts, no allocation in the step.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "difflock/test/alloc_counter.hpp"
#include "scenario.hpp"

namespace difflock::plant {
namespace {

using testing::Scenario;

double drift(const Plant& p) {
  const auto& w = p.shaft_speeds_radps();
  const Eigen::MatrixXd C = p.constraint_matrix(p.outputs().locks);
  return (C * w).cwiseAbs().maxCoeff() / w.cwiseAbs().maxCoeff();
}

// Energy bookkeeping done by the test from the plant's outputs: the work of the applied
// engine torque (at the crank), brake torques and tire forces over each step, with the
// step's mean speeds, and the clutch's slip loss.
struct ExternalWork {
  double total = 0.0;
  Eigen::VectorXd w_old;
  double v_old = 0.0, wc_old = 0.0;
  std::array<double, kMaxWheels> F_old{};
  void before(const Plant& p) {
    w_old = p.shaft_speeds_radps();
    wc_old = p.crank_speed_at_output_radps();
    v_old = p.outputs().v_mps;
    F_old = p.outputs().F_N;
  }
  void after(const Plant& p) {
    const auto& y = p.outputs();
    const auto& w = p.shaft_speeds_radps();
    const double h = p.h_s(), r = p.truck().wheel_radius_m;
    const double wc = p.crank_speed_at_output_radps();
    total += h * y.T_engine_Nm * 0.5 * (wc_old + wc);
    if (!y.clutch_engaged) total -= h * y.T_clutch_Nm * 0.5 * ((wc_old + wc) - (w_old[0] + w[0]));
    for (int i = 0; i < y.n_wheels; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const int s = p.layout().wheel_shaft[k];
      const double wm = 0.5 * (w_old[s] + w[s]);
      total += h * y.T_brake_signed_Nm[k] * wm;
      // A brake opposes the rotation (or holds the wheel at rest): it never does work.
      EXPECT_LE(y.T_brake_signed_Nm[k] * wm, 1e-9 * y.T_brake_Nm[k]);
      total += h * F_old[k] * (-r * wm + 0.5 * (v_old + y.v_mps));
    }
  }
};

TEST(PowerBalance, KineticEnergyChangeEqualsWorkWithoutResistances) {
  for (const char* road : {"split_mu", "gravel"}) {
    RoadParams rp;
    rp.type = road;
    PlantConfig cfg;
    cfg.gear = 9;
    cfg.grade_on = cfg.rolling_resistance_on = cfg.aero_on = false;
    Plant p(TruckParams{}, Road(rp), cfg);
    p.init_steady_state(10.0);
    const double e0 = p.outputs().kinetic_energy_J + p.outputs().spring_energy_J;
    ExternalWork ext;
    PlantInput in;
    double max_drift = 0.0;
    for (int k = 0; k < 10000; ++k) {
      const double t = k * 1e-3;
      in.engine_request_Nm = 3000.0 + 1500.0 * std::sin(2.0 * t);
      in.brake_request_Nm[0] = t > 3.0 && t < 6.0 ? 4000.0 : 0.0;
      in.brake_request_Nm[3] = t > 5.0 && t < 8.0 ? 2500.0 : 0.0;
      ext.before(p);
      p.step(in);
      ext.after(p);
      max_drift = std::max(max_drift, drift(p));
    }
    const auto& y = p.outputs();
    // The shafts' spring energy is part of the mechanical energy, the dampers dissipate.
    const double dE = y.kinetic_energy_J + y.spring_energy_J - e0 - y.work_damper_J;
    EXPECT_LT(y.work_damper_J, 0.0) << road;
    const double internal =
        y.work_engine_J + y.work_brake_J + y.work_tire_J + y.work_resistance_J + y.work_clutch_J;
    const double scale = std::fabs(y.work_engine_J);
    EXPECT_GT(std::fabs(dE), 1e5) << road;  // a real change was tested
    EXPECT_EQ(y.work_resistance_J, 0.0);
    EXPECT_LT(std::fabs(dE - ext.total) / scale, 1e-6)
        << road << " dE " << dE << " W " << ext.total;
    EXPECT_LT(std::fabs(dE - internal) / scale, 1e-6) << road;
    EXPECT_LE(max_drift, 1e-9) << road;
    EXPECT_LT(y.work_brake_J, 0.0);
  }
}

TEST(Differentials, OpenSplitsTorqueEquallyLockedEqualizesSpeed) {
  // On split-mu the wheels behave very differently; the open differentials still deliver
  // equal torques to both outputs (IW: to both differential-side nodes, each driving its
  // half shaft with the step's mean shaft torque; IA: to both intermediate shafts).
  Scenario s;
  Plant p = testing::make_plant(s);
  const double h = s.h_s, Js = p.truck().halfshaft_diff_side_inertia_kgm2,
               Jf = p.truck().intermediate_shaft_inertia_kgm2;
  const double N = p.truck().iw_ratio;
  int checked = 0;
  Eigen::VectorXd w_old;
  testing::run(p, s, 6.0, [&](Plant& q) {
    const auto& y = q.outputs();
    const auto& w = q.shaft_speeds_radps();
    if (w_old.size() > 0 && y.t_s > 2.5) {
      double T[4];
      for (int i = 0; i < 4; ++i) {
        const int sh = q.diff_side_shaft(i);
        T[i] = Js * (w[sh] - w_old[sh]) / h + y.T_halfshaft_Nm[static_cast<std::size_t>(i)];
      }
      EXPECT_NEAR(T[0], T[1], 1e-7 * std::fabs(T[0]));
      EXPECT_NEAR(T[2], T[3], 1e-7 * std::fabs(T[2]));
      const double Tf = Jf * (w[1] - w_old[1]) / h + (T[0] + T[1]) / N;
      const double Tr = Jf * (w[2] - w_old[2]) / h + (T[2] + T[3]) / N;
      EXPECT_NEAR(Tf, Tr, 1e-7 * std::fabs(Tf));
      ++checked;
    }
    w_old = w;
  });
  EXPECT_GT(checked, std::llround(3.0 / h));  // most of the 3.5 s after t = 2.5 s
  EXPECT_GT(p.outputs().omega_radps[0] - p.outputs().omega_radps[1], 5.0);  // it did spin

  // Locked: the differential-side nodes turn together (the wheels follow through their
  // half shafts, within their twist rates).
  Scenario locked = s;
  locked.locks = 7;
  Plant q = testing::make_plant(locked);
  testing::run(q, locked, 6.0, [&](Plant& x) {
    const auto& w = x.shaft_speeds_radps();
    const double w0 = w[x.diff_side_shaft(0)];
    for (int i = 1; i < 4; ++i)
      ASSERT_NEAR(w[x.diff_side_shaft(i)], w0, 1e-9);
    ASSERT_NEAR(w[x.axle_side_propshaft()], p.truck().iw_ratio * w0, 1e-8);
  });
}

/// Locks everything by hand after 4 s of split-mu spinning; checks the impact (momentum,
/// constraints, logged loss, closed form) and returns the loss.
static double lock_impact_loss(bool rigid) {
  Scenario s;
  RoadParams rp;
  rp.type = s.road;
  PlantConfig cfg;
  cfg.layout = s.layout;
  cfg.gear = testing::gear_of(s);
  cfg.h_s = s.h_s;
  cfg.rigid_shafts = rigid;
  Plant p(TruckParams{}, Road(rp), cfg);
  p.init_steady_state(testing::entry_speed_mps(s));
  testing::run(p, s, 4.0, [](Plant&) {});  // left wheels spinning on the ice
  const Eigen::VectorXd w0 = p.shaft_speeds_radps();
  const Eigen::VectorXd J = p.shaft_inertias_kgm2();
  const double e0 = p.outputs().kinetic_energy_J;
  EXPECT_GT(std::fabs(p.outputs().speed_difference_radps[1]), 5.0);
  const LockMask all = 7;
  p.force_locks(all);
  const Eigen::VectorXd w1 = p.shaft_speeds_radps();
  const Eigen::MatrixXd S = p.null_space(all);
  const Eigen::VectorXd m0 = S.transpose() * J.asDiagonal() * w0;
  const Eigen::VectorXd m1 = S.transpose() * J.asDiagonal() * w1;
  EXPECT_LT((m0 - m1).cwiseAbs().maxCoeff(), 1e-10 * m0.cwiseAbs().maxCoeff());
  EXPECT_LT((p.constraint_matrix(all) * w1).cwiseAbs().maxCoeff(),
            1e-12 * w1.cwiseAbs().maxCoeff());
  const double loss = e0 - p.outputs().kinetic_energy_J;
  EXPECT_NEAR(p.outputs().shock_energy_J, loss, 1e-9 * e0);
  double logged = 0.0;
  for (int i = 0; i < p.clutch_events().size(); ++i)
    logged += p.clutch_events()[i].shock_energy_J;
  EXPECT_NEAR(logged, loss, 1e-9 * e0);
  EXPECT_EQ(p.clutch_events().size(), 3);
  // Closed-form check for the loss: the kinetic energy of the relative motion removed,
  // (w0 - w1)^T M (w0 - w1) / 2 (Pythagoras in the M inner product).
  const Eigen::VectorXd d = w0 - w1;
  EXPECT_NEAR(0.5 * d.dot(J.asDiagonal() * d), loss, 1e-9 * e0);
  return loss;
}

TEST(LockImpact, ConservesMomentumAboutTheConstraintAndLogsTheLoss) {
  // With compliant shafts only the differential-side inertias take the impact (the wheel
  // ends keep their speeds and the half shafts wind up): the loss is a small fraction of
  // the rigid driveline's, where the whole driveline including the 50 kg m^2 wheel ends is
  // brought to a common speed at once.
  const double rigid = lock_impact_loss(true);
  const double compliant = lock_impact_loss(false);
  std::printf("lock impact loss: rigid %.1f J, compliant %.2f J\n", rigid, compliant);
  EXPECT_GT(rigid, 100.0);
  EXPECT_GT(compliant, 0.0);
  EXPECT_LT(compliant, 0.25 * rigid);
}

TEST(SteadyStart, TruckHoldsItsSpeedOnTheApproach) {
  for (const char* road : {"split_mu", "gravel"}) {
    Scenario s;
    s.road = road;
    Plant p = testing::make_plant(s);
    const auto y0 = p.outputs();
    PlantInput in;
    in.engine_request_Nm = p.steady_state_engine_torque_Nm();
    // One second, still on the approach (the section starts 20 m ahead of the front axle).
    for (long long k = 0; k < std::llround(1.0 / s.h_s); ++k)
      p.step(in);
    const auto& y = p.outputs();
    EXPECT_NEAR(y.v_mps, y0.v_mps, 1e-9 * y0.v_mps) << road;
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(y.omega_radps[static_cast<std::size_t>(i)],
                  y0.omega_radps[static_cast<std::size_t>(i)], 1e-8)
          << road;
    }
    EXPECT_NEAR(y.T_engine_Nm, p.steady_state_engine_torque_Nm(), 1e-9);
  }
}

TEST(Layouts, AllBuiltInLayoutsRunAndBalanceEnergy) {
  for (const char* layout : {"4x2", "6x4", "6x6", "8x8"}) {
    Scenario s;
    s.layout = layout;
    s.road = "gravel";
    Plant p = testing::make_plant(s);
    const double e0 = p.outputs().kinetic_energy_J + p.outputs().spring_energy_J;
    testing::run(p, s, 8.0, [](Plant&) {});
    const auto& y = p.outputs();
    ASSERT_TRUE(std::isfinite(y.v_mps)) << layout;
    EXPECT_GT(y.v_mps, 0.5) << layout;
    const double dE = y.kinetic_energy_J + y.spring_energy_J - e0;
    const double W = y.work_engine_J + y.work_brake_J + y.work_tire_J + y.work_resistance_J +
                     y.work_clutch_J + y.work_damper_J - y.shock_energy_J;
    EXPECT_LT(std::fabs(dE - W) / std::fabs(y.work_engine_J), 1e-6) << layout;
    EXPECT_LE(drift(p), 1e-9) << layout;
    // Locking everything by hand works in every layout.
    const LockMask all = (LockMask{1} << p.layout().n_diffs()) - 1;
    p.force_locks(all);
    PlantInput in;
    in.lock_request = all;
    in.engine_request_Nm = p.outputs().T_engine_Nm;
    for (int k = 0; k < 1000; ++k)
      p.step(in);
    const auto& w = p.shaft_speeds_radps();
    for (int i = 1; i < y.n_wheels; ++i) {
      EXPECT_NEAR(w[p.diff_side_shaft(i)], w[p.diff_side_shaft(0)], 1e-9) << layout;
    }
  }
}

TEST(Brakes, NeverReverseAWheel) {
  // Full brakes on every wheel from 8 m/s, no engine, level road: the brakes pull the
  // wheels down to standstill (stick), never through it, while the truck rolls on; the
  // tires then stop the truck. Checked until the truck is below v_min, where the tire
  // regularization takes over (see the limitation in plant.hpp).
  PlantConfig cfg;
  cfg.grade_on = false;
  Plant p(TruckParams{}, Road(RoadParams{}), cfg);
  p.init_steady_state(8.0);
  PlantInput in;
  for (auto& b : in.brake_request_Nm)
    b = 20000.0;
  double w_min = 1e9;
  int steps = 0;
  while (p.outputs().v_mps > p.truck().slip_min_speed_mps) {
    p.step(in);
    ASSERT_LT(++steps, 20000);
    for (int i = 0; i < 4; ++i) {
      const double w = p.outputs().omega_radps[static_cast<std::size_t>(i)];
      ASSERT_GE(w, -1e-9) << "t = " << p.outputs().t_s;
      w_min = std::min(w_min, w);
    }
  }
  EXPECT_LT(w_min, 1e-9);  // the wheels really were braked to standstill
  EXPECT_LT(p.outputs().a_mps2, -1.0);
}

TEST(Allocation, PlantStepNeverAllocates) {
  ASSERT_TRUE(test::allocation_counting_active());
  Scenario s;
  Plant p = testing::make_plant(s);
  PlantInput in;
  in.engine_request_Nm = p.steady_state_engine_torque_Nm();
  in.lock_request = 1;
  in.brake_request_Nm[0] = 3000.0;
  test::AllocationCounter counter;
  for (int k = 0; k < 8000; ++k)
    p.step(in);  // crosses onto the ice, the IA lock engages
  p.force_locks(7);
  for (int k = 0; k < 1000; ++k)
    p.step(in);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_TRUE(p.outputs().locks & 1);
}

}  // namespace
}  // namespace difflock::plant
