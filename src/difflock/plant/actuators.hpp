#pragma once
// Actuator models: dead time (a ring buffer of plant steps), first-order lag (exact
// discretization for a held input), optional rate limit and output range. Fixed capacity,
// allocation-free, noexcept.

#include <algorithm>
#include <array>
#include <cmath>

namespace difflock::plant {

class DelayLagActuator {
 public:
  /// Longest dead time in plant steps (e.g. 0.5 s at h = 1 ms).
  static constexpr int kMaxDelaySteps = 512;

  DelayLagActuator() = default;
  /// `dead_time_s` is rounded to whole plant steps (callers keep h a divisor of it).
  /// `rate_limit` <= 0 means none. Output is clipped to [lo, hi].
  DelayLagActuator(double h_s, double dead_time_s, double lag_s, double rate_limit, double lo,
                   double hi) noexcept;

  /// Fills the delay line and the output with `value` (steady state).
  void reset(double value) noexcept;
  /// One plant step: pushes `request` (clipped to [lo, hi]) into the delay line and moves
  /// the output toward the delayed value. Returns the new output.
  double step(double request) noexcept;
  double output() const noexcept { return y_; }
  int delay_steps() const noexcept { return delay_; }

 private:
  std::array<double, kMaxDelaySteps + 1> buf_{};
  int delay_ = 0;
  int head_ = 0;
  double alpha_ = 1.0;  ///< 1 - exp(-h / lag)
  double max_change_ = 0.0;
  double lo_ = 0.0, hi_ = 0.0;
  double y_ = 0.0;
};

}  // namespace difflock::plant
