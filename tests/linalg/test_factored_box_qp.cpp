// FactoredBoxQp (factored_box_qp.hpp) against a dense reference and against itself with the
// factor recomputed at every working-set change (FactorPolicy::refactor):
//  - sizes 6 and 8: every solve of warm sequences (one H, drifting f and boxes, all problem
//    kinds and conditions of box_qp_problems.hpp) equals the brute-force enumeration of all
//    3ᴺ active sets, with the agreement metric of test_box_qp.cpp (e_H, e_J, KKT ≤ 1e-9);
//  - horizon size 15 (the mpc_act QP's size): update and refactor give the same minimizer,
//    and each satisfies the KKT conditions checked densely (Eigen's LLT of the free block
//    of the returned active set, multiplier signs);
//  - the fallback: with drift_tolerance 0 every solve that updated its factor refactors
//    once before it returns, and the answer does not change; with the default tolerance a
//    long sequence never needs one (the updates keep their accuracy);
//  - the per-solve work it reports is what happened (refactor policy: no updates; an
//    unchanged problem: no factorization work at all).
// The mpc_act controller's own QP sequence is checked in tests/control/test_new_controllers.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <random>

#include "box_qp_problems.hpp"
#include "difflock/linalg/factored_box_qp.hpp"

namespace {

using namespace difflock::linalg;
using namespace difflock::linalg::testing;

constexpr double kAgreement = 1e-9;  // as test_box_qp.cpp (its header states why)

#if defined(DIFFLOCK_SANITIZED)
constexpr int kShare = 5;  // memory errors need the code paths, not the numerical coverage
#else
constexpr int kShare = 1;
#endif

template <int N>
using Vec = Eigen::Matrix<double, N, 1>;

/// Scaled natural residual, e_H and e_J of x against the reference x_ref (test_box_qp.cpp).
template <int N>
struct Errors {
  double e_H = 0.0, e_J = 0.0, kkt = 0.0;
};

template <int N>
Errors<N> compare(const BoxQpProblem<N>& p, const Vec<N>& x_ref, const Vec<N>& x) {
  const double s_x = std::max(1.0, x_ref.cwiseAbs().maxCoeff());
  const Vec<N> d = x - x_ref;
  Errors<N> e;
  e.e_H = std::sqrt(std::max(0.0, d.dot(p.H * d))) / (std::sqrt(p.h_norm) * s_x);
  e.e_J = std::abs(objective(p, x) - objective(p, x_ref)) /
          (p.h_norm * s_x * s_x + p.f.cwiseAbs().maxCoeff() * s_x);
  e.kkt = natural_residual(p, x) / (p.h_norm * s_x + p.f.cwiseAbs().maxCoeff());
  return e;
}

/// The next problem of a warm sequence on the same H: f drifts by a fifth of its scale, and
/// now and then a box moves or a variable is fixed (changes of the working set both ways).
template <int N>
void drift(std::mt19937_64& rng, BoxQpProblem<N>& p, const Vec<N>& f_scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < N; ++i) {
    p.f(i) += 0.2 * f_scale(i) * normal(rng);
    if (unit(rng) < 0.1 && std::isfinite(p.lower(i)) && std::isfinite(p.upper(i))) {
      const double c = 0.5 * (p.lower(i) + p.upper(i)) + 0.3 * normal(rng);
      const double w = unit(rng) < 0.2 ? 0.0 : 0.1 + 2.0 * unit(rng);
      p.lower(i) = c - w;
      p.upper(i) = c + w;
    }
  }
  p.known_optimum = false;
}

