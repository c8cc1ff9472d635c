#pragma once
// Index-parallel execution for sweeps.
//
// parallel_for_indexed(n, jobs, fn) calls fn(i) once for every i in [0, n) on `jobs`
// worker threads. Work is handed out one index at a time from a shared counter, so the
// assignment of indices to threads varies between runs, but fn writes its result to slot
// i and nothing else: the collected results do not depend on the thread count.
//
// Cancellation: when *cancel becomes true no new index is started; indices already running
// finish. Progress: the calling thread (which does no work itself) calls progress(done)
// every `progress_interval` and once at the end, so a callback never runs concurrently
// with itself and needs no locking. Exceptions thrown by fn stop the dispatch of new
// indices; after the workers have stopped, the exception of the lowest index is rethrown.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>

namespace difflock::study {

/// Threads to use for `jobs`: jobs itself when > 0, else std::thread::hardware_concurrency()
/// (at least 1).
unsigned resolve_jobs(unsigned jobs) noexcept;

struct ParallelOptions {
  unsigned jobs = 0;                          ///< 0: all cores
  const std::atomic<bool>* cancel = nullptr;  ///< polled before each index
  std::function<void(std::size_t done)> progress;
  std::chrono::milliseconds progress_interval{200};
};

/// Returns the number of indices that completed (n unless cancelled).
std::size_t parallel_for_indexed(std::size_t n, const std::function<void(std::size_t)>& fn,
                                 const ParallelOptions& options = {});

}  // namespace difflock::study
