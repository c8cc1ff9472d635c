#include "difflock/study/thread_pool.hpp"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace difflock::study {

unsigned resolve_jobs(unsigned jobs) noexcept {
  if (jobs > 0) return jobs;
  return std::max(1U, std::thread::hardware_concurrency());
}

std::size_t parallel_for_indexed(std::size_t n, const std::function<void(std::size_t)>& fn,
                                 const ParallelOptions& options) {
  const unsigned threads = static_cast<unsigned>(
      std::min<std::size_t>(resolve_jobs(options.jobs), std::max<std::size_t>(n, 1)));
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::condition_variable wake;
  unsigned running = threads;
  std::size_t error_index = n;
  std::exception_ptr error;

  auto worker = [&] {
    for (;;) {
      if (stop.load(std::memory_order_relaxed)) break;
      if (options.cancel != nullptr && options.cancel->load(std::memory_order_relaxed)) break;
      const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= n) break;
      try {
        fn(i);
        done.fetch_add(1, std::memory_order_relaxed);
      } catch (...) {
        const std::lock_guard lock(mutex);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        stop.store(true, std::memory_order_relaxed);
      }
    }
    const std::lock_guard lock(mutex);
    --running;
    wake.notify_all();
  };

  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t)
    pool.emplace_back(worker);
  {
    std::unique_lock lock(mutex);
    while (running > 0) {
      wake.wait_for(lock, options.progress_interval, [&] { return running == 0; });
      if (options.progress && running > 0) {
        lock.unlock();
        options.progress(done.load(std::memory_order_relaxed));
        lock.lock();
      }
    }
  }
  for (auto& t : pool)
    t.join();
  if (error) std::rethrow_exception(error);
  if (options.progress) options.progress(done.load());
  return done.load();
}

}  // namespace difflock::study
