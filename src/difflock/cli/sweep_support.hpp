#pragma once
// Terminal side of long sweeps, shared by `sweep` and `study`: Ctrl-C handling and the
// progress display. The library only polls a flag and calls a callback; all printing is here.

#include <atomic>
#include <string>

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

}  // namespace difflock::cli
