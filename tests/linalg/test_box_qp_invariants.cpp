// Property tests of the box QP's run-time contract (issue 7 item 3): whatever the data,
// every exit returns a finite point inside every valid box, and the status says why it
// stopped. With DIFFLOCK_CHECK_INVARIANTS (sanitizer build) the solver also checks this
// itself at every exit (box_qp.hpp check_exit), so these cases exercise that hook too.
//
// Cases (fixed seeds, counts in the loops):
//  - tiny iteration caps (1, 2, 3) on 3 × 6 × 400 = 7 200 random problems of all kinds and
//    conditions up to 1e8: feasible, max_iterations exactly when the cap was used up
//    without optimality, never a worse objective than the start (the active-set method
//    only descends), and when optimal within the cap the same point as an uncapped solve;
//  - warm solver at cap 1 over 3 000 drifting problems: the same properties;
//  - hostile finite data (entries up to DBL_MAX, bounds near the double range: products
//    overflow): 6 000 problems; never NaN, always inside the box, overflow is bad_input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "box_qp_problems.hpp"
#include "difflock/linalg/box_qp.hpp"

using namespace difflock::linalg;
using namespace difflock::linalg::testing;

namespace {

template <int N>
bool inside(const Eigen::Matrix<double, N, 1>& x, const Eigen::Matrix<double, N, 1>& lo,
            const Eigen::Matrix<double, N, 1>& up) {
  for (int i = 0; i < N; ++i) {
    if (!(std::isfinite(x(i)) && lo(i) <= x(i) && x(i) <= up(i))) return false;
  }
  return true;
}

template <int N>
Eigen::Matrix<double, N, 1> clamp_zero(const BoxQpProblem<N>& p) {
  Eigen::Matrix<double, N, 1> x;
  for (int i = 0; i < N; ++i)
    x(i) = std::clamp(0.0, p.lower(i), p.upper(i));
  return x;
}

/// Objective tolerance: rounding of ½xᵀHx + fᵀx relative to the size of its terms.
template <int N>
double objective_tol(const BoxQpProblem<N>& p, const Eigen::Matrix<double, N, 1>& x) {
  const Eigen::Matrix<double, N, 1> ax = x.cwiseAbs();
  return 1e-10 * (0.5 * ax.dot(p.H.cwiseAbs() * ax) + p.f.cwiseAbs().dot(ax) + 1e-300);
}

template <int N>
void capped_cold(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int capped = 0;
  int optimal = 0;
  for (int cap : {1, 2, 3}) {
    BoxQpOptions opt;
    opt.max_iterations = cap;
    for (int kind = 0; kind < kProblemKinds; ++kind) {
      for (int n = 0; n < 400; ++n) {
        const double cond = kConditions[static_cast<std::size_t>(n) % 5];
        const auto p = random_problem<N>(rng, static_cast<ProblemKind>(kind), cond);
        const auto r = solve_box_qp<N>(p.H, p.f, p.lower, p.upper, opt);
        ASSERT_TRUE(inside<N>(r.x, p.lower, p.upper)) << "cap " << cap << " kind " << kind;
        ASSERT_TRUE(r.status == BoxQpStatus::optimal || r.status == BoxQpStatus::max_iterations);
        ASSERT_LE(r.iterations, cap);
        if (r.status == BoxQpStatus::max_iterations) {
          ASSERT_EQ(r.iterations, cap);
          ++capped;
        } else {
          ++optimal;
          const auto full = solve_box_qp<N>(p.H, p.f, p.lower, p.upper);
          ASSERT_EQ(full.status, BoxQpStatus::optimal);
          // Same minimizer (unique for PD H): 1e-6 relative to the box size, which covers
          // cond = 1e8 (the uncapped solve may take a different path to it).
          const double scale = 1.0 + full.x.cwiseAbs().maxCoeff();
          ASSERT_LE((r.x - full.x).cwiseAbs().maxCoeff(), 1e-6 * scale);
        }
        const auto x0 = clamp_zero<N>(p);
        ASSERT_LE(objective<N>(p, r.x), objective<N>(p, x0) + objective_tol<N>(p, x0))
            << "the capped iterate is worse than the start";
      }
    }
  }
  EXPECT_GT(capped, 500);  // the caps really bind
  EXPECT_GT(optimal, 500);
}

template <int N>
void hostile(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  constexpr double big = std::numeric_limits<double>::max();
  const double huge[] = {big, -big, 1e300, -1e300, 1e154, -1e154, 1e-300, 0.0};
  auto pick = [&](double typical) {
    return unit(rng) < 0.3 ? huge[static_cast<std::size_t>(unit(rng) * 8.0) % 8] : typical;
  };
  int bad = 0;
  for (int n = 0; n < 2000; ++n) {
    auto p = random_problem<N>(rng, static_cast<ProblemKind>(n % kProblemKinds), 1e2);
    for (int i = 0; i < N; ++i) {
      p.f(i) = pick(p.f(i));
      double lo = pick(p.lower(i));
      double up = pick(p.upper(i));
      if (lo > up) std::swap(lo, up);
      if (!std::isfinite(lo)) lo = -big;  // only finite data here (a valid box)
      if (!std::isfinite(up)) up = big;
      p.lower(i) = lo;
      p.upper(i) = unit(rng) < 0.2 ? lo : up;
    }
    if (unit(rng) < 0.3) p.H *= huge[static_cast<std::size_t>(unit(rng) * 6.0) % 6];
    const auto r = solve_box_qp<N>(p.H, p.f, p.lower, p.upper);
    ASSERT_TRUE(inside<N>(r.x, p.lower, p.upper)) << n;
    if (r.status == BoxQpStatus::bad_input) ++bad;
  }
  EXPECT_GT(bad, 0);  // overflow does happen on this data and is reported
}

}  // namespace

