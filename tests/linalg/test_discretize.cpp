// ZOH discretization against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "difflock/linalg/discretize.hpp"

namespace {

using difflock::linalg::c2d;
using Eigen::MatrixXd;

constexpr double kTol = 1e-14;  // relative, a few units of rounding

TEST(C2d, ZeroAGivesIdentityAndTsB) {
  // Thesis (3.54)-(3.55): Ã = 0 ⇒ A_d = I, B_d = Ts·B̃.
  const MatrixXd A = MatrixXd::Zero(4, 4);
  const MatrixXd B{{1.0, -2.0, 0.5, 0.0, 3.0},
                   {0.0, 1.5, -1.0, 2.0, 0.0},
                   {-0.5, 0.0, 0.0, 1.0, 1.0},
                   {2.0, 1.0, -3.0, 0.0, -1.0}};
  const double Ts = 0.01;
  const auto d = c2d(A, B, Ts);
  EXPECT_LE((d.Ad - MatrixXd::Identity(4, 4)).cwiseAbs().maxCoeff(), kTol);
  EXPECT_LE((d.Bd - Ts * B).cwiseAbs().maxCoeff(), kTol * B.cwiseAbs().maxCoeff() * Ts);
}

TEST(C2d, DoubleIntegrator) {
  const MatrixXd A{{0.0, 1.0}, {0.0, 0.0}};
  const MatrixXd B{{0.0}, {1.0}};
  const double T = 0.3;
  const auto d = c2d(A, B, T);
  const MatrixXd Ad{{1.0, T}, {0.0, 1.0}};
  const MatrixXd Bd{{T * T / 2.0}, {T}};
  EXPECT_LE((d.Ad - Ad).cwiseAbs().maxCoeff(), kTol);
  EXPECT_LE((d.Bd - Bd).cwiseAbs().maxCoeff(), kTol);
}

TEST(C2d, Scalar) {
  for (const double a : {-50.0, -2.0, -1e-9, 0.7, 5.0}) {
    const double b = 1.3, T = 0.05;
    const auto d = c2d(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), T);
    const double ad = std::exp(a * T);
    const double bd = std::expm1(a * T) / a * b;  // (e^{aT} − 1)/a · b, accurate near a = 0
    EXPECT_NEAR(d.Ad(0, 0), ad, kTol * ad) << a;
    EXPECT_NEAR(d.Bd(0, 0), bd, 4 * kTol * std::abs(bd)) << a;
  }
}

TEST(C2d, HarmonicOscillator) {
  // ẍ = −w² x + u: Ad is a rotation-like matrix, Bd = [(1 − cos wT)/w², sin(wT)/w].
  const double w = 3.0, T = 0.2;
  const MatrixXd A{{0.0, 1.0}, {-w * w, 0.0}};
  const MatrixXd B{{0.0}, {1.0}};
  const auto d = c2d(A, B, T);
  const double c = std::cos(w * T), s = std::sin(w * T);
  const MatrixXd Ad{{c, s / w}, {-w * s, c}};
  const MatrixXd Bd{{(1.0 - c) / (w * w)}, {s / w}};
  EXPECT_LE((d.Ad - Ad).cwiseAbs().maxCoeff(), 10 * kTol);
  EXPECT_LE((d.Bd - Bd).cwiseAbs().maxCoeff(), 10 * kTol);
}

TEST(C2d, SemigroupProperty) {
  // Two steps of Ts equal one step of 2·Ts: Ad(2T) = Ad(T)², Bd(2T) = Ad(T) Bd(T) + Bd(T).
  const MatrixXd A{{-1.0, 2.0, 0.0}, {-2.0, -0.5, 1.0}, {0.3, 0.0, -4.0}};
  const MatrixXd B{{1.0, 0.0}, {0.0, 2.0}, {-1.0, 1.0}};
  const auto one = c2d(A, B, 0.1);
  const auto two = c2d(A, B, 0.2);
  EXPECT_LE((two.Ad - one.Ad * one.Ad).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE((two.Bd - (one.Ad * one.Bd + one.Bd)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(C2d, RejectsBadInput) {
  const MatrixXd A = MatrixXd::Identity(2, 2);
  const MatrixXd B = MatrixXd::Ones(2, 1);
  EXPECT_THROW(c2d(A, B, 0.0), std::invalid_argument);
  EXPECT_THROW(c2d(A, B, -0.01), std::invalid_argument);
  EXPECT_THROW(c2d(A, B, std::nan("")), std::invalid_argument);
  EXPECT_THROW(c2d(MatrixXd::Ones(2, 3), B, 0.01), std::invalid_argument);
  EXPECT_THROW(c2d(A, MatrixXd::Ones(3, 1), 0.01), std::invalid_argument);
  MatrixXd An = A;
  An(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(c2d(An, B, 0.01), std::invalid_argument);
}

}  // namespace
