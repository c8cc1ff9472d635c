#pragma once
// Terminal side of long sweeps, shared by `sweep` and `study`: Ctrl-C handling and the
// progress display. The library only polls a flag and calls a callback; all printing is here.

#include <atomic>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/study/sweep.hpp"

namespace difflock::cli {

/// Installs a SIGINT/SIGTERM handler that sets the returned flag (the sweep stops starting
/// new runs, finishes those in flight and returns). A second Ctrl-C restores the default
/// action, so it kills the process at once. Restored when the guard goes out of scope.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  const std::atomic<bool>& flag() const noexcept;
};

/// A progress callback for run_sweep: a redrawn bar when stderr is a terminal, otherwise
/// one plain line every few seconds and at the end. `what` prefixes the line.
std::function<void(const study::SweepProgress&)> progress_printer(const std::string& what);

/// A run whose plant state became non-finite (failure "plant:non_finite") is a numerical
/// failure, not a result: when any run ended so, prints one line naming how many to stderr
/// and returns kExitFailure (1); otherwise kExitOk. The outputs stay written for inspection.
int non_finite_status(const std::string& what, const std::vector<nlohmann::json>& metrics);

}  // namespace difflock::cli
