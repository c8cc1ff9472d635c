// Tire-force estimator: discrete stability, convergence on the exact model, warm switching,
// bad samples. Oracle for the truth: the continuous model (3.22)–(3.27) discretized exactly
// (ZOH, inputs piecewise constant) — the estimator must find its constant forces.
#include <gtest/gtest.h>

#include <cmath>

#include "difflock/estimation/model.hpp"
#include "difflock/estimation/tire_force_kf.hpp"
#include "difflock/linalg/discretize.hpp"
#include "difflock/linalg/spectrum.hpp"
#include "estimator_fixture.hpp"

using namespace difflock::estimation;

namespace {

using test_support::Fixture;
using test_support::kTs;

// Truth: wheel speeds + v driven by constant transformed forces and the torques.
struct Truth {
  Eigen::Vector4d omega_t;  // open layout (ia entry 0 and constant when locked)
  double v;
};

void truth_step(const VehicleParams& p, const TransformedModel& m, const Eigen::VectorXd& force,
                const Eigen::Matrix<double, 5, 1>& u, double grade, double dt, Truth& x) {
  // The model has no state feedback (Ã = 0), so exact integration over dt is Euler.
  const Eigen::VectorXd rate = m.B_t * u + m.G_t * force;
  if (m.ia_locked) {
    const int keep[3] = {0, 2, 3};
    for (int i = 0; i < 3; ++i)
      x.omega_t(keep[i]) += dt * rate(i);
  } else {
    x.omega_t += dt * rate;
  }
  x.v += dt * (4.0 * force(0) / p.mass_kg - p.gravity_mps2 * std::sin(grade));
}

Eigen::Matrix<double, 5, 1> measure(const Truth& x) {
  Eigen::Matrix4d T;
  T << 0.25, 0.25, 0.25, 0.25, 0.5, 0.5, -0.5, -0.5, 1, -1, 0, 0, 0, 0, 1, -1;
  Eigen::Matrix<double, 5, 1> y;
  y.head<4>() = T.inverse() * x.omega_t;
  y(4) = x.v;
  return y;
}

}  // namespace

TEST(TireForceKf, DiscreteErrorDynamicsStable) {
  Fixture f;
  for (double Ts : {0.001, 0.01, 0.05}) {
    TireForceEstimator kf(f.open, f.locked, f.p, EstimatorTuning{}, Ts);
    for (bool locked : {false, true}) {
      const EstimatorDesign& d = kf.design(locked);
      EXPECT_LT(d.spectral_radius, 1.0);
      // Continuous observer Hurwitz, and Φ is its exact exponential.
      const double abscissa = difflock::linalg::spectral_abscissa(d.A - d.L * d.C);
      EXPECT_LT(abscissa, 0.0);
      const double rho = difflock::linalg::spectral_radius(d.Phi);
      EXPECT_NEAR(rho, std::exp(abscissa * Ts), 1e-9);
      EXPECT_EQ(d.A.rows(), locked ? 7 : 9);
    }
  }
}