template <int N>
void check_sequences_against_brute_force(int sequences, int length, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double worst_H = 0.0, worst_J = 0.0, worst_kkt = 0.0;
  long long updates = 0, refactors_after_first = 0;
  for (int n = 0; n < sequences; ++n) {
    const auto kind = static_cast<ProblemKind>(n % kProblemKinds);
    const double cond = kConditions[(n / kProblemKinds) % 5];
    BoxQpProblem<N> p = random_problem<N>(rng, kind, cond);
    const Vec<N> f_scale = Vec<N>::Constant(std::max(1e-3, p.f.cwiseAbs().maxCoeff()));
    FactoredBoxQp<N> update;
    FactoredBoxQp<N> refactor(FactoredBoxQpOptions{.policy = FactorPolicy::refactor});
    ASSERT_TRUE(update.set_hessian(p.H));
    ASSERT_TRUE(refactor.set_hessian(p.H));
    for (int t = 0; t < length; ++t) {
      if (t > 0) drift(rng, p, f_scale);
      const OracleResult<N> o = brute_force(p);
      for (FactoredBoxQp<N>* qp : {&update, &refactor}) {
        const char* which = qp == &update ? "update" : "refactor";
        const auto& r = qp->solve(p.f, p.lower, p.upper);
        ASSERT_EQ(r.status, BoxQpStatus::optimal) << which << " seq " << n << " tick " << t;
        ASSERT_TRUE((r.x.array() >= p.lower.array()).all() &&
                    (r.x.array() <= p.upper.array()).all());
        const Errors<N> e = compare(p, o.x, r.x);
        EXPECT_LE(e.e_H, kAgreement) << which << " N=" << N << " seq " << n << " tick " << t
                                     << " cond " << cond << " kind " << static_cast<int>(kind);
        EXPECT_LE(e.e_J, kAgreement) << which << " seq " << n << " tick " << t;
        EXPECT_LE(e.kkt, kAgreement) << which << " seq " << n << " tick " << t;
        worst_H = std::max(worst_H, e.e_H);
        worst_J = std::max(worst_J, e.e_J);
        worst_kkt = std::max(worst_kkt, e.kkt);
        if (qp == &update) {
          updates += r.work.factor_updates;
          if (t > 0) refactors_after_first += r.work.refactors;
        } else {
          EXPECT_EQ(r.work.factor_updates, 0);
        }
      }
      if (::testing::Test::HasFailure()) return;
    }
  }
  // The update path is what was tested: it modified the factor and (rounding allowing)
  // never had to recompute it.
  EXPECT_GT(updates, sequences);
  std::printf(
      "N=%d: %d sequences x %d solves, worst e_H %.2e, e_J %.2e, kkt %.2e; %lld factor "
      "updates, %lld refactors after the first solve\n",
      N, sequences, length, worst_H, worst_J, worst_kkt, updates, refactors_after_first);
}

TEST(FactoredBoxQp, WarmSequencesMatchBruteForceN6) {
  check_sequences_against_brute_force<6>(300 / kShare, 8, 606);
}
TEST(FactoredBoxQp, WarmSequencesMatchBruteForceN8) {
  check_sequences_against_brute_force<8>(40 / kShare, 6, 808);
}

/// Dense KKT check of x (the closed form at its own active set): the variables strictly
/// inside their box are the free set F; x_F must equal the free block's minimizer
/// −H_FF⁻¹ (f_F + H_FA x_A) (Eigen's LLT, not the solver's factor) and every active bound's
/// multiplier must have the right sign, both relative to the gradient's scale.
template <int N>
double dense_kkt_violation(const BoxQpProblem<N>& p, const Vec<N>& x) {
  std::array<int, N> free_idx{};
  int k = 0;
  for (int i = 0; i < N; ++i) {
    if (x(i) > p.lower(i) && x(i) < p.upper(i)) free_idx[static_cast<std::size_t>(k++)] = i;
  }
  const Vec<N> g = p.H * x + p.f;
  const double scale =
      p.h_norm * std::max(1.0, x.cwiseAbs().maxCoeff()) + p.f.cwiseAbs().maxCoeff();
  double v = 0.0;
  if (k > 0) {
    Eigen::MatrixXd Hff(k, k);
    Eigen::VectorXd rhs(k), xf(k);
    for (int a = 0; a < k; ++a) {
      const int i = free_idx[static_cast<std::size_t>(a)];
      rhs(a) = -p.f(i);
      xf(a) = x(i);
      for (int j = 0; j < N; ++j) {
        const bool j_free = x(j) > p.lower(j) && x(j) < p.upper(j);
        if (!j_free) rhs(a) -= p.H(i, j) * x(j);
      }
      for (int b = 0; b < k; ++b)
        Hff(a, b) = p.H(i, free_idx[static_cast<std::size_t>(b)]);
    }
    const Eigen::VectorXd z = Hff.llt().solve(rhs);
    // In the H_FF norm: what the data determine at cond up to 1e8 (test_box_qp.cpp).
    const Eigen::VectorXd d = z - xf;
    v = std::sqrt(std::max(0.0, d.dot(Hff * d))) /
        (std::sqrt(p.h_norm) * std::max(1.0, x.cwiseAbs().maxCoeff()));
  }
  for (int i = 0; i < N; ++i) {
    if (x(i) == p.lower(i) && x(i) < p.upper(i)) v = std::max(v, -g(i) / scale);
    if (x(i) == p.upper(i) && x(i) > p.lower(i)) v = std::max(v, g(i) / scale);
  }
  return v;
}

