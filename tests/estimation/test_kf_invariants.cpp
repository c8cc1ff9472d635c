// Property tests of the tire-force estimator's invariants (issue 7 item 3), fixed seeds.
//
// The filter is steady-state (constant gain), so its error covariance is the constant P of
// the filter CARE; what can go wrong is the design (P not symmetric PD for some tuning)
// and the run-time state (overflow, unbounded growth). Cases:
//  - 150 random tunings (noise intensities over 4–6 decades, Ts 1–50 ms, mass and inertias
//    ±50 %): P of both configurations symmetric to kCovarianceSymmetryTolerance, positive
//    definite by an independent eigenvalue check (λ_min > 0, and λ_min/λ_max above 1e-14,
//    i.e. far from singular in double precision), the CARE residual below the solver's
//    own acceptance bound, and L = P Cᵀ Rn⁻¹;
//  - 12 random sequences of 5 000 ticks with large innovations (jumps of ±100 rad/s, ±10
//    m/s, torques to 1e5 N m) in one configuration: the estimate stays finite and within
//    the bounded-input bound ‖x_k‖∞ ≤ max_j‖Φʲ‖∞‖x_0‖∞ + Σ_j‖Φʲ‖∞ (‖Γ_u‖∞ U + (‖Γ_0‖∞ +
//    ‖Γ_1‖∞) Y) computed from the design matrices (U, Y the largest input magnitudes);
//  - 12 sequences of 5 000 ticks with random IA switching and hostile samples (NaN, inf,
//    1e300, DBL_MAX): the estimate is finite after every tick, a hostile y or u sample is
//    held and every other sample is used (a huge accepted one once wedged the filter:
//    every later update overflowed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "difflock/estimation/model.hpp"
#include "difflock/estimation/tire_force_kf.hpp"
#include "difflock/linalg/care.hpp"
#include "difflock/linalg/spectrum.hpp"
#include "difflock/test/random_inputs.hpp"

using namespace difflock::estimation;

namespace {

using difflock::test::log_uniform;
using difflock::test::uniform;

struct RandomDesign {
  VehicleParams p;
  EstimatorTuning t;
  double Ts = 0.01;
};

RandomDesign random_design(std::mt19937_64& rng) {
  RandomDesign d;
  d.p.mass_kg *= uniform(rng, 0.5, 1.5);
  d.p.J_e_kgm2 *= uniform(rng, 0.5, 1.5);
  d.p.J_w_kgm2 *= uniform(rng, 0.5, 1.5);
  for (double& q : d.t.q_omega)
    q = log_uniform(rng, 1e-3, 1e2);
  d.t.q_speed = log_uniform(rng, 1e-3, 1e1);
  for (double& q : d.t.q_force)
    q = log_uniform(rng, 1e3, 1e9);
  for (double& r : d.t.r_wheel)
    r = log_uniform(rng, 1e-4, 1.0);
  d.t.r_speed = log_uniform(rng, 1e-5, 1e-1);
  d.Ts = log_uniform(rng, 1e-3, 5e-2);
  return d;
}

struct PowerNorms {
  double peak = 0.0;  ///< max_j ‖Φʲ‖∞
  double sum = 0.0;   ///< Σ_j ‖Φʲ‖∞
  bool converged = false;
};

/// Summed until the terms are negligible (1e-16 of the sum; the rest of the series is then
/// far below the 1e-9 slack of the bound check).
PowerNorms power_norms(const Eigen::MatrixXd& Phi) {
  Eigen::MatrixXd Pk = Eigen::MatrixXd::Identity(Phi.rows(), Phi.cols());
  PowerNorms r;
  for (int j = 0; j < 5'000'000; ++j) {
    const double n = Pk.cwiseAbs().rowwise().sum().maxCoeff();
    r.peak = std::max(r.peak, n);
    r.sum += n;
    if (n < 1e-16 * r.sum) {
      r.converged = true;
      break;
    }
    Pk = Phi * Pk;
  }
  return r;
}

double inf_norm(const Eigen::MatrixXd& M) {
  return M.cwiseAbs().rowwise().sum().maxCoeff();
}

}  // namespace

