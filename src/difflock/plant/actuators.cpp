#include "difflock/plant/actuators.hpp"

namespace difflock::plant {

DelayLagActuator::DelayLagActuator(double h_s, double dead_time_s, double lag_s, double rate_limit,
                                   double lo, double hi) noexcept
    : lo_(lo), hi_(hi) {
  const double steps = std::round(dead_time_s / h_s);
  delay_ = static_cast<int>(std::clamp(steps, 0.0, static_cast<double>(kMaxDelaySteps)));
  alpha_ = lag_s > 0.0 ? 1.0 - std::exp(-h_s / lag_s) : 1.0;
  max_change_ = rate_limit > 0.0 ? rate_limit * h_s : 0.0;
}

void DelayLagActuator::reset(double value) noexcept {
  const double v = std::clamp(value, lo_, hi_);
  buf_.fill(v);
  head_ = 0;
  y_ = v;
}

double DelayLagActuator::step(double request) noexcept {
  // Ring buffer of delay_+1 slots: the value written now is read delay_ steps later.
  const int n = delay_ + 1;
  buf_[static_cast<std::size_t>(head_)] = std::clamp(request, lo_, hi_);
  if (++head_ == n) head_ = 0;
  const double delayed = buf_[static_cast<std::size_t>(head_)];
  double change = alpha_ * (delayed - y_);
  if (max_change_ > 0.0) change = std::clamp(change, -max_change_, max_change_);
  y_ = std::clamp(y_ + change, lo_, hi_);
  return y_;
}

}  // namespace difflock::plant
