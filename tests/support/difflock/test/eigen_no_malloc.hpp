#pragma once
// Eigen's own run-time allocation guard, made to work in Release builds.
//
// Include this header FIRST in a test source file, before any Eigen header (directly or
// through a project header):
//
//     #include "difflock/test/eigen_no_malloc.hpp"   // first
//     #include "difflock/linalg/box_qp.hpp"
//
//     {
//       difflock::test::EigenMallocForbidden guard;   // Eigen heap allocation aborts here
//       solver.solve(H, f, lo, up);
//     }
//
// It defines EIGEN_RUNTIME_NO_MALLOC and, because Eigen checks the flag through
// eigen_assert (compiled out under NDEBUG), an eigen_assert that stays active in Release
// and aborts with the failed condition and its location. Inside the guard, any Eigen
// allocation (a dynamic-size temporary, a resize) therefore stops the test at the exact
// line. Other Eigen assertions (index out of range, size mismatch) are active too.
//
// Scope: it sees the Eigen code compiled in the files that include this header
// (header-only templates such as the fixed-size run-time steps). For code compiled inside
// a static library, use AllocationCounter (difflock/test/alloc_counter.hpp), which counts
// every allocation of the process.

#ifdef EIGEN_CORE_H
#error "include difflock/test/eigen_no_malloc.hpp before any Eigen header"
#endif

#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

namespace difflock::test {
/// Prints "Eigen assertion failed: COND at FILE:LINE" to stderr and aborts.
[[noreturn]] void eigen_assert_failure(const char* condition, const char* file, int line) noexcept;
}  // namespace difflock::test

#ifndef eigen_assert
#define eigen_assert(x) \
  ((x) ? static_cast<void>(0) : ::difflock::test::eigen_assert_failure(#x, __FILE__, __LINE__))
#endif

#include <Eigen/Core>

namespace difflock::test {

/// Forbids Eigen heap allocation while in scope (restores the previous setting after).
class EigenMallocForbidden {
 public:
  EigenMallocForbidden() noexcept : previous_(Eigen::internal::is_malloc_allowed()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~EigenMallocForbidden() { Eigen::internal::set_is_malloc_allowed(previous_); }
  EigenMallocForbidden(const EigenMallocForbidden&) = delete;
  EigenMallocForbidden& operator=(const EigenMallocForbidden&) = delete;

 private:
  bool previous_;
};

}  // namespace difflock::test