TEST(BoxQpInvariants, TinyCapIsFeasibleAndReportedN2) {
  capped_cold<2>(71);
}
TEST(BoxQpInvariants, TinyCapIsFeasibleAndReportedN5) {
  capped_cold<5>(72);
}
TEST(BoxQpInvariants, TinyCapIsFeasibleAndReportedN8) {
  capped_cold<8>(73);
}

TEST(BoxQpInvariants, WarmSolverAtCapOneStaysFeasible) {
  std::mt19937_64 rng(74);
  std::normal_distribution<double> normal(0.0, 1.0);
  BoxQpOptions opt;
  opt.max_iterations = 1;
  BoxQpSolver<5> solver(opt);
  auto p = random_problem<5>(rng, ProblemKind::generic, 1e4);
  int capped = 0;
  for (int n = 0; n < 3000; ++n) {
    // Drift the data (as consecutive controller ticks do), with a fresh problem now and then.
    if (n % 100 == 0) p = random_problem<5>(rng, static_cast<ProblemKind>(n / 100 % 6), 1e4);
    for (int i = 0; i < 5; ++i) {
      p.f(i) += 0.3 * std::abs(p.f(i) + 1.0) * normal(rng);
      if (std::isfinite(p.lower(i)) && p.lower(i) < p.upper(i))
        p.lower(i) = std::min(p.upper(i), p.lower(i) + 0.05 * normal(rng));
    }
    const auto& r = solver.solve(p.H, p.f, p.lower, p.upper);
    ASSERT_TRUE(inside<5>(r.x, p.lower, p.upper)) << n;
    ASSERT_TRUE(r.status == BoxQpStatus::optimal || r.status == BoxQpStatus::max_iterations);
    ASSERT_EQ(r.iterations, 1);
    if (r.status == BoxQpStatus::max_iterations) ++capped;
  }
  EXPECT_GT(capped, 0);
}

TEST(BoxQpInvariants, HostileFiniteDataNeverGivesNaNN2) {
  hostile<2>(75);
}
TEST(BoxQpInvariants, HostileFiniteDataNeverGivesNaNN5) {
  hostile<5>(76);
}
TEST(BoxQpInvariants, HostileFiniteDataNeverGivesNaNN8) {
  hostile<8>(77);
}

// The fuzz finding open-nan-brake-tick0 at the QP level: a variable fixed at DBL_MAX (the
// SMC's engine torque in driver_hold mode with an engine maximum of DBL_MAX) against an H
// of order one. H x overflows; the solver used to return NaN for the free variables.
TEST(BoxQpInvariants, OverflowingFixedVariableIsBadInputNotNaN) {
  constexpr double big = std::numeric_limits<double>::max();
  Eigen::Matrix3d H;
  H << 8.0, 4.0, 4.0, 4.0, 4.0, 1.0, 4.0, 1.0, 4.0;  // PD; H(i, 0)·DBL_MAX overflows
  const Eigen::Vector3d f(1.0, -1.0, 0.5), lo(big, 0.0, 0.0), up(big, 2e4, 2e4);
  const auto r = solve_box_qp<3>(H, f, lo, up);
  EXPECT_EQ(r.status, BoxQpStatus::bad_input);
  EXPECT_EQ(r.x, Eigen::Vector3d(big, 0.0, 0.0));  // clamp(0) into the box
  BoxQpSolver<3> s;
  EXPECT_EQ(s.solve(H, f, lo, up).status, BoxQpStatus::bad_input);
  EXPECT_TRUE(s.result().x.allFinite());
  // Large but representable data still solve: the fixed value at 1e300 with f of 1e299.
  const Eigen::Vector3d lo2(1e300, -1e301, -1e301), up2(1e300, 1e301, 1e301);
  const auto r2 = solve_box_qp<3>(H, Eigen::Vector3d(1e299, 0.0, 0.0), lo2, up2);
  EXPECT_EQ(r2.status, BoxQpStatus::optimal);
  EXPECT_TRUE(inside<3>(r2.x, lo2, up2));
}
