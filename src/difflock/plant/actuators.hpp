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
  double step(double request) noexcept {
    const double u = std::clamp(request, lo_, hi_);
    // At rest at zero (the last delay_ + 1 pushed values and the output all zero) a zero
    // request leaves the output at +0 exactly as the full update would (every term is +-0,
    // and +-0 entries of the line act alike), so skip the work: idle brakes are the common
    // case in the plant step. The ring position does not matter while the line is all zero.
    if (u == 0.0 && zeros_ > delay_ && y_ == 0.0) {
      y_ = 0.0;
      return y_;
    }
    zeros_ = u == 0.0 ? std::min(zeros_ + 1, delay_ + 1) : 0;
    // Ring buffer of delay_+1 slots: the value written now is read delay_ steps later.
    buf_[static_cast<std::size_t>(head_)] = u;
    if (++head_ > delay_) head_ = 0;
    const double delayed = buf_[static_cast<std::size_t>(head_)];
    double change = alpha_ * (delayed - y_);
    if (max_change_ > 0.0) change = std::clamp(change, -max_change_, max_change_);
    y_ = std::clamp(y_ + change, lo_, hi_);
    return y_;
  }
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
  int zeros_ = 0;  ///< consecutive zero values pushed, saturating at delay_ + 1 (line all zero)
};

}  // namespace difflock::plant
