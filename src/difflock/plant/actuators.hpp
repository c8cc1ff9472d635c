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
  /// Output magnitude (N m) below which a lag decaying toward a zero input is at rest.
  static constexpr double kRestOutput = 1e-9;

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
    // At rest at zero (delay line all zeros, output zero) a zero request changes nothing:
    // skip the work (idle brakes are the common case in the plant step).
    if (idle_ && request == 0.0) return 0.0;
    zeros_ = std::clamp(request, lo_, hi_) == 0.0 ? std::min(zeros_ + 1, delay_ + 1) : 0;
    // Ring buffer of delay_+1 slots: the value written now is read delay_ steps later.
    buf_[static_cast<std::size_t>(head_)] = std::clamp(request, lo_, hi_);
    if (++head_ > delay_) head_ = 0;
    const double delayed = buf_[static_cast<std::size_t>(head_)];
    double change = alpha_ * (delayed - y_);
    if (max_change_ > 0.0) change = std::clamp(change, -max_change_, max_change_);
    y_ = std::clamp(y_ + change, lo_, hi_);
    // The lag only approaches zero asymptotically (through denormals); end it at rest.
    if (delayed == 0.0 && std::fabs(y_) < kRestOutput) y_ = 0.0;
    idle_ = y_ == 0.0 && zeros_ > delay_ && lo_ <= 0.0 && hi_ >= 0.0;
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
  int zeros_ = 0;      ///< consecutive zero entries pushed (saturating use: > delay_ = all zero)
  bool idle_ = false;  ///< delay line all zeros and output zero
};

}  // namespace difflock::plant
