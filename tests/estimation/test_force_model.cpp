// The integrated-random-walk force model (issue 16 item 2 option, tire_force_kf.hpp):
//  - design: stable discrete observer, 13/10 states, P symmetric positive definite, and
//    Φ the exact exponential of the continuous observer;
//  - the reason it exists, against a closed form: on the exact model with transformed forces
//    ramping at a constant rate, the random-walk filter settles at the steady error
//    e = −(A − L C)⁻¹ w (w: the unmodelled force rate entering the error dynamics), while the
//    integrated random walk settles at zero error (the rate is a state);
//  - nesting: with a vanishing rate intensity the force-state part of its observer tends to
//    the thesis's random-walk observer;
//  - warm IA switch: a locked→open→locked cycle carries the kept forces and their rates;
//  - run time allocation-free (AllocationCounter) over both configurations, switches and a
//    held sample;
//  - the [estimator] keys: force_model's choices and q_force_rate's range, both named.
//  - force_tracking (the comparison metric) against the closed form of a delayed sine.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
#include "difflock/estimation/estimator_tuning.hpp"
#include "difflock/estimation/force_tracking.hpp"
#include "difflock/estimation/model.hpp"
#include "difflock/estimation/tire_force_kf.hpp"
#include "difflock/linalg/spectrum.hpp"
#include "difflock/test/alloc_counter.hpp"
#include "estimator_fixture.hpp"

using namespace difflock::estimation;

namespace {

using test_support::Fixture;
using test_support::kTs;

EstimatorTuning irw_tuning() {
  EstimatorTuning t;
  t.force_model = ForceModel::integrated_random_walk;
  return t;
}

// Exact truth over one period with transformed forces F(t) = F0 + a t (open model, no IA
// lock): ω̃ integrates B u + G (F0 + a t) exactly (quadratic in t), v likewise.
struct RampTruth {
  Eigen::Vector4d omega_t{24.0, 0.5, 1.0, -0.3};
  double v = 11.0;
  Eigen::Vector4d F0{9000.0, 800.0, -3000.0, 1500.0};
  Eigen::Vector4d rate{2000.0, 4000.0, -6000.0, 5000.0};  // N/s
  double t = 0.0;
  void step(const VehicleParams& p, const TransformedModel& m, const Eigen::Matrix<double, 5, 1>& u,
            double dt) {
    const Eigen::Vector4d F = F0 + rate * t;
    omega_t += dt * (m.B_t * u + m.G_t * F) + 0.5 * dt * dt * (m.G_t * rate);
    v += dt * 4.0 * F(0) / p.mass_kg + 0.5 * dt * dt * 4.0 * rate(0) / p.mass_kg;
    t += dt;
  }
  Eigen::Vector4d force() const { return F0 + rate * t; }
  Eigen::Matrix<double, 5, 1> measure(const TransformedModel& m) const {
    Eigen::Matrix<double, 5, 1> y;
    y.head<4>() = m.W * omega_t;
    y(4) = v;
    return y;
  }
};

}  // namespace

