// Box QP against brute-force enumeration of all 3ⁿ active sets.
//
// Agreement metric (stated because cond(H) reaches 1e8): with x* the oracle's minimizer,
// s_x = max(1, ‖x*‖∞) and ‖H‖ the spectral norm,
//   e_H = ‖x − x*‖_H / (‖H‖^½ s_x)          ≤ 1e-9   (H-norm: what the data determine)
//   e_J = |J(x) − J(x*)| / (‖H‖ s_x² + ‖f‖∞ s_x) ≤ 1e-9   (objective, relative to its scale)
//   e_x = ‖x − x*‖∞ / s_x                       ≤ 1e-9   only for cond(H) ≤ 1e4
// x itself is determined only to about cond(H)·ε, so the plain ∞-norm test would be
// meaningless at cond 1e8; the H-norm error of a backward-stable solve is ~ √cond·ε.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "box_qp_problems.hpp"
#include "difflock/linalg/box_qp.hpp"

namespace {

using difflock::linalg::BoxQpOptions;
using difflock::linalg::BoxQpSolver;
using difflock::linalg::BoxQpStatus;
using difflock::linalg::solve_box_qp;
using namespace difflock::linalg::testing;

constexpr double kAgreement = 1e-9;
constexpr double kPlainNormMaxCond = 1e4;
// The sanitizer build (DIFFLOCK_SANITIZE) runs the same code paths on a fifth of the
// problems: it is there for memory errors and undefined behaviour, which the first hundreds
// of problems already exercise; the numerical coverage is the Release suite's. Under ASan
// the 3⁶-set oracle over 10 000 problems alone took 60 s of CI's 15 minutes.
#if defined(DIFFLOCK_SANITIZED)
constexpr int kSanitizerShare = 5;
#else
constexpr int kSanitizerShare = 1;
#endif
constexpr int kProblemsPerSize = 10000 / kSanitizerShare;

struct Errors {
  double e_H = 0.0, e_J = 0.0, e_x = 0.0, kkt = 0.0;
};

template <int N>
Errors compare(const BoxQpProblem<N>& p, const OracleResult<N>& o,
               const Eigen::Matrix<double, N, 1>& x) {
  const double h_norm = p.h_norm;
  const double s_x = std::max(1.0, o.x.cwiseAbs().maxCoeff());
  const Eigen::Matrix<double, N, 1> d = x - o.x;
  Errors e;
  e.e_H = std::sqrt(std::max(0.0, d.dot(p.H * d))) / (std::sqrt(h_norm) * s_x);
  e.e_J = std::abs(objective(p, x) - o.objective) /
          (h_norm * s_x * s_x + p.f.cwiseAbs().maxCoeff() * s_x);
  e.e_x = d.cwiseAbs().maxCoeff() / s_x;
  e.kkt = natural_residual(p, x) / (h_norm * s_x + p.f.cwiseAbs().maxCoeff());
  return e;
}

bool inside(const auto& x, const auto& lo, const auto& up) {
  for (int i = 0; i < x.size(); ++i) {
    if (!(x(i) >= lo(i) && x(i) <= up(i))) return false;
  }
  return true;
}

template <int N>
void check_against_brute_force(int problems, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  BoxQpSolver<N> warm;  // carries its working set from one random problem to the next
  double worst_H = 0.0, worst_J = 0.0, worst_x = 0.0, worst_kkt = 0.0;
  int max_iter_cold = 0;
  for (int n = 0; n < problems; ++n) {
    const auto kind = static_cast<ProblemKind>(n % kProblemKinds);
    const double cond = kConditions[(n / kProblemKinds) % 5];
    const BoxQpProblem<N> p = random_problem<N>(rng, kind, cond);
    const OracleResult<N> o = brute_force(p);
    // The oracle must itself satisfy KKT (it is the true minimizer, not just the best set).
    const double o_scale =
        p.H.norm() * std::max(1.0, o.x.cwiseAbs().maxCoeff()) + p.f.cwiseAbs().maxCoeff();
    ASSERT_LE(natural_residual(p, o.x), 1e-7 * o_scale) << "oracle, problem " << n;

    const auto cold = solve_box_qp<N>(p.H, p.f, p.lower, p.upper);
    const auto& hot = warm.solve(p.H, p.f, p.lower, p.upper);
    for (const auto* r : {&cold, &hot}) {
      const char* which = r == &cold ? "cold" : "warm";
      ASSERT_EQ(r->status, BoxQpStatus::optimal) << which << " N=" << N << " problem " << n;
      ASSERT_TRUE(inside(r->x, p.lower, p.upper)) << which << " problem " << n;
      const Errors e = compare(p, o, r->x);
      const Eigen::Matrix<double, N, 1> known = p.known_optimum ? p.x_known : o.x;
      EXPECT_LE(e.e_H, kAgreement)
          << which << " N=" << N << " problem " << n << " cond " << cond << " kind "
          << static_cast<int>(kind) << "\nx      " << r->x.transpose() << "\noracle "
          << o.x.transpose() << "\nknown  " << known.transpose();
      EXPECT_LE(e.e_J, kAgreement) << which << " problem " << n;
      EXPECT_LE(e.kkt, kAgreement) << which << " problem " << n;
      if (cond <= kPlainNormMaxCond) {
        EXPECT_LE(e.e_x, kAgreement) << which << " problem " << n << " cond " << cond;
        worst_x = std::max(worst_x, e.e_x);
      }
      worst_H = std::max(worst_H, e.e_H);
      worst_J = std::max(worst_J, e.e_J);
      worst_kkt = std::max(worst_kkt, e.kkt);
      // The reported residual is the same quantity, unscaled.
      EXPECT_NEAR(r->kkt_residual, natural_residual(p, r->x), 1e-12 * o_scale);
    }
    max_iter_cold = std::max(max_iter_cold, cold.iterations);
    if (::testing::Test::HasFailure()) return;
  }
  std::printf(
      "N=%d: %d problems, worst e_H %.2e, e_J %.2e, e_x(cond<=1e4) %.2e, kkt %.2e, "
      "max cold iterations %d\n",
      N, problems, worst_H, worst_J, worst_x, worst_kkt, max_iter_cold);
}

TEST(BoxQp, MatchesBruteForceN1) {
  check_against_brute_force<1>(kProblemsPerSize, 101);
}
TEST(BoxQp, MatchesBruteForceN2) {
  check_against_brute_force<2>(kProblemsPerSize, 102);
}
TEST(BoxQp, MatchesBruteForceN3) {
  check_against_brute_force<3>(kProblemsPerSize, 103);
}
TEST(BoxQp, MatchesBruteForceN4) {
  check_against_brute_force<4>(kProblemsPerSize, 104);
}
TEST(BoxQp, MatchesBruteForceN5) {
  check_against_brute_force<5>(kProblemsPerSize, 105);
}
TEST(BoxQp, MatchesBruteForceN6) {
  check_against_brute_force<6>(kProblemsPerSize, 106);
}
TEST(BoxQp, MatchesBruteForceN8) {
  check_against_brute_force<8>(300 / kSanitizerShare, 108);
}

// MPC-like sequence: the data drift a little each tick; warm and cold agree, and the warm
// solver needs no more free-block solves in total than cold starts.
TEST(BoxQp, WarmStartOnDriftingSequenceMatchesCold) {
  constexpr int N = 5;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  BoxQpProblem<N> p = random_problem<N>(rng, ProblemKind::generic, 1e3);
  BoxQpSolver<N> warm;
  long cold_iterations = 0, warm_iterations = 0;
  for (int tick = 0; tick < 2000; ++tick) {
    for (int i = 0; i < N; ++i)
      p.f(i) += 0.05 * p.H.norm() * normal(rng);
    const auto cold = solve_box_qp<N>(p.H, p.f, p.lower, p.upper);
    const auto& hot = warm.solve(p.H, p.f, p.lower, p.upper);
    ASSERT_EQ(cold.status, BoxQpStatus::optimal);
    ASSERT_EQ(hot.status, BoxQpStatus::optimal);
    const OracleResult<N> o = brute_force(p);
    EXPECT_LE(compare(p, o, hot.x).e_x, kAgreement) << tick;
    EXPECT_LE((hot.x - cold.x).cwiseAbs().maxCoeff(),
              kAgreement * std::max(1.0, cold.x.cwiseAbs().maxCoeff()))
        << tick;
    cold_iterations += cold.iterations;
    warm_iterations += hot.iterations;
  }
  EXPECT_LE(warm_iterations, cold_iterations);
  std::printf("drifting sequence: %ld cold vs %ld warm free-block solves\n", cold_iterations,
              warm_iterations);
}

TEST(BoxQp, RepeatedProblemWarmIsOneIteration) {
  constexpr int N = 5;
  std::mt19937_64 rng(8);
  const auto p = random_problem<N>(rng, ProblemKind::vertex, 1e2);
  BoxQpSolver<N> warm;
  const auto first = warm.solve(p.H, p.f, p.lower, p.upper);
  const auto& second = warm.solve(p.H, p.f, p.lower, p.upper);
  EXPECT_EQ(second.status, BoxQpStatus::optimal);
  EXPECT_EQ(second.iterations, 1);
  EXPECT_EQ(second.x, first.x);
  warm.reset();
  EXPECT_EQ(warm.solve(p.H, p.f, p.lower, p.upper).iterations, first.iterations);
}

TEST(BoxQp, ClosedFormDiagonal) {
  // Separable: x_i = clamp(−f_i / h_i, l_i, u_i).
  Eigen::Matrix3d H = Eigen::Vector3d(2.0, 4.0, 1.0).asDiagonal();
  const Eigen::Vector3d f(-1.0, 8.0, 0.25);
  const Eigen::Vector3d lo(-1.0, -1.0, 0.0), up(1.0, 1.0, 1.0);
  const auto r = solve_box_qp<3>(H, f, lo, up);
  ASSERT_EQ(r.status, BoxQpStatus::optimal);
  EXPECT_NEAR(r.x(0), 0.5, 1e-15);
  EXPECT_EQ(r.x(1), -1.0);  // at a bound: exactly
  EXPECT_EQ(r.x(2), 0.0);
  EXPECT_LE(r.kkt_residual, 1e-15);
}

TEST(BoxQp, UsesSymmetricPartOfH) {
  std::mt19937_64 rng(9);
  auto p = random_problem<4>(rng, ProblemKind::generic, 10.0);
  Eigen::Matrix4d skew = Eigen::Matrix4d::Random();
  skew = skew - skew.transpose().eval();
  const auto sym = solve_box_qp<4>(p.H, p.f, p.lower, p.upper);
  const Eigen::Matrix4d Hu = p.H + skew;
  const auto uns = solve_box_qp<4>(Hu, p.f, p.lower, p.upper);
  ASSERT_EQ(uns.status, BoxQpStatus::optimal);
  EXPECT_LE((sym.x - uns.x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(BoxQp, IterationCapKeepsFeasibleX) {
  std::mt19937_64 rng(10);
  BoxQpOptions opt;
  opt.max_iterations = 1;
  int capped = 0;
  for (int n = 0; n < 200; ++n) {
    const auto p = random_problem<6>(rng, ProblemKind::vertex, 1e2);
    const auto r = solve_box_qp<6>(p.H, p.f, p.lower, p.upper, opt);
    EXPECT_TRUE(inside(r.x, p.lower, p.upper)) << n;
    EXPECT_LE(r.iterations, 1);
    if (r.status == BoxQpStatus::max_iterations)
      ++capped;
    else
      EXPECT_EQ(r.status, BoxQpStatus::optimal);
  }
  EXPECT_GT(capped, 0);  // vertex optima need more than one iteration from cold
}

TEST(BoxQp, NotConvexGivesStatusAndFeasibleX) {
  const Eigen::Matrix2d H{{1.0, 0.0}, {0.0, -1.0}};
  const Eigen::Vector2d f(0.0, 0.0), lo(0.5, -2.0), up(1.0, -1.0);
  const auto r = solve_box_qp<2>(H, f, lo, up);
  EXPECT_EQ(r.status, BoxQpStatus::not_convex);
  EXPECT_EQ(r.x, Eigen::Vector2d(0.5, -1.0));  // clamp(0)
  const Eigen::Matrix2d singular{{1.0, 1.0}, {1.0, 1.0}};
  EXPECT_EQ(solve_box_qp<2>(singular, f, lo, up).status, BoxQpStatus::not_convex);
  EXPECT_EQ(solve_box_qp<2>(Eigen::Matrix2d::Zero(), f, lo, up).status, BoxQpStatus::not_convex);
}

TEST(BoxQp, BadInputGivesStatusAndSafeX) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Matrix2d H = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d f(1.0, -1.0), lo(0.5, -1.0), up(1.0, 1.0);
  Eigen::Matrix2d Hn = H;
  Hn(0, 1) = nan;
  auto r = solve_box_qp<2>(Hn, f, lo, up);
  EXPECT_EQ(r.status, BoxQpStatus::bad_input);
  EXPECT_EQ(r.x, Eigen::Vector2d(0.5, 0.0));
  EXPECT_EQ(solve_box_qp<2>(H, Eigen::Vector2d(inf, 0.0), lo, up).status, BoxQpStatus::bad_input);
  r = solve_box_qp<2>(H, f, Eigen::Vector2d(2.0, -1.0), up);  // lower > upper
  EXPECT_EQ(r.status, BoxQpStatus::bad_input);
  EXPECT_EQ(r.x, Eigen::Vector2d(0.0, 0.0));
  r = solve_box_qp<2>(H, f, Eigen::Vector2d(nan, -1.0), up);
  EXPECT_EQ(r.status, BoxQpStatus::bad_input);
  EXPECT_TRUE(r.x.allFinite());
  EXPECT_EQ(solve_box_qp<2>(H, f, Eigen::Vector2d(inf, -1.0), Eigen::Vector2d(inf, 1.0)).status,
            BoxQpStatus::bad_input);
  BoxQpOptions opt;
  opt.max_iterations = 0;
  EXPECT_EQ(solve_box_qp<2>(H, f, lo, up, opt).status, BoxQpStatus::bad_input);
  // The warm solver recovers after bad input.
  BoxQpSolver<2> s;
  EXPECT_EQ(s.solve(Hn, f, lo, up).status, BoxQpStatus::bad_input);
  EXPECT_EQ(s.solve(H, f, lo, up).status, BoxQpStatus::optimal);
  EXPECT_EQ(s.result().x, Eigen::Vector2d(0.5, 1.0));
}

TEST(BoxQp, UnboundedProblemIsUnconstrainedMinimizer) {
  const double inf = std::numeric_limits<double>::infinity();
  std::mt19937_64 rng(11);
  const auto H = random_spd<5>(rng, 1e3, 1.0);
  const Eigen::Matrix<double, 5, 1> f = Eigen::Matrix<double, 5, 1>::Random();
  const Eigen::Matrix<double, 5, 1> lo = Eigen::Matrix<double, 5, 1>::Constant(-inf);
  const Eigen::Matrix<double, 5, 1> up = Eigen::Matrix<double, 5, 1>::Constant(inf);
  const auto r = solve_box_qp<5>(H, f, lo, up);
  ASSERT_EQ(r.status, BoxQpStatus::optimal);
  EXPECT_EQ(r.iterations, 1);
  const Eigen::Matrix<double, 5, 1> x_ref = H.ldlt().solve(-f);
  EXPECT_LE((r.x - x_ref).norm(), 1e-10 * x_ref.norm());
}

}  // namespace
