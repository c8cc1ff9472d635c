#pragma once
// Run-time invariant checks for the step code (estimator, supervisor, controller, plant).
//
// The step must never throw or allocate, so a violated invariant cannot be reported by an
// exception. In debug builds (and in any build configured with DIFFLOCK_CHECK_INVARIANTS,
// which the sanitizer CI job uses) a violation aborts with the condition's text, file and
// line, so tests and fuzzers catch it at the tick where it happens. In release builds the
// check compiles to nothing and the code must already have a safe fallback.

#include <cstdio>
#include <cstdlib>

#if !defined(NDEBUG) || defined(DIFFLOCK_CHECK_INVARIANTS)
#define DIFFLOCK_INVARIANTS_ENABLED 1
#define DIFFLOCK_INVARIANT(cond)                                                  \
  do {                                                                            \
    if (!(cond)) ::difflock::detail::invariant_failed(#cond, __FILE__, __LINE__); \
  } while (false)
#else
#define DIFFLOCK_INVARIANTS_ENABLED 0
#define DIFFLOCK_INVARIANT(cond) \
  do {                           \
  } while (false)
#endif

namespace difflock::detail {
/// Writes the failed condition to stderr and aborts. Only reached when invariants are
/// enabled; aborting is the one deliberate exception to "no printing in the library".
[[noreturn]] inline void invariant_failed(const char* cond, const char* file, int line) noexcept {
  std::fprintf(stderr, "difflock invariant violated: %s (%s:%d)\n", cond, file, line);
  std::abort();
}
}  // namespace difflock::detail