TEST(KfInvariants, CovarianceSymmetricPositiveDefiniteForRandomTunings) {
  constexpr int kDesigns = 150;
  std::mt19937_64 rng(99173);
  double worst_sym = 0.0;
  double worst_ratio = 1.0;
  for (int n = 0; n < kDesigns; ++n) {
    const RandomDesign rd = random_design(rng);
    const auto open = derived_six_by_four_model(rd.p, false);
    const auto locked = derived_six_by_four_model(rd.p, true);
    const TireForceEstimator kf(open, locked, rd.p, rd.t, rd.Ts);
    ASSERT_TRUE((covariance_ok<TireForceEstimator::kOpenNs>(kf.covariance_open(),
                                                            kCovarianceSymmetryTolerance)));
    ASSERT_TRUE((covariance_ok<TireForceEstimator::kLockedNs>(kf.covariance_locked(),
                                                              kCovarianceSymmetryTolerance)));
    for (bool ia_locked : {false, true}) {
      const EstimatorDesign& d = kf.design(ia_locked);
      const Eigen::MatrixXd& P = d.P;
      const double scale = P.cwiseAbs().maxCoeff();
      const double sym = (P - P.transpose()).cwiseAbs().maxCoeff() / scale;
      worst_sym = std::max(worst_sym, sym);
      ASSERT_LE(sym, kCovarianceSymmetryTolerance) << n;
      const Eigen::VectorXd eig =
          difflock::linalg::symmetric_eigenvalues(0.5 * (P + P.transpose()));
      const double lmin = eig.minCoeff();
      const double lmax = eig.maxCoeff();
      ASSERT_GT(lmin, 0.0) << n;
      worst_ratio = std::min(worst_ratio, lmin / lmax);
      ASSERT_GT(lmin / lmax, 1e-14) << n;
      // P solves the filter CARE (the dual: Aᵀ, Cᵀ) to the solver's acceptance bound.
      const double res =
          difflock::linalg::care_relative_residual(d.A.transpose(), d.C.transpose(), d.Qn, d.Rn, P);
      ASSERT_LE(res, difflock::linalg::kCareResidualTolerance) << n;
      const Eigen::MatrixXd L = P * d.C.transpose() * d.Rn.inverse();
      ASSERT_LE((L - d.L).cwiseAbs().maxCoeff(), 1e-9 * L.cwiseAbs().maxCoeff()) << n;
      ASSERT_LT(d.spectral_radius, 1.0);
    }
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", worst_sym);
  RecordProperty("worst_relative_asymmetry", buf);
  std::snprintf(buf, sizeof buf, "%.3g", worst_ratio);
  RecordProperty("worst_lmin_over_lmax", buf);
}

TEST(KfInvariants, LongSequencesWithLargeInnovationsStayBounded) {
  constexpr int kSequences = 12;
  constexpr int kTicks = 5000;
  std::mt19937_64 rng(5150);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int s = 0; s < kSequences; ++s) {
    const RandomDesign rd = random_design(rng);
    const auto open = derived_six_by_four_model(rd.p, false);
    const auto locked = derived_six_by_four_model(rd.p, true);
    TireForceEstimator kf(open, locked, rd.p, rd.t, rd.Ts);
    const bool ia_locked = s % 2 == 1;
    const EstimatorDesign& d = kf.design(ia_locked);

    double U = 0.0;  // largest |known input| (torques, g sin α)
    double Y = 0.0;  // largest |measurement|
    double x0 = 0.0;
    double largest = 0.0;
    double v = uniform(rng, 0.0, 20.0);
    for (int k = 0; k < kTicks; ++k) {
      Eigen::Matrix<double, 5, 1> y, u;
      for (int w = 0; w < 4; ++w) {
        y(w) = v / rd.p.wheel_radius_m + 2.0 * normal(rng);
        if (uniform(rng, 0.0, 1.0) < 0.02) y(w) += 100.0 * normal(rng);  // large innovation
      }
      v = std::clamp(v + 0.01 * normal(rng), 0.0, 30.0);
      y(4) = v + (uniform(rng, 0.0, 1.0) < 0.02 ? 10.0 * normal(rng) : 0.05 * normal(rng));
      u(0) = uniform(rng, 0.0, 2e4);
      for (int b = 1; b < 5; ++b)
        u(b) = uniform(rng, 0.0, 1.0) < 0.05 ? uniform(rng, 0.0, 1e5) : uniform(rng, 0.0, 2e4);
      const double grade = uniform(rng, -0.3, 0.3);
      const EstimatorStatus st = kf.update(y, u, grade, ia_locked);
      ASSERT_NE(st, EstimatorStatus::held);
      U = std::max({U, u.cwiseAbs().maxCoeff(), rd.p.gravity_mps2});
      Y = std::max(Y, y.cwiseAbs().maxCoeff());
      const TireForceEstimate& e = kf.estimate();
      ASSERT_TRUE(e.omega.allFinite() && e.force.allFinite() && std::isfinite(e.speed_mps));
      const double xk = std::max(
          {e.omega.cwiseAbs().maxCoeff(), e.force.cwiseAbs().maxCoeff(), std::abs(e.speed_mps)});
      if (k == 0) x0 = xk;
      largest = std::max(largest, xk);
    }
    const PowerNorms pn = power_norms(d.Phi);
    ASSERT_TRUE(pn.converged) << "sequence " << s;
    const double bound =
        pn.peak * x0 +
        pn.sum * (inf_norm(d.Gamma_u) * U + (inf_norm(d.Gamma_y0) + inf_norm(d.Gamma_y1)) * Y);
    EXPECT_LE(largest, bound * (1.0 + 1e-9)) << "sequence " << s;
    EXPECT_GT(largest, 0.0);
  }
}

