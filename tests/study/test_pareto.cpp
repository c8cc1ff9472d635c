// Pareto extraction checked against the definition: brute-force O(n²) dominance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "difflock/study/pareto.hpp"

namespace ds = difflock::study;

namespace {

// i is in the front iff it is valid and no valid j is <= in all metrics and < in one.
std::vector<std::size_t> brute_force(const std::vector<double>& pts, std::size_t k,
                                     const std::vector<bool>& ok) {
  const std::size_t n = ok.size();
  auto valid = [&](std::size_t i) {
    if (!ok[i]) return false;
    for (std::size_t m = 0; m < k; ++m) {
      if (!std::isfinite(pts[i * k + m])) return false;
    }
    return true;
  };
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid(i)) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < n && !dominated; ++j) {
      if (!valid(j)) continue;
      bool le = true;
      bool lt = false;
      for (std::size_t m = 0; m < k; ++m) {
        le = le && pts[j * k + m] <= pts[i * k + m];
        lt = lt || pts[j * k + m] < pts[i * k + m];
      }
      dominated = le && lt;
    }
    if (!dominated) front.push_back(i);
  }
  return front;
}

std::vector<std::size_t> sorted(std::vector<std::size_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TEST(Pareto, SmallHandExample) {
  // (1,5) (2,2) (3,1) are the front; (2,3) is dominated by (2,2); (4,4) by (2,2);
  // (0,0) is a failure and must be ignored even though it would dominate everything.
  const std::vector<double> x{1, 2, 2, 3, 4, 0};
  const std::vector<double> y{5, 3, 2, 1, 4, 0};
  const std::vector<bool> ok{true, true, true, true, true, false};
  EXPECT_EQ(ds::pareto_front_2d(x, y, ok), (std::vector<std::size_t>{0, 2, 3}));
}

TEST(Pareto, DuplicatesAllKeptInIndexOrder) {
  const std::vector<double> x{1, 1, 1, 2};
  const std::vector<double> y{1, 1, 2, 0.5};
  const std::vector<bool> ok(4, true);
  EXPECT_EQ(ds::pareto_front_2d(x, y, ok), (std::vector<std::size_t>{0, 1, 3}));
}

TEST(Pareto, NonFiniteAndFailuresNeverEnter) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> x{nan, 1, 5, -inf};
  const std::vector<double> y{0, 2, 1, 0};
  const std::vector<bool> ok{true, true, true, true};
  EXPECT_EQ(ds::pareto_front_2d(x, y, ok), (std::vector<std::size_t>{1, 2}));
  EXPECT_TRUE(ds::pareto_front_2d(x, y, std::vector<bool>(4, false)).empty());
  EXPECT_TRUE(ds::pareto_front_2d({}, {}, {}).empty());
}

TEST(Pareto, MismatchedLengthsThrow) {
  const std::vector<double> x{1, 2};
  const std::vector<double> y{1};
  EXPECT_THROW(ds::pareto_front_2d(x, y, {true, true}), std::invalid_argument);
  EXPECT_THROW(ds::pareto_front(x, 3, {true}), std::invalid_argument);
}

// Many random sets drawn from a coarse lattice so that ties in x, ties in y and exact
// duplicates are frequent, with random failures.
TEST(Pareto, TwoDMatchesBruteForceOnRandomSets) {
  std::mt19937_64 rng(20260614);
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t n = std::uniform_int_distribution<std::size_t>(0, 60)(rng);
    const int levels = std::uniform_int_distribution<int>(1, 12)(rng);
    std::uniform_int_distribution<int> lattice(0, levels);
    std::bernoulli_distribution fails(0.2);
    std::vector<double> x(n), y(n), xy(2 * n);
    std::vector<bool> ok(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = lattice(rng) * 0.5;
      y[i] = lattice(rng) * 0.25;
      xy[2 * i] = x[i];
      xy[2 * i + 1] = y[i];
      ok[i] = !fails(rng);
    }
    const auto fast = ds::pareto_front_2d(x, y, ok);
    ASSERT_EQ(sorted(fast), brute_force(xy, 2, ok)) << "trial " << trial;
    // Documented order: (x, y, index) ascending.
    for (std::size_t j = 1; j < fast.size(); ++j) {
      const auto a = fast[j - 1];
      const auto b = fast[j];
      ASSERT_TRUE(x[a] < x[b] || (x[a] == x[b] && (y[a] < y[b] || (y[a] == y[b] && a < b))));
    }
    // The general routine agrees with the 2-D one, order included.
    ASSERT_EQ(ds::pareto_front(xy, 2, ok), fast) << "trial " << trial;
  }
}

TEST(Pareto, KDimensionalMatchesBruteForce) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 500; ++trial) {
    const std::size_t k = std::uniform_int_distribution<std::size_t>(1, 4)(rng);
    const std::size_t n = std::uniform_int_distribution<std::size_t>(0, 40)(rng);
    std::uniform_int_distribution<int> lattice(0, 6);
    std::vector<double> pts(n * k);
    std::vector<bool> ok(n);
    for (auto& p : pts)
      p = lattice(rng);
    for (std::size_t i = 0; i < n; ++i)
      ok[i] = (rng() % 5) != 0;
    ASSERT_EQ(sorted(ds::pareto_front(pts, k, ok)), brute_force(pts, k, ok)) << "trial " << trial;
  }
}

TEST(Pareto, RandomContinuousLargeSet) {
  std::mt19937_64 rng(99);
  std::normal_distribution<double> g(0.0, 1.0);
  const std::size_t n = 3000;
  std::vector<double> x(n), y(n), xy(2 * n);
  std::vector<bool> ok(n, true);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = g(rng);
    y[i] = g(rng);
    xy[2 * i] = x[i];
    xy[2 * i + 1] = y[i];
  }
  EXPECT_EQ(sorted(ds::pareto_front_2d(x, y, ok)), brute_force(xy, 2, ok));
}