TEST(TireForceKf, ConvergesToConstantForcesOpenAndLocked) {
  Fixture f;
  TireForceEstimator kf(f.open, f.locked, f.p, EstimatorTuning{}, kTs);
  const double grade = 0.0997;  // 10 %
  for (bool locked : {false, true}) {
    kf.reset();
    const TransformedModel& m = locked ? f.locked : f.open;
    Eigen::VectorXd force(m.states());
    if (locked) {
      force << 9000.0, -3000.0, 1500.0;
    } else {
      force << 9000.0, 800.0, -3000.0, 1500.0;
    }
    Truth x{Eigen::Vector4d(24.0, locked ? 0.0 : 0.5, 1.0, -0.3), 11.0};
    Eigen::Matrix<double, 5, 1> u;
    u << 1500.0, 0.0, 400.0, 0.0, 100.0;
    for (int k = 0; k < 300; ++k) {
      u(0) = 1500.0 + 300.0 * std::sin(0.05 * k);  // varying, known torques
      u(2) = 400.0 + 200.0 * std::cos(0.07 * k);
      truth_step(f.p, m, force, u, grade, kTs, x);
      kf.update(measure(x), u, grade, locked);
    }
    const TireForceEstimate& e = kf.estimate();
    const int layout4[4] = {0, 1, 2, 3};
    const int layout3[3] = {0, 2, 3};
    for (int i = 0; i < m.states(); ++i) {
      const int j = locked ? layout3[i] : layout4[i];
      EXPECT_NEAR(e.force(j), force(i), 1e-6 * 9000.0) << "force " << j << " locked " << locked;
    }
    // What is left is the continuous filter's own decay after 3 s (no sampling bias).
    EXPECT_NEAR(e.speed_mps, x.v, 1e-7);
    EXPECT_LT((e.omega - x.omega_t).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_NEAR(e.accel_mps2, 4.0 * force(0) / f.p.mass_kg - f.p.gravity_mps2 * std::sin(grade),
                1e-6);
  }
}

TEST(TireForceKf, WarmSwitchCarriesStatesAndAppendsZeros) {
  Fixture f;
  TireForceEstimator kf(f.open, f.locked, f.p, EstimatorTuning{}, kTs);
  Eigen::Vector4d force(9000.0, 800.0, -3000.0, 1500.0);
  Truth x{Eigen::Vector4d(24.0, 0.0, 1.0, -0.3), 11.0};
  Eigen::Matrix<double, 5, 1> u;
  u << 1500.0, 0.0, 400.0, 0.0, 100.0;
  for (int k = 0; k < 300; ++k) {
    truth_step(f.p, f.open, force, u, 0.0, kTs, x);
    kf.update(measure(x), u, 0.0, false);
  }
  const TireForceEstimate before = kf.estimate();
  // IA locks: ω_ia is 0 from now on; the truth continues on the locked model.
  x.omega_t(1) = 0.0;
  const Eigen::Vector3d f3(force(0), force(2), force(3));
  truth_step(f.p, f.locked, f3, u, 0.0, kTs, x);
  EXPECT_EQ(kf.update(measure(x), u, 0.0, true), EstimatorStatus::switched);
  const TireForceEstimate after = kf.estimate();
  EXPECT_TRUE(after.ia_locked);
  EXPECT_EQ(after.force(1), 0.0);
  for (int j : {0, 2, 3})
    EXPECT_NEAR(after.force(j), before.force(j), 0.01 * 9000.0) << j;
  // Opening again appends ω_ia and F_ia at zero; the others carry over.
  const TireForceEstimate locked_est = kf.estimate();
  truth_step(f.p, f.open, force, u, 0.0, kTs, x);
  EXPECT_EQ(kf.update(measure(x), u, 0.0, false), EstimatorStatus::switched);
  for (int j : {0, 2, 3})
    EXPECT_NEAR(kf.estimate().force(j), locked_est.force(j), 0.02 * 9000.0);
  EXPECT_FALSE(kf.estimate().ia_locked);
}

TEST(TireForceKf, NonFiniteSampleIsHeld) {
  Fixture f;
  TireForceEstimator kf(f.open, f.locked, f.p, EstimatorTuning{}, kTs);
  Eigen::Matrix<double, 5, 1> y;
  y << 22.0, 22.0, 22.0, 22.0, 11.0;
  const Eigen::Matrix<double, 5, 1> u = Eigen::Matrix<double, 5, 1>::Zero();
  EXPECT_EQ(kf.update(y, u, 0.05, false), EstimatorStatus::initialized);
  // Initialized at the steady climb: 4 F_avg = m g sin α.
  EXPECT_NEAR(kf.estimate().force(0), 0.25 * f.p.mass_kg * f.p.gravity_mps2 * std::sin(0.05), 1e-9);
  EXPECT_EQ(kf.update(y, u, 0.05, false), EstimatorStatus::ok);
  const TireForceEstimate before = kf.estimate();
  y(2) = std::nan("");
  EXPECT_EQ(kf.update(y, u, 0.05, false), EstimatorStatus::held);
  EXPECT_EQ(kf.estimate().force, before.force);
  EXPECT_TRUE(kf.estimate().omega.allFinite());
}

TEST(TireForceKf, BadDesignInputThrows) {
  Fixture f;
  EstimatorTuning t;
  t.r_speed = 0.0;
  EXPECT_THROW(TireForceEstimator(f.open, f.locked, f.p, t, kTs), std::invalid_argument);
  EXPECT_THROW(TireForceEstimator(f.open, f.locked, f.p, EstimatorTuning{}, -1.0),
               std::invalid_argument);
  EXPECT_THROW(TireForceEstimator(f.locked, f.open, f.p, EstimatorTuning{}, kTs),
               std::invalid_argument);
}
