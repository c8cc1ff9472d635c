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
  zeros_ = v == 0.0 ? delay_ + 1 : 0;
}

}  // namespace difflock::plant
