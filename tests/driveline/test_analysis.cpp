// Coupling ratios (2.17)/(2.19) from the derived B vs the closed forms; observability
// ranks (3.14)-(3.16) and the null direction (3.17).

#include <gtest/gtest.h>

#include <cmath>

#include "difflock/driveline/analysis.hpp"

namespace dl = difflock::driveline;

TEST(Coupling, MatchesClosedForms2_17And2_19) {
  const auto topo = dl::builtin_layout("6x4");
  for (double k : dl::log_grid(1e-3, 1e4, 29)) {
    const auto c = dl::coupling_at(topo, k);
    // With J_e^eqv = k J_w the closed forms depend on k only.
    const double open = -k / (3 * k + 16);   // (2.17)
    const double beta = -(k + 2) / (k + 6);  // (2.19)
    const double delta = 2.0 / (k + 6);      // (2.19)
    EXPECT_NEAR(c.open_ratio, open, 1e-12 * std::max(1e-3, std::abs(open))) << k;
    EXPECT_NEAR(c.locked_beta_ratio, beta, 1e-12) << k;
    EXPECT_NEAR(c.locked_delta_ratio, delta, 1e-12) << k;
    EXPECT_DOUBLE_EQ(c.k, k);
  }
  // Independent of J_w and r for a fixed k.
  const auto a = dl::coupling_at(topo, 5.0, {1.0, 10.0, 0.3});
  const auto b = dl::coupling_at(topo, 5.0, {1.0, 90.0, 0.7});
  EXPECT_NEAR(a.open_ratio, b.open_ratio, 1e-13);
  EXPECT_NEAR(a.locked_delta_ratio, b.locked_delta_ratio, 1e-13);
}

TEST(Coupling, OpenRatioLimits) {
  const auto topo = dl::builtin_layout("6x4");
  EXPECT_LT(std::abs(dl::coupling_at(topo, 1e-8).open_ratio), 1e-9);     // -> 0 as k -> 0
  EXPECT_NEAR(dl::coupling_at(topo, 1e9).open_ratio, -1.0 / 3.0, 1e-8);  // |.| -> 1/3
  // Monotone in magnitude on the Fig. 2.10 grid, always below 1/3.
  double prev = 0.0;
  for (const auto& c : dl::coupling_curves(topo, dl::log_grid(1e-2, 1e3, 51))) {
    EXPECT_GT(std::abs(c.open_ratio), prev);
    EXPECT_LT(std::abs(c.open_ratio), 1.0 / 3.0);
    prev = std::abs(c.open_ratio);
  }
}

TEST(Coupling, NeedsSixByFourShape) {
  EXPECT_THROW((void)dl::coupling_at(dl::builtin_layout("4x2"), 1.0), difflock::InputError);
  EXPECT_THROW((void)dl::coupling_at(dl::builtin_layout("6x4"), 0.0), difflock::InputError);
  // The 6x6 and 8x8 contain the 6x4 tandem, but wheel 1's axle is not alone under the
  // root, so the ratios differ from the 6x4's; the function still works on them.
  EXPECT_NO_THROW((void)dl::coupling_at(dl::builtin_layout("8x8"), 1.0));
  EXPECT_THROW((void)dl::log_grid(1.0, 0.5, 3), difflock::InputError);
}

TEST(Observability, RanksAndNullVector3_17) {
  const auto topo = dl::builtin_layout("6x4");
  for (const dl::ModelParams& p :
       {dl::ModelParams{}, dl::ModelParams{3.0, 80.0, 0.45}, dl::ModelParams{200.0, 20.0, 0.6}}) {
    const auto open = dl::wheel_force_observability(dl::derive_model(topo, {}, p));
    EXPECT_EQ(open.rank, 8);
    EXPECT_EQ(open.null_space.cols(), 0);
    EXPECT_EQ(open.O.rows(), 32);
    // (3.13): only C and C A_aug are non-zero.
    EXPECT_EQ(open.O.bottomRows(24).norm(), 0.0);

    const auto locked =
        dl::wheel_force_observability(dl::derive_model(topo, dl::parse_locks(topo, "ia"), p));
    EXPECT_EQ(locked.rank, 7);
    ASSERT_EQ(locked.null_space.cols(), 1);
    Eigen::VectorXd expect(8);
    expect << 0, 0, 0, 0, 0.5, 0.5, -0.5, -0.5;  // (3.17), unit length
    EXPECT_LT((locked.null_space.col(0) - expect).norm(), 1e-12);
    EXPECT_LT((locked.O * locked.null_space).norm(), 1e-12 * locked.O.norm());
  }
}

TEST(Observability, OtherLayoutsLoseOneDirectionPerLock) {
  // Each locked differential hides the split of force between its two branches.
  for (const auto& name : dl::builtin_layout_names()) {
    const auto topo = dl::builtin_layout(name);
    const int n = topo.n_wheels();
    EXPECT_EQ(dl::wheel_force_observability(dl::derive_model(topo, {}, {})).rank, 2 * n) << name;
    EXPECT_EQ(
        dl::wheel_force_observability(dl::derive_model(topo, dl::LockSet::all(topo), {})).rank,
        n + 1)
        << name;
  }
}
