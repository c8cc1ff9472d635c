// Transformed 6x4 model against the thesis's wheel-coordinate closed forms (2.11)/(2.12)
// mapped through T (2.13): B̃ = T B, G̃ = T G T⁻¹ (forces transformed by the same T, (3.19)).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "difflock/estimation/model.hpp"

using difflock::estimation::six_by_four_model;
using difflock::estimation::VehicleParams;

namespace {

constexpr double kTol = 1e-12;

Eigen::Matrix4d thesis_T() {
  Eigen::Matrix4d T;
  T << 0.25, 0.25, 0.25, 0.25, 0.5, 0.5, -0.5, -0.5, 1, -1, 0, 0, 0, 0, 1, -1;
  return T;
}

// (2.11): all open, wheel coordinates.
void open_wheel_model(const VehicleParams& p, Eigen::Matrix<double, 4, 5>& B, Eigen::Matrix4d& G) {
  const double Je = p.J_e_kgm2, Jw = p.J_w_kgm2, Na = p.N_ia, Nw = p.N_iw, r = p.wheel_radius_m;
  const double E = Je * Na * Na * Nw * Nw;
  const double a = Na * Nw / (E + 4 * Jw);
  const double b = E / (4 * Jw * (E + 4 * Jw));
  const double g = -(3 * E + 16 * Jw) / (4 * Jw * (E + 4 * Jw));
  for (int i = 0; i < 4; ++i) {
    B(i, 0) = a;
    for (int j = 0; j < 4; ++j) {
      B(i, j + 1) = i == j ? g : b;
      G(i, j) = r * (i == j ? g : b);
    }
  }
}

// (2.12): IA locked.
void locked_wheel_model(const VehicleParams& p, Eigen::Matrix<double, 4, 5>& B,
                        Eigen::Matrix4d& G) {
  const double Je = p.J_e_kgm2, Jw = p.J_w_kgm2, Na = p.N_ia, Nw = p.N_iw, r = p.wheel_radius_m;
  const double E = Je * Na * Na * Nw * Nw;
  const double a = Na * Nw / (E + 4 * Jw);
  const double b = (E + 2 * Jw) / (2 * Jw * (E + 4 * Jw));
  const double g = -(E + 6 * Jw) / (2 * Jw * (E + 4 * Jw));
  const double d = -1.0 / (E + 4 * Jw);
  Eigen::Matrix4d M;
  M << g, b, d, d, b, g, d, d, d, d, g, b, d, d, b, g;
  B.col(0).setConstant(a);
  B.rightCols(4) = M;
  G = r * M;
}

VehicleParams odd_truck() {
  VehicleParams p;
  p.J_e_kgm2 = 13.7;
  p.J_w_kgm2 = 41.0;
  p.N_ia = 1.3;
  p.N_iw = 4.1;
  p.wheel_radius_m = 0.53;
  return p;
}

}  // namespace

TEST(TransformedModel, OpenMatchesThesisThroughT) {
  for (const VehicleParams& p : {VehicleParams{}, odd_truck()}) {
    Eigen::Matrix<double, 4, 5> B;
    Eigen::Matrix4d G;
    open_wheel_model(p, B, G);
    const Eigen::Matrix4d T = thesis_T();
    const auto m = six_by_four_model(p, false);
    EXPECT_LT((m.B_t - T * B).cwiseAbs().maxCoeff(), kTol);
    EXPECT_LT((m.G_t - T * G * T.inverse()).cwiseAbs().maxCoeff(), kTol);
    // G̃ diagonal: −4r/(J_e^eqv + 4J_w), −r/J_w ×3 (DESIGN.md §2).
    const double E = p.J_e_kgm2 * std::pow(p.N_ia * p.N_iw, 2);
    EXPECT_NEAR(m.G_t(0, 0), -4 * p.wheel_radius_m / (E + 4 * p.J_w_kgm2), kTol);
    for (int i = 1; i < 4; ++i)
      EXPECT_NEAR(m.G_t(i, i), -p.wheel_radius_m / p.J_w_kgm2, kTol);
    EXPECT_LT((m.W * m.T - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), kTol);
    // (3.26): wheel speeds from the transformed states.
    Eigen::Matrix4d C;
    C << 1, 0.5, 0.5, 0, 1, 0.5, -0.5, 0, 1, -0.5, 0, 0.5, 1, -0.5, 0, -0.5;
    EXPECT_LT((m.W - C).cwiseAbs().maxCoeff(), kTol);
  }
}

TEST(TransformedModel, LockedMatchesThesisThroughT) {
  for (const VehicleParams& p : {VehicleParams{}, odd_truck()}) {
    Eigen::Matrix<double, 4, 5> B;
    Eigen::Matrix4d G;
    locked_wheel_model(p, B, G);
    const Eigen::Matrix4d T = thesis_T();
    const Eigen::Matrix4d Gt = T * G * T.inverse();
    const Eigen::Matrix<double, 4, 5> Bt = T * B;
    const auto m = six_by_four_model(p, true);
    const int keep[3] = {0, 2, 3};
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT((m.B_t.row(i) - Bt.row(keep[i])).cwiseAbs().maxCoeff(), kTol);
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(m.G_t(i, j), Gt(keep[i], keep[j]), kTol);
      // F_ia does not move any kept state: the unobservable direction (3.17)/(3.18).
      EXPECT_NEAR(Gt(keep[i], 1), 0.0, kTol);
    }
    // The ia row of the locked wheel model is identically zero (ω_ia ≡ 0 is consistent).
    EXPECT_LT(Bt.row(1).cwiseAbs().maxCoeff(), kTol);
    EXPECT_LT(Gt.row(1).cwiseAbs().maxCoeff(), kTol);
    // Wheel speeds from [avg, iwf, iwr] satisfy the IA lock ω1 + ω2 = ω3 + ω4.
    const Eigen::Vector3d x(20.0, 1.3, -0.7);
    const Eigen::Vector4d w = m.W * x;
    EXPECT_NEAR(w(0) + w(1), w(2) + w(3), kTol);
    EXPECT_LT((m.T * w - x).cwiseAbs().maxCoeff(), kTol);
  }
}

TEST(TransformedModel, RejectsBadParameters) {
  VehicleParams p;
  p.J_w_kgm2 = -1.0;
  EXPECT_THROW(six_by_four_model(p, false), std::invalid_argument);
  p = VehicleParams{};
  p.mass_kg = std::nan("");
  EXPECT_THROW(six_by_four_model(p, true), std::invalid_argument);
}

TEST(TransformedModel, DerivedFromTheTreeEqualsClosedForm) {
  for (bool locked : {false, true}) {
    for (const VehicleParams& p : {VehicleParams{}, odd_truck()}) {
      const auto a = six_by_four_model(p, locked);
      const auto b = difflock::estimation::derived_six_by_four_model(p, locked);
      EXPECT_LT((a.B_t - b.B_t).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((a.G_t - b.G_t).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((a.W - b.W).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((a.T - b.T).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}
