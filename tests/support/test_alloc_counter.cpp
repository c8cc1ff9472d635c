// Self-test of the allocation-counting test support: the counters must see every kind of
// heap allocation and nothing else, and Eigen's guard must fire in a Release build.
#include "difflock/test/eigen_no_malloc.hpp"  // first: before any Eigen header

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "difflock/test/alloc_counter.hpp"

namespace {

using difflock::test::AllocationCounter;

// Keeps the optimizer from removing an allocation whose result is unused.
template <class T>
void escape(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}

TEST(AllocationCounter, WrappersAreActive) {
  ASSERT_TRUE(difflock::test::allocation_counting_active());
}

TEST(AllocationCounter, CountsNewAndDelete) {
  AllocationCounter c;
  auto* p = new int(3);
  escape(p);
  EXPECT_EQ(c.count(), 1);
  delete p;
  EXPECT_EQ(c.deallocations(), 1);
}

TEST(AllocationCounter, CountsArrayAndOverAlignedNew) {
  struct alignas(64) Wide {
    double v[8];
  };
  AllocationCounter c;
  auto* a = new double[100];
  escape(a);
  auto* w = new Wide;
  escape(w);
  EXPECT_EQ(c.count(), 2);
  delete w;
  delete[] a;
  EXPECT_EQ(c.deallocations(), 2);
}

TEST(AllocationCounter, CountsStandardContainers) {
  AllocationCounter c;
  std::vector<double> v(1000, 1.0);
  escape(v.data());
  EXPECT_GE(c.count(), 1);
}

TEST(AllocationCounter, CountsDynamicEigenButNotFixedSize) {
  AllocationCounter c;
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Ones();
  Eigen::Matrix<double, 6, 1> x = a.llt().solve(b);
  escape(x.data());
  EXPECT_EQ(c.count(), 0);
  Eigen::MatrixXd d = Eigen::MatrixXd::Random(20, 20);
  escape(d.data());
  EXPECT_EQ(c.count(), 1);
}

TEST(AllocationCounter, ResetStartsAfresh) {
  AllocationCounter c;
  auto s = std::make_unique<std::string>(100, 'x');
  escape(s.get());
  EXPECT_GE(c.count(), 1);
  c.reset();
  EXPECT_EQ(c.count(), 0);
}

TEST(EigenMallocForbidden, AllowsFixedSizeWork) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity() * 2.0;
  difflock::test::EigenMallocForbidden guard;
  Eigen::Matrix4d inv = m.inverse();
  EXPECT_DOUBLE_EQ(inv(0, 0), 0.5);
}

TEST(EigenMallocForbiddenDeathTest, AbortsOnDynamicAllocation) {
  EXPECT_DEATH(
      {
        difflock::test::EigenMallocForbidden guard;
        Eigen::MatrixXd d(30, 30);
        escape(d.data());
      },
      "heap allocation is forbidden");
}

TEST(EigenMallocForbidden, RestoresPreviousSetting) {
  { difflock::test::EigenMallocForbidden guard; }
  EXPECT_TRUE(Eigen::internal::is_malloc_allowed());
}

}  // namespace