TEST(KfInvariants, SwitchingAndHostileSamplesKeepTheEstimateFinite) {
  constexpr int kSequences = 12;
  constexpr int kTicks = 5000;
  std::mt19937_64 rng(6160);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr double big = std::numeric_limits<double>::max();
  const double hostile[] = {std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::infinity(),
                            1e300,
                            -1e300,
                            big,
                            -big};
  int held = 0;
  for (int s = 0; s < kSequences; ++s) {
    const RandomDesign rd = random_design(rng);
    const auto open = derived_six_by_four_model(rd.p, false);
    const auto locked = derived_six_by_four_model(rd.p, true);
    TireForceEstimator kf(open, locked, rd.p, rd.t, rd.Ts);
    bool ia_locked = false;
    for (int k = 0; k < kTicks; ++k) {
      if (uniform(rng, 0.0, 1.0) < 0.01) ia_locked = !ia_locked;
      if (uniform(rng, 0.0, 1.0) < 0.001) kf.reset();
      Eigen::Matrix<double, 5, 1> y, u;
      for (int w = 0; w < 4; ++w)
        y(w) =
            20.0 + 5.0 * normal(rng) + (uniform(rng, 0.0, 1.0) < 0.02 ? 100.0 * normal(rng) : 0.0);
      y(4) = 10.0 + normal(rng);
      u(0) = uniform(rng, 0.0, 2e4);
      for (int b = 1; b < 5; ++b)
        u(b) = uniform(rng, 0.0, 2e4);
      double grade = uniform(rng, -0.3, 0.3);
      bool bad = false;  // a y or u sample that must be held
      if (uniform(rng, 0.0, 1.0) < 0.01) {
        const double h = hostile[std::uniform_int_distribution<int>(0, 5)(rng)];
        switch (std::uniform_int_distribution<int>(0, 2)(rng)) {
          case 0:
            y(std::uniform_int_distribution<int>(0, 4)(rng)) = h;
            break;
          case 1:
            u(std::uniform_int_distribution<int>(0, 4)(rng)) = h;
            break;
          default:
            grade = h;  // only its sine enters: finite values are usable
            break;
        }
        bad = !std::isfinite(grade) || !y.allFinite() || !u.allFinite() ||
              y.cwiseAbs().maxCoeff() > kEstimatorMaxMagnitude ||
              u.cwiseAbs().maxCoeff() > kEstimatorMaxMagnitude;
      }
      const EstimatorStatus st = kf.update(y, u, grade, ia_locked);
      if (st == EstimatorStatus::held) ++held;
      ASSERT_EQ(st == EstimatorStatus::held, bad) << "sequence " << s << " tick " << k;
      const TireForceEstimate& e = kf.estimate();
      ASSERT_TRUE(e.omega.allFinite() && e.force.allFinite() && std::isfinite(e.speed_mps) &&
                  std::isfinite(e.accel_mps2))
          << "sequence " << s << " tick " << k;
    }
  }
  EXPECT_GT(held, 100);  // the hostile samples were there and held (most of them)
}
