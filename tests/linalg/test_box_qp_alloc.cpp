// The run-time box QP never touches the heap: counted with the malloc interposition and
// guarded with Eigen's EIGEN_RUNTIME_NO_MALLOC (active in Release through eigen_no_malloc).
#include "difflock/test/eigen_no_malloc.hpp"  // first: before any Eigen header

#include <gtest/gtest.h>

#include <random>

#include "box_qp_problems.hpp"
#include "difflock/linalg/box_qp.hpp"
#include "difflock/linalg/factored_box_qp.hpp"
#include "difflock/test/alloc_counter.hpp"

namespace {

using difflock::linalg::BoxQpSolver;
using difflock::linalg::BoxQpStatus;
using difflock::linalg::solve_box_qp;
using namespace difflock::linalg::testing;

template <int N>
void check_no_allocation() {
  std::mt19937_64 rng(200 + N);
  std::vector<BoxQpProblem<N>> problems;
  for (int n = 0; n < 60; ++n) {
    problems.push_back(
        random_problem<N>(rng, static_cast<ProblemKind>(n % kProblemKinds), kConditions[n % 5]));
  }
  auto solver = std::make_unique<BoxQpSolver<N>>();
  int optimal = 0;
  ASSERT_TRUE(difflock::test::allocation_counting_active());
  difflock::test::AllocationCounter counter;
  {
    difflock::test::EigenMallocForbidden guard;
    for (const auto& p : problems) {
      const auto cold = solve_box_qp<N>(p.H, p.f, p.lower, p.upper);
      const auto& warm = solver->solve(p.H, p.f, p.lower, p.upper);
      optimal += (cold.status == BoxQpStatus::optimal) + (warm.status == BoxQpStatus::optimal);
    }
    solver->reset();
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(counter.deallocations(), 0);
  EXPECT_EQ(optimal, 2 * static_cast<int>(problems.size()));
}

TEST(BoxQpAllocation, NoHeapDuringSolveN1) {
  check_no_allocation<1>();
}
TEST(BoxQpAllocation, NoHeapDuringSolveN5) {
  check_no_allocation<5>();
}
TEST(BoxQpAllocation, NoHeapDuringSolveN8) {
  check_no_allocation<8>();
}

// FactoredBoxQp at horizon size, both factor policies: warm sequences (updates, appends,
// drift checks), a reset and the cold solve after it, and a bad-input solve.
template <int N>
void check_factored_no_allocation(difflock::linalg::FactorPolicy policy) {
  using difflock::linalg::FactoredBoxQp;
  using difflock::linalg::FactoredBoxQpOptions;
  std::mt19937_64 rng(300 + N);
  const BoxQpProblem<N> base = random_problem<N>(rng, ProblemKind::generic, 1e4);
  std::vector<Eigen::Matrix<double, N, 1>> fs;
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    Eigen::Matrix<double, N, 1> f = base.f;
    for (int i = 0; i < N; ++i)
      f(i) += std::abs(base.f(i)) * normal(rng);
    fs.push_back(f);
  }
  auto qp = std::make_unique<FactoredBoxQp<N>>(FactoredBoxQpOptions{.policy = policy});
  ASSERT_TRUE(qp->set_hessian(base.H));
  int optimal = 0;
  long long changes = 0;
  difflock::test::AllocationCounter counter;
  {
    difflock::test::EigenMallocForbidden guard;
    for (std::size_t n = 0; n < fs.size(); ++n) {
      if (n == 100) qp->reset();
      const auto& r = qp->solve(fs[n], base.lower, base.upper);
      optimal += r.status == BoxQpStatus::optimal;
      changes += r.work.working_set_changes;
    }
    const auto& bad = qp->solve(fs[0], base.upper, base.lower);
    optimal += bad.status == BoxQpStatus::bad_input;
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(counter.deallocations(), 0);
  EXPECT_EQ(optimal, static_cast<int>(fs.size()) + 1);
  EXPECT_GT(changes, 0);
}

TEST(BoxQpAllocation, FactoredUpdateNoHeapN15) {
  check_factored_no_allocation<15>(difflock::linalg::FactorPolicy::update);
}
TEST(BoxQpAllocation, FactoredRefactorNoHeapN15) {
  check_factored_no_allocation<15>(difflock::linalg::FactorPolicy::refactor);
}

}  // namespace
