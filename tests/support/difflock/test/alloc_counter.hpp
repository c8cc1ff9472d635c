#pragma once
// Heap-allocation counting for tests: proves that a run-time step never allocates.
//
// Usage (any test linked with difflock::test_support):
//
//     #include "difflock/test/alloc_counter.hpp"
//
//     difflock::test::AllocationCounter c;    // starts counting here
//     controller.step(input, output);          // code under test
//     EXPECT_EQ(c.count(), 0);                 // heap allocations since construction
//
// How it works: linking this library into a test executable (which happens as soon as the
// test uses AllocationCounter) replaces malloc, calloc, realloc, free, memalign,
// aligned_alloc, posix_memalign and valloc with thin wrappers around glibc's __libc_*
// entry points that bump a process-wide counter. operator new/new[] (all forms) and
// std::allocator reach the heap through malloc/aligned_alloc in libstdc++, so they are
// counted too, as is anything in shared libraries (LAPACK, libstdc++). The counters are
// atomic and count every thread; keep other threads quiet while measuring.
//
// Under AddressSanitizer (scripts/sanitize.sh) ASan owns malloc, so the wrappers are not
// compiled; the counter then uses the sanitizer runtime's allocation hooks
// (__sanitizer_install_malloc_and_free_hooks), which see the same events, and every test
// keeps working unchanged. Limitations: glibc only (the project's platform); not supported
// under TSan or MSan (neither is used by the project). allocation_counting_active() tells
// whether counting really took effect in this executable (the self-test asserts it), so a
// test can guard against a silently non-counting build with
// ASSERT_TRUE(allocation_counting_active()).
//
// For Eigen there is a second, finer tool: see difflock/test/eigen_no_malloc.hpp.

#include <cstdint>

namespace difflock::test {

/// Counts heap allocations (and frees) from its construction or last reset() on.
class AllocationCounter {
 public:
  AllocationCounter() noexcept;

  /// Allocations since construction or reset(): every successful or failed call of malloc,
  /// calloc, realloc (with a nonzero size), memalign, aligned_alloc, posix_memalign,
  /// valloc, and so of every operator new.
  [[nodiscard]] std::int64_t count() const noexcept;
  /// Calls of free with a non-null pointer (operator delete included) since the same point.
  [[nodiscard]] std::int64_t deallocations() const noexcept;
  /// Starts counting afresh from now.
  void reset() noexcept;

 private:
  std::int64_t start_allocations_;
  std::int64_t start_deallocations_;
};

/// Process-wide totals since program start.
std::int64_t total_allocations() noexcept;
std::int64_t total_deallocations() noexcept;

/// True when the malloc wrappers are in effect in this executable (checked by allocating).
bool allocation_counting_active() noexcept;

}  // namespace difflock::test
