#include "difflock/plant/dog_clutch.hpp"

#include <cmath>

namespace difflock::plant {

ClutchParams clutch_from_config(const ConfigTable& t) {
  const ClutchParams d;
  ClutchParams p;
  // Dog clutches engage at a speed difference of a few rad/s at most (thesis 2.3: 0.2..1.5);
  // 20 rad/s across a clutch would shear its teeth.
  const NumberRule window = NumberRule::closed(0.0, 20.0, "dog clutches engage below a few rad/s");
  p.omega_lb_radps = t.number("omega_lb_radps", d.omega_lb_radps, window);
  p.omega_ub_radps =
      t.number("omega_ub_radps", d.omega_ub_radps,
               NumberRule::above(0.0, 20.0, "dog clutches engage below a few rad/s"));
  p.t_engage_s = t.number("t_engage_s", d.t_engage_s,
                          NumberRule::closed(0.0, 5.0, "pneumatic shift forks: 0.1..1 s"));
  if (!(p.omega_ub_radps > p.omega_lb_radps)) {
    t.fail("omega_ub_radps", "must be greater than omega_lb_radps");
  }
  t.finish();
  return p;
}

void to_config(const ClutchParams& p, toml::table& o) {
  o.insert_or_assign("omega_lb_radps", p.omega_lb_radps);
  o.insert_or_assign("omega_ub_radps", p.omega_ub_radps);
  o.insert_or_assign("t_engage_s", p.t_engage_s);
}

const char* to_string(ClutchEventKind k) noexcept {
  switch (k) {
    case ClutchEventKind::engaged:
      return "engaged";
    case ClutchEventKind::released:
      return "released";
    case ClutchEventKind::tooth_on_tooth:
      return "tooth_on_tooth";
    case ClutchEventKind::too_fast:
      return "too_fast";
  }
  return "unknown";
}

int DogClutch::update(bool request, double dw, double dt_s) noexcept {
  if (!request) {
    const bool was = state_ == ClutchState::engaged;
    state_ = ClutchState::open;
    timer_s_ = 0.0;
    return was ? -1 : 0;
  }
  if (state_ == ClutchState::engaged) return 0;
  const double m = std::fabs(dw);
  if (m <= p_.omega_lb_radps) {
    state_ = ClutchState::waiting_slow;  // tooth-on-tooth: the request waits
    timer_s_ = 0.0;
    return 0;
  }
  if (m >= p_.omega_ub_radps) {
    state_ = ClutchState::waiting_fast;  // teeth ratchet
    timer_s_ = 0.0;
    return 0;
  }
  // Inside the window: the sleeve travels; it closes once the window was held t_engage.
  // The time counts whole steps spent inside, so engagement happens at the end of the
  // step in which the accumulated time reaches t_engage (a tolerance absorbs rounding).
  constexpr double kTimerTolerance_s = 1e-12;
  state_ = ClutchState::in_window;
  timer_s_ += dt_s;
  if (timer_s_ + kTimerTolerance_s >= p_.t_engage_s) {
    state_ = ClutchState::engaged;
    timer_s_ = 0.0;
    return 1;
  }
  return 0;
}

}  // namespace difflock::plant