TEST(ForceModelIrw, DesignStableWithPositiveDefiniteCovariance) {
  Fixture f;
  for (double Ts : {0.001, 0.01, 0.05}) {
    const TireForceEstimator kf(f.open, f.locked, f.p, irw_tuning(), Ts);
    EXPECT_EQ(kf.force_model(), ForceModel::integrated_random_walk);
    for (bool locked : {false, true}) {
      const EstimatorDesign& d = kf.design(locked);
      EXPECT_EQ(d.A.rows(), locked ? kLockedNsIrw : kOpenNsIrw);
      EXPECT_LT(d.spectral_radius, 1.0);
      const double abscissa = difflock::linalg::spectral_abscissa(d.A - d.L * d.C);
      EXPECT_LT(abscissa, 0.0);
      EXPECT_NEAR(difflock::linalg::spectral_radius(d.Phi), std::exp(abscissa * Ts), 1e-9);
    }
    EXPECT_TRUE(
        (covariance_ok<kOpenNsIrw>(kf.covariance_open_irw(), kCovarianceSymmetryTolerance)));
    EXPECT_TRUE(
        (covariance_ok<kLockedNsIrw>(kf.covariance_locked_irw(), kCovarianceSymmetryTolerance)));
    // The random-walk storage stays unused (zero) with this model.
    EXPECT_EQ(kf.covariance_open().cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(ForceModelIrw, RampErrorZeroWhereRandomWalkLagsByItsClosedForm) {
  Fixture f;
  const TireForceEstimator rw0(f.open, f.locked, f.p, EstimatorTuning{}, kTs);
  const TireForceEstimator irw0(f.open, f.locked, f.p, irw_tuning(), kTs);
  // Closed form of the random walk's steady ramp error: the force rate a enters the error
  // dynamics ė = (A − L C) e + w as w = [0; 0; a] (ω̃, v, F̃ blocks), so e = −(A − L C)⁻¹ w.
  const EstimatorDesign& d = rw0.design(false);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(9);
  const RampTruth proto;
  w.tail<4>() = proto.rate;
  const Eigen::VectorXd e_rw_closed = -(d.A - d.L * d.C).partialPivLu().solve(w);
  for (const bool irw : {false, true}) {
    TireForceEstimator kf = irw ? irw0 : rw0;
    RampTruth x;
    Eigen::Matrix<double, 5, 1> u;
    u << 1500.0, 0.0, 400.0, 0.0, 100.0;
    kf.update(x.measure(f.open), u, 0.0, false);
    for (int k = 0; k < 600; ++k) {  // 6 s: tens of the filter's time constants
      x.step(f.p, f.open, u, kTs);
      kf.update(x.measure(f.open), u, 0.0, false);
    }
    const Eigen::Vector4d err = kf.estimate().force - x.force();
    for (int i = 0; i < 4; ++i) {
      if (!irw) {
        // The discrete filter with first-order hold meets a quadratic ω̃ within a period,
        // so it is within 2 % of the continuous closed form.
        // (e is truth − estimate.)
        EXPECT_NEAR(err(i), -e_rw_closed(5 + i), 0.02 * std::abs(e_rw_closed(5 + i))) << i;
        EXPECT_GT(std::abs(e_rw_closed(5 + i)), 0.01 * std::abs(proto.rate(i))) << i;
      } else {
        // Zero in the continuous limit; what is left is the hold's O(Ts²) mismatch.
        EXPECT_LT(std::abs(err(i)), 0.01 * std::abs(e_rw_closed(5 + i))) << i;
      }
    }
    if (irw) {
      EXPECT_LT((kf.estimate().force_rate_Nps - proto.rate).cwiseAbs().maxCoeff(),
                0.01 * proto.rate.cwiseAbs().maxCoeff());
    }
  }
}

TEST(ForceModelIrw, VanishingRateNoiseTendsToTheRandomWalk) {
  Fixture f;
  const TireForceEstimator rw(f.open, f.locked, f.p, EstimatorTuning{}, kTs);
  double previous = 1e300;
  for (double q : {1e8, 1e4, 1.0}) {
    EstimatorTuning t = irw_tuning();
    t.q_force_rate = {q, q, q, q};
    const TireForceEstimator irw(f.open, f.locked, f.p, t, kTs);
    const Eigen::MatrixXd diff = irw.design(false).Phi.topLeftCorner(9, 9) - rw.design(false).Phi;
    const double rel = diff.cwiseAbs().maxCoeff() / rw.design(false).Phi.cwiseAbs().maxCoeff();
    EXPECT_LT(rel, previous) << q;  // monotone towards the thesis observer
    previous = rel;
  }
  EXPECT_LT(previous, 1e-2);
}

TEST(ForceModelIrw, WarmSwitchCarriesForcesAndRates) {
  Fixture f;
  TireForceEstimator kf(f.open, f.locked, f.p, irw_tuning(), kTs);
  // No inter-axle difference at all (ω_ia, F_ia and its rate 0, brakes balanced between the
  // axles), so the open samples are consistent with the locked model too.
  RampTruth x;
  x.omega_t(1) = 0.0;
  x.F0(1) = 0.0;
  x.rate(1) = 0.0;
  Eigen::Matrix<double, 5, 1> u;
  u << 1500.0, 0.0, 400.0, 0.0, 400.0;
  kf.update(x.measure(f.open), u, 0.0, false);
  for (int k = 0; k < 400; ++k) {
    x.step(f.p, f.open, u, kTs);
    kf.update(x.measure(f.open), u, 0.0, false);
  }
  // IA reported locked: the sample stays consistent with the locked model (no inter-axle
  // difference), so the carried forces and rates are right at once: within 1 % of the
  // largest force and 5 % of the largest rate of the truth after the switching update.
  x.step(f.p, f.open, u, kTs);
  EXPECT_EQ(kf.update(x.measure(f.open), u, 0.0, true), EstimatorStatus::switched);
  const TireForceEstimate after = kf.estimate();
  EXPECT_EQ(after.force(1), 0.0);
  EXPECT_EQ(after.force_rate_Nps(1), 0.0);
  for (int j : {0, 2, 3}) {
    EXPECT_NEAR(after.force(j), x.force()(j), 0.01 * 9000.0) << j;
    EXPECT_NEAR(after.force_rate_Nps(j), x.rate(j), 0.05 * 6000.0) << j;
  }
  x.step(f.p, f.open, u, kTs);
  EXPECT_EQ(kf.update(x.measure(f.open), u, 0.0, false), EstimatorStatus::switched);
  EXPECT_NEAR(kf.estimate().force(1), 0.0, 1.0);  // F_ia appended at zero (the truth)
  for (int j : {0, 2, 3}) {
    EXPECT_NEAR(kf.estimate().force(j), x.force()(j), 0.01 * 9000.0) << j;
    EXPECT_NEAR(kf.estimate().force_rate_Nps(j), x.rate(j), 0.05 * 6000.0) << j;
  }
}

TEST(ForceModelIrw, UpdateIsAllocationFree) {
  Fixture f;
  TireForceEstimator kf(f.open, f.locked, f.p, irw_tuning(), kTs);
  const TireForceEstimator from_cal(kf.calibration(), f.p.mass_kg, f.p.gravity_mps2);
  RampTruth x;
  Eigen::Matrix<double, 5, 1> u;
  u << 1500.0, 0.0, 400.0, 0.0, 100.0;
  // The truth uses the dynamic-size model: its samples are made before counting.
  std::vector<Eigen::Matrix<double, 5, 1>> ys(1000);
  for (auto& y : ys) {
    x.step(f.p, f.open, u, kTs);
    y = x.measure(f.open);
  }
  ASSERT_TRUE(difflock::test::allocation_counting_active());
  difflock::test::AllocationCounter counter;
  TireForceEstimator run = from_cal;  // the run-time constructor's copy
  for (int k = 0; k < 1000; ++k) {
    Eigen::Matrix<double, 5, 1> y = ys[static_cast<std::size_t>(k)];
    if (k == 500) y(1) = std::nan("");
    const EstimatorStatus s = run.update(y, u, 0.05, (k / 100) % 2 == 1);
    if (k == 500) {
      EXPECT_EQ(s, EstimatorStatus::held);
    }
  }
  run.reset();
  run.update(ys[0], u, 0.05, false);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_TRUE(run.estimate().force.allFinite());
}

TEST(ForceModelIrw, CalibrationConstructorMatchesDesignBitForBit) {
  Fixture f;
  TireForceEstimator designed(f.open, f.locked, f.p, irw_tuning(), kTs);
  TireForceEstimator rebuilt(designed.calibration(), f.p.mass_kg, f.p.gravity_mps2);
  EXPECT_EQ(rebuilt.force_model(), ForceModel::integrated_random_walk);
  RampTruth x;
  Eigen::Matrix<double, 5, 1> u;
  u << 1500.0, 0.0, 400.0, 0.0, 100.0;
  for (int k = 0; k < 300; ++k) {
    x.step(f.p, f.open, u, kTs);
    designed.update(x.measure(f.open), u, 0.0, k > 150);
    rebuilt.update(x.measure(f.open), u, 0.0, k > 150);
    ASSERT_EQ(designed.estimate().force, rebuilt.estimate().force) << k;
  }
}

TEST(ForceModelIrw, ConfigKeysValidatedAndNamed) {
  using difflock::ConfigDocument;
  using difflock::ConfigTable;
  using difflock::parse_config_string;
  const ConfigDocument ok = parse_config_string(
      "force_model = \"integrated_random_walk\"\nq_force_rate = [1e7, 1e10, 1e10, 2e10]\n", "<e>");
  const EstimatorTuning t = from_config(ConfigTable(ok));
  EXPECT_EQ(t.force_model, ForceModel::integrated_random_walk);
  EXPECT_DOUBLE_EQ(t.q_force_rate[3], 2e10);
  EXPECT_EQ(from_config(ConfigTable(parse_config_string("", "<e>"))).force_model,
            ForceModel::random_walk);  // the thesis by default
  for (const auto& [bad, key] :
       {std::pair{"force_model = \"random_walks\"\n", "force_model"},
        std::pair{"q_force_rate = [1e7, 1e10, 0.5, 1e10]\n", "q_force_rate"},
        std::pair{"q_force_rate = [1e7, 1e10, 1e17, 1e10]\n", "q_force_rate"},
        std::pair{"q_force_rate = [1e7, 1e10]\n", "q_force_rate"}}) {
    try {
      (void)from_config(ConfigTable(parse_config_string(bad, "<e>")));
      ADD_FAILURE() << "accepted " << bad;
    } catch (const difflock::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  toml::table out;
  to_config(t, out);
  ConfigDocument doc;
  doc.root = out;
  doc.file = "<e>";
  const EstimatorTuning back = from_config(ConfigTable(doc));
  EXPECT_EQ(back.force_model, ForceModel::integrated_random_walk);
  EXPECT_EQ(back.q_force_rate, t.q_force_rate);
}

// force_tracking against closed forms: a sine delayed by d has lag d and RMS error
// √2·|sin(π f d)|·amplitude (mean of (sin(a − φ) − sin a)² = 2 sin²(φ/2)); a leading estimate
// has lag 0; bad arguments throw.
TEST(ForceTracking, DelayedSineClosedForm) {
  const double dt = 0.01, f = 0.7, amp = 3000.0;
  for (double d : {0.0, 0.03, 0.047, 0.12}) {
    std::vector<std::vector<double>> truth(1), est(1);
    for (int k = 0; k < 20000; ++k) {
      const double t = k * dt;
      truth[0].push_back(amp * std::sin(2.0 * std::numbers::pi * f * t));
      est[0].push_back(amp * std::sin(2.0 * std::numbers::pi * f * (t - d)));
    }
    const ForceTracking r = force_tracking(truth, est, dt, 0.3);
    // The parabola through the correlation's three best samples: within 0.5 ms of d.
    EXPECT_NEAR(r.lag_s, d, 5e-4) << d;
    EXPECT_NEAR(r.rms_error_N, std::sqrt(2.0) * std::abs(std::sin(std::numbers::pi * f * d)) * amp,
                2e-3 * amp)
        << d;
    EXPECT_GT(r.correlation, 0.99);
    if (d > 0.0) {
      const ForceTracking lead = force_tracking(est, truth, dt, 0.3);  // roles swapped
      EXPECT_EQ(lead.lag_s, 0.0) << d;
    }
  }
  const std::vector<std::vector<double>> one{{1.0, 2.0, 3.0}}, two{{1.0, 2.0}};
  EXPECT_THROW(force_tracking(one, two, 0.01, 0.0), std::invalid_argument);
  EXPECT_THROW(force_tracking(one, one, 0.01, 0.02), std::invalid_argument);  // > half
  EXPECT_THROW(force_tracking(one, one, 0.0, 0.0), std::invalid_argument);
}