// Horizon size: random problems of every kind, warm sequences of 40 solves; update and
// refactor agree and both pass the dense KKT check.
TEST(FactoredBoxQp, HorizonSizeUpdateEqualsRefactorAndIsOptimal) {
  constexpr int N = 15;
  std::mt19937_64 rng(1515);
  double worst_kkt = 0.0, worst_H = 0.0;
  long long updates = 0, changes = 0;
  for (int n = 0; n < 120 / kShare; ++n) {
    const auto kind = static_cast<ProblemKind>(n % kProblemKinds);
    const double cond = kConditions[(n / kProblemKinds) % 5];
    BoxQpProblem<N> p = random_problem<N>(rng, kind, cond);
    const Vec<N> f_scale = Vec<N>::Constant(std::max(1e-3, p.f.cwiseAbs().maxCoeff()));
    FactoredBoxQp<N> update;
    FactoredBoxQp<N> refactor(FactoredBoxQpOptions{.policy = FactorPolicy::refactor});
    ASSERT_TRUE(update.set_hessian(p.H));
    ASSERT_TRUE(refactor.set_hessian(p.H));
    for (int t = 0; t < 40; ++t) {
      if (t > 0) drift(rng, p, f_scale);
      const auto& ru = update.solve(p.f, p.lower, p.upper);
      const auto& rr = refactor.solve(p.f, p.lower, p.upper);
      ASSERT_EQ(ru.status, BoxQpStatus::optimal) << n << "/" << t;
      ASSERT_EQ(rr.status, BoxQpStatus::optimal) << n << "/" << t;
      const Errors<N> e = compare(p, rr.x, ru.x);
      EXPECT_LE(e.e_H, kAgreement) << n << "/" << t << " cond " << cond;
      const double ku = dense_kkt_violation(p, ru.x), kr = dense_kkt_violation(p, rr.x);
      EXPECT_LE(ku, kAgreement) << "update " << n << "/" << t << " cond " << cond;
      EXPECT_LE(kr, kAgreement) << "refactor " << n << "/" << t << " cond " << cond;
      worst_kkt = std::max({worst_kkt, ku, kr});
      worst_H = std::max(worst_H, e.e_H);
      updates += ru.work.factor_updates;
      changes += ru.work.working_set_changes;
      EXPECT_EQ(rr.work.factor_updates, 0);
      if (::testing::Test::HasFailure()) return;
    }
  }
  EXPECT_GT(updates, 0);
  std::printf(
      "N=15: worst dense KKT %.2e, update vs refactor e_H %.2e; %lld working-set "
      "changes, %lld factor updates\n",
      worst_kkt, worst_H, changes, updates);
}

// The fallback path: drift_tolerance 0 flags every updated factor at the optimality test;
// it is recomputed (which clears the flag: no loop) and the answer does not change.
TEST(FactoredBoxQp, DriftCheckRefactorsAndKeepsTheAnswer) {
  constexpr int N = 15;
  std::mt19937_64 rng(99);
  BoxQpProblem<N> p = random_problem<N>(rng, ProblemKind::generic, 1e4);
  const Vec<N> f_scale = Vec<N>::Constant(p.f.cwiseAbs().maxCoeff());
  FactoredBoxQp<N> strict(FactoredBoxQpOptions{.drift_tolerance = 0.0});
  FactoredBoxQp<N> normal;
  ASSERT_TRUE(strict.set_hessian(p.H));
  ASSERT_TRUE(normal.set_hessian(p.H));
  int flagged = 0;
  long long drift_total = 0;
  for (int t = 0; t < 200; ++t) {
    if (t > 0) drift(rng, p, f_scale);
    const auto& rs = strict.solve(p.f, p.lower, p.upper);
    const auto& rn = normal.solve(p.f, p.lower, p.upper);
    ASSERT_EQ(rs.status, BoxQpStatus::optimal);
    EXPECT_LE(compare(p, rn.x, rs.x).e_H, kAgreement) << t;
    // Each drift refactor needs an update since the factor was last computed.
    EXPECT_LE(rs.work.drift_refactors, std::max(1, rs.work.factor_updates)) << t;
    flagged += rs.work.drift_refactors > 0;
    drift_total += rs.work.drift_refactors;
    EXPECT_EQ(rn.work.drift_refactors, 0) << t;
  }
  EXPECT_GT(flagged, 0);
  EXPECT_EQ(strict.stats().drift_refactors, drift_total);
}

