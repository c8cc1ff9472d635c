#include "difflock/cli/sweep_support.hpp"

#include "difflock/cli/commands.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <memory>

namespace difflock::cli {
namespace {

std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_interrupt(int sig) {
  g_interrupted.store(true);
  std::signal(sig, SIG_DFL);  // a second Ctrl-C ends the process immediately
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupted.store(false);
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

const std::atomic<bool>& InterruptGuard::flag() const noexcept {
  return g_interrupted;
}

std::function<void(const study::SweepProgress&)> progress_printer(const std::string& what) {
  const bool tty = isatty(STDERR_FILENO) == 1;
  auto last_line_s = std::make_shared<double>(-1e9);
  return [tty, what, last_line_s](const study::SweepProgress& p) {
    const double frac =
        p.total > 0 ? static_cast<double>(p.done) / static_cast<double>(p.total) : 1.0;
    const double rate = p.elapsed_s > 0 ? static_cast<double>(p.done) / p.elapsed_s : 0.0;
    if (tty) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(frac * kWidth);
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.resize(kWidth, '.');
      std::fprintf(stderr, "\r%s [%s] %zu/%zu  %.1f s  %.0f runs/s ", what.c_str(), bar.c_str(),
                   p.done, p.total, p.elapsed_s, rate);
      if (p.done == p.total) std::fputc('\n', stderr);
      std::fflush(stderr);
      return;
    }
    constexpr double kPlainIntervalS = 2.0;
    if (p.done == p.total || p.elapsed_s - *last_line_s >= kPlainIntervalS) {
      *last_line_s = p.elapsed_s;
      std::fprintf(stderr, "%s: %zu/%zu runs (%.0f %%), %.1f s, %.0f runs/s\n", what.c_str(),
                   p.done, p.total, 100.0 * frac, p.elapsed_s, rate);
    }
  };
}

int non_finite_status(const std::string& what, const std::vector<nlohmann::json>& metrics) {
  std::size_t bad = 0;
  for (const auto& m : metrics) {
    const auto f = m.find("failure");
    if (f != m.end() && f->is_string() && f->get<std::string>() == "plant:non_finite") ++bad;
  }
  if (bad == 0) return kExitOk;
  std::fprintf(stderr,
               "difflock %s: error: %zu of %zu runs ended with a non-finite plant state "
               "(failure plant:non_finite): a numerical failure, not a result\n",
               what.c_str(), bad, metrics.size());
  return kExitFailure;
}

}  // namespace difflock::cli