// 20 000 solves of a drifting horizon-size problem at cond 1e6 on one factor: the updates
// keep their accuracy (no drift refactor, KKT to rounding) — the factor is computed once.
TEST(FactoredBoxQp, LongSequenceKeepsOneFactor) {
  constexpr int N = 15;
  std::mt19937_64 rng(2026);
  BoxQpProblem<N> p = random_problem<N>(rng, ProblemKind::generic, 1e6);
  const BoxQpProblem<N> base = p;
  FactoredBoxQp<N> qp;
  ASSERT_TRUE(qp.set_hessian(p.H));
  std::normal_distribution<double> normal(0.0, 1.0);
  double worst = 0.0;
  for (int t = 0; t < 20000 / kShare; ++t) {
    for (int i = 0; i < N; ++i)  // an AR(1) around the base: bounds enter and leave
      p.f(i) = 0.98 * p.f(i) + 0.02 * base.f(i) + 0.3 * std::abs(base.f(i)) * normal(rng);
    const auto& r = qp.solve(p.f, p.lower, p.upper);
    ASSERT_EQ(r.status, BoxQpStatus::optimal) << t;
    worst = std::max(worst, compare(p, r.x, r.x).kkt);
  }
  EXPECT_LE(worst, kAgreement);
  EXPECT_EQ(qp.stats().drift_refactors, 0);
  EXPECT_EQ(qp.stats().full_factorizations, 2);  // set_hessian's check + the first solve
  EXPECT_GT(qp.stats().deletions + qp.stats().appends, 1000);
  std::printf(
      "20000 solves: %lld working-set changes, %lld deletions, %lld appends, %lld "
      "iterations, worst kkt %.2e\n",
      qp.stats().working_set_changes, qp.stats().deletions, qp.stats().appends,
      qp.stats().iterations, worst);
}

// The reported work: a repeated problem is one iteration with no factorization work and no
// working-set change; a cold solve reports its factorization; refactor never updates.
TEST(FactoredBoxQp, ReportsItsWork) {
  constexpr int N = 8;
  std::mt19937_64 rng(5);
  const BoxQpProblem<N> p = random_problem<N>(rng, ProblemKind::vertex, 1e2);
  FactoredBoxQp<N> qp;
  ASSERT_TRUE(qp.set_hessian(p.H));
  const auto first = qp.solve(p.f, p.lower, p.upper);
  EXPECT_FALSE(first.work.warm);
  EXPECT_EQ(first.work.refactors, 1);
  EXPECT_GT(first.work.working_set_changes, 0);  // a vertex: every variable meets a bound
  EXPECT_EQ(first.work.factor_updates, first.work.working_set_changes);
  const auto& again = qp.solve(p.f, p.lower, p.upper);
  EXPECT_TRUE(again.work.warm);
  EXPECT_EQ(again.iterations, 1);
  EXPECT_EQ(again.work.working_set_changes, 0);
  EXPECT_EQ(again.work.factor_updates, 0);
  EXPECT_EQ(again.work.refactors, 0);
  EXPECT_EQ(qp.stats().solves, 2);
  EXPECT_EQ(qp.stats().iterations, first.iterations + 1);
  EXPECT_EQ(qp.stats().deletions + qp.stats().appends, first.work.factor_updates);
  qp.reset();
  EXPECT_EQ(qp.solve(p.f, p.lower, p.upper).work.refactors, 1);

  FactoredBoxQp<N> ref(FactoredBoxQpOptions{.policy = FactorPolicy::refactor});
  ASSERT_TRUE(ref.set_hessian(p.H));
  const auto& r = ref.solve(p.f, p.lower, p.upper);
  EXPECT_EQ(r.work.factor_updates, 0);
  EXPECT_EQ(r.work.working_set_changes, first.work.working_set_changes);
  EXPECT_EQ(r.work.refactors, 1 + r.work.working_set_changes);  // the cold one + one per change
  EXPECT_LE(compare(p, first.x, r.x).e_H, kAgreement);
}

TEST(FactoredBoxQp, BadOptionsAreBadInput) {
  FactoredBoxQp<2> qp(FactoredBoxQpOptions{.drift_tolerance = std::nan("")});
  ASSERT_TRUE(qp.set_hessian(Eigen::Matrix2d::Identity()));
  const auto& r = qp.solve(Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1));
  EXPECT_EQ(r.status, BoxQpStatus::bad_input);
  EXPECT_EQ(r.x, Eigen::Vector2d::Zero());
}

}  // namespace
