// Run time of the supervisor (part of difflock::ecu): the phase state machine, noexcept.
#include "difflock/control/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "difflock/common/invariant.hpp"

namespace difflock::control {

namespace {

constexpr int kIa = static_cast<int>(Diff::ia);
constexpr int kIwf = static_cast<int>(Diff::iw_front);
constexpr int kIwr = static_cast<int>(Diff::iw_rear);

constexpr double kNoTime = std::numeric_limits<double>::quiet_NaN();
/// A wheel this much slower than the truck (ω r < ratio · v − margin) is implausible.
constexpr double kMinWheelSpeedRatio = 0.5;
/// Held-request time counted short of lock_engage_time_s (two 10 ms ticks): the supervisor
/// sees the request from the tick it is set while the clutch sees it held over that tick.
constexpr double kEngageTimeSlack_s = 0.02;
/// The other wheels' mean must move this much for an unchanged reading to count as stuck.
constexpr double kStuckOthersDelta_radps = 1.0;

/// Advances a "condition held since" timer; true once it has held for `hold_s`.
bool held(bool condition, double t_s, double& since_s, double hold_s) noexcept {
  if (!condition) {
    since_s = kNoTime;
    return false;
  }
  if (std::isnan(since_s)) since_s = t_s;
  return t_s - since_s >= hold_s;
}

double sign_of(double x) noexcept {
  return x < 0.0 ? -1.0 : 1.0;
}

}  // namespace

double driver_speed_cap_Nm(const SpeedGovernor& g, double bound_mps, double v_excess_mps,
                           double accel_mps2, double engine_torque_Nm, double brake_sum_Nm,
                           double grade_rad) noexcept {
  const double k = g.accel_per_engine_Nm;
  if (!(k > 0.0 && g.time_constant_s > 0.0) || !std::isfinite(v_excess_mps) ||
      !std::isfinite(accel_mps2) || !std::isfinite(engine_torque_Nm) ||
      !std::isfinite(brake_sum_Nm) || !std::isfinite(grade_rad)) {
    return 0.0;
  }
  const double a_roll_mps2 = k * engine_torque_Nm + g.accel_per_brake_Nm * brake_sum_Nm +
                             g.accel_per_sin_grade * std::sin(grade_rad);
  const double a_mps2 = std::max(accel_mps2, a_roll_mps2);
  const double hold_Nm = engine_torque_Nm - a_mps2 / k;
  const double v_pred_mps = v_excess_mps + std::max(a_mps2, 0.0) * g.lead_s;
  const double cap_Nm = hold_Nm + (bound_mps - v_pred_mps) / (k * g.time_constant_s);
  return std::max(cap_Nm, 0.0);
}

Supervisor::Supervisor(const SupervisorConfig& config, double wheel_radius_m, Trusted) noexcept
    : cfg_(config), r_m_(wheel_radius_m) {
  reset();
}

void Supervisor::reset() noexcept {
  phase_ = Phase::inactive;
  reason_ = AbortReason::none;
  t_start_s_ = 0.0;
  have_last_driver_ = false;
  driver_hold_Nm_ = 0.0;
  sign_ = {1.0, 1.0, 1.0};
  wheel_low_since_s_.fill(kNoTime);
  wheel_same_since_s_.fill(kNoTime);
  wheel_last_.fill(0.0);
  others_at_same_.fill(0.0);
  speed_high_since_s_ = kNoTime;
  requested_since_s_.fill(kNoTime);
  coupled_since_s_.fill(kNoTime);
  could_have_engaged_.fill(false);
  have_last_wheels_ = false;
  spin_sign_ = {1.0, 1.0, 1.0};
  spin_gone_since_s_ = kNoTime;
  diff_lp_.fill(0.0);
  diff_lp_t_s_ = kNoTime;
  driver_speed_mps_ = 0.0;
  meas_window_since_s_.fill(kNoTime);
  meas_window_held_.fill(false);
  entered_.fill(false);
  phase_start_s_ = 0.0;
  last_phase_ = Phase::inactive;
}

AbortReason Supervisor::check_plausibility(const SupervisorInput& in) noexcept {
  const auto& w = in.wheel_speed_radps;
  const double v = in.speed_mps;
  const double m = cfg_.plausibility_margin_mps;
  AbortReason found = AbortReason::none;
  double fastest_mps = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < kDrivenWheels; ++i) {
    const auto k = static_cast<std::size_t>(i);
    fastest_mps = std::max(fastest_mps, w[k] * r_m_);
    if (held(w[k] * r_m_ < kMinWheelSpeedRatio * v - m, in.t_s, wheel_low_since_s_[k],
             cfg_.plausibility_time_s)) {
      found = AbortReason::wheel_speed_fault;
    }
    const double others = (w[0] + w[1] + w[2] + w[3] - w[k]) / 3.0;
    const bool same = have_last_wheels_ && w[k] == wheel_last_[k];
    if (same && std::isnan(wheel_same_since_s_[k])) others_at_same_[k] = others;
    if (held(same, in.t_s, wheel_same_since_s_[k], cfg_.wheel_stuck_time_s) &&
        std::abs(others - others_at_same_[k]) > kStuckOthersDelta_radps) {
      found = AbortReason::wheel_speed_fault;
    }
  }
  wheel_last_ = w;
  have_last_wheels_ = true;
  if (found == AbortReason::none &&
      held(v > fastest_mps + m, in.t_s, speed_high_since_s_, cfg_.plausibility_time_s)) {
    found = AbortReason::speed_fault;
  }
  return found;
}

AbortReason Supervisor::lock_switch_silent(
    const SupervisorInput& in, const SupervisorOutput& out,
    const std::array<double, kDifferentials>& diff) noexcept {
  AbortReason found = AbortReason::none;
  for (int d = 0; d < kDifferentials; ++d) {
    const auto i = static_cast<std::size_t>(d);
    const bool pending = out.controlling && !in.lock_engaged[i];
    bool silent = false;
    // What the clutch needs (the real difference inside the window for its engagement
    // time), seen through the measured wheel speeds.
    if (held(pending && out.lock_request[i] && in_window(diff[i]), in.t_s, meas_window_since_s_[i],
             cfg_.lock_engage_time_s - kEngageTimeSlack_s)) {
      meas_window_held_[i] = true;
    }
    // A new request means the difference is back inside the window: a silently engaged
    // lock would hold it at 0, so the lock did not engage under the earlier request.
    if (pending && out.lock_request[i] && std::isnan(requested_since_s_[i])) {
      could_have_engaged_[i] = false;
    }
    if (held(pending && out.lock_request[i], in.t_s, requested_since_s_[i],
             cfg_.lock_switch_timeout_s)) {
      silent = true;
    }
    // A dog clutch engages only under a request held for lock_engage_time_s; a request
    // flickering on and off as the difference crosses the window edge cannot have engaged
    // it, and the wheels of an open differential then simply roll together.
    if (!std::isnan(requested_since_s_[i]) &&
        in.t_s - requested_since_s_[i] >= cfg_.lock_engage_time_s - kEngageTimeSlack_s) {
      could_have_engaged_[i] = true;
    }
    const bool coupled =
        pending && could_have_engaged_[i] && std::abs(in.est_omega(d + 1)) < cfg_.omega_lb_radps;
    if (held(coupled, in.t_s, coupled_since_s_[i], cfg_.lock_switch_timeout_s)) silent = true;
    // window_entry_faults: a differential this phase synchronizes whose measured difference
    // has not once been inside the window for lock_switch_timeout_s will not lock.
    const bool this_phase = phase_ == Phase::sync_ia ? d == kIa : d != kIa;
    if (cfg_.window_entry_faults && pending && this_phase) {
      if (in_window(diff[i])) entered_[i] = true;
      if (!entered_[i] && in.t_s - phase_start_s_ >= cfg_.lock_switch_timeout_s &&
          found == AbortReason::none) {
        found = AbortReason::not_synchronized;
      }
    }
    if (silent) {
      const bool evidence = !cfg_.window_entry_faults || meas_window_held_[i];
      const AbortReason r =
          evidence ? AbortReason::lock_switch_fault : AbortReason::not_synchronized;
      if (found != AbortReason::lock_switch_fault) found = r;
    }
  }
  return found;
}

bool Supervisor::spin_gone(const SupervisorInput& in,
                           const std::array<double, kDifferentials>& diff) noexcept {
  const auto& b = in.brake_command_Nm;
  // Brake torque difference along each difference (front minus rear axle, left minus right
  // wheel): positive when the brakes slow the side that was ahead at activation.
  const std::array<double, kDifferentials> db{b[0] + b[1] - b[2] - b[3], b[0] - b[1], b[2] - b[3]};
  // The measured difference averaged over the clutch's engagement time (first-order, time
  // constant lock_engage_time_s): what the clutch sees, without the sensor noise that would
  // break the hold timer. Exact for a difference held over the tick.
  const double dt = std::isnan(diff_lp_t_s_) ? 0.0 : std::max(0.0, in.t_s - diff_lp_t_s_);
  const double a = cfg_.lock_engage_time_s > 0.0 ? std::exp(-dt / cfg_.lock_engage_time_s) : 0.0;
  bool gone = true;
  for (int d = 0; d < kDifferentials; ++d) {
    const auto i = static_cast<std::size_t>(d);
    diff_lp_[i] = std::isnan(diff_lp_t_s_) ? diff[i] : a * diff_lp_[i] + (1.0 - a) * diff[i];
    if (in.lock_engaged[i]) continue;
    // Gone: no spin-out (below the activation threshold), the brakes not holding the spun
    // side back, and the wheels turning together below the window on the clutch's time
    // scale. A difference that keeps coming into the window (loose gravel under a
    // controller that holds it there) is one the clutch can still lock: not a release.
    gone = gone && std::abs(diff[i]) < cfg_.omega_controller_radps &&
           spin_sign_[i] * db[i] <= 0.0 && std::abs(diff_lp_[i]) < cfg_.omega_lb_radps;
  }
  diff_lp_t_s_ = in.t_s;
  return held(gone, in.t_s, spin_gone_since_s_, cfg_.spin_gone_time_s);
}

void Supervisor::rearm() noexcept {
  phase_ = Phase::inactive;
  reason_ = AbortReason::spin_gone;  // reported until the next activation
  t_start_s_ = 0.0;
  requested_since_s_.fill(kNoTime);
  coupled_since_s_.fill(kNoTime);
  could_have_engaged_.fill(false);
  spin_gone_since_s_ = kNoTime;
  meas_window_since_s_.fill(kNoTime);
  meas_window_held_.fill(false);
  entered_.fill(false);
  diff_lp_.fill(0.0);
  diff_lp_t_s_ = kNoTime;
}

bool Supervisor::in_window(double diff) const noexcept {
  const double a = std::abs(diff);
  return a > cfg_.omega_lb_radps && a < cfg_.omega_ub_radps;
}

void Supervisor::latch_signs(const Eigen::Vector4d& est) noexcept {
  sign_[kIa] = sign_of(est(1));
  sign_[kIwf] = sign_of(est(2));
  sign_[kIwr] = sign_of(est(3));
  if (cfg_.policy == RefSidePolicy::yaw_cancel) {
    if (std::abs(est(2)) >= std::abs(est(3))) {
      sign_[kIwr] = -sign_[kIwf];
    } else {
      sign_[kIwf] = -sign_[kIwr];
    }
  }
}

void Supervisor::abort(AbortReason reason, const SupervisorInput& in,
                       SupervisorOutput& out) noexcept {
  if (phase_ != Phase::aborted) {
    phase_ = Phase::aborted;
    reason_ = reason;
  }
  fill_outputs(in, out);
}

void Supervisor::fill_outputs(const SupervisorInput& in, SupervisorOutput& out) const noexcept {
  out.phase = phase_;
  out.abort_reason = reason_;
  out.controlling = phase_ == Phase::sync_ia || phase_ == Phase::sync_iw;
  out.t_active_s = out.controlling ? in.t_s - t_start_s_ : 0.0;
  out.driver_hold_Nm = driver_hold_Nm_;
  out.driver_speed_mps = driver_speed_mps_;

  const double gain = (1.0 + cfg_.kappa_ref) / r_m_;
  out.ref.setZero();
  out.ref_avg_rate = 0.0;
  for (int d = 0; d < kDifferentials; ++d) {
    const auto i = static_cast<std::size_t>(d);
    out.lock_request[i] = in.lock_engaged[i];  // never unlock an engaged differential
  }
  if (!out.controlling) return;

  out.ref(0) = gain * in.est_speed_mps;
  out.ref_avg_rate = gain * in.est_accel_mps2;
  for (int d = 0; d < kDifferentials; ++d) {
    const auto i = static_cast<std::size_t>(d);
    out.ref(d + 1) = in.lock_engaged[i] ? 0.0 : sign_[i] * cfg_.omega_ref_radps;
  }
  if (phase_ == Phase::sync_ia) {
    out.lock_request[kIa] = in.lock_engaged[kIa] || in_window(in.est_omega(1));
  } else {
    out.ref(1) = 0.0;  // IA locked: no ia state
    for (int d : {kIwf, kIwr}) {
      const auto i = static_cast<std::size_t>(d);
      out.lock_request[i] = in.lock_engaged[i] || in_window(in.est_omega(d + 1));
    }
  }
}

void Supervisor::step(const SupervisorInput& in, SupervisorOutput& out) noexcept {
  // Faults are checked every tick, whatever the phase (the ECU cannot supervise without
  // plausible wheel speeds); once latched, the abort stays.
  if (phase_ != Phase::aborted && phase_ != Phase::done) {
    bool wheel_ok = true;
    for (double w : in.wheel_speed_radps) {
      wheel_ok = wheel_ok && std::isfinite(w) && std::abs(w) <= cfg_.max_wheel_speed_radps;
    }
    const bool speed_ok =
        std::isfinite(in.speed_mps) && std::abs(in.speed_mps) <= cfg_.max_speed_mps;
    if (!wheel_ok) {
      phase_ = Phase::aborted;
      reason_ = AbortReason::wheel_speed_fault;
    } else if (!speed_ok) {
      phase_ = Phase::aborted;
      reason_ = AbortReason::speed_fault;
    } else if (const AbortReason r = check_plausibility(in); r != AbortReason::none) {
      phase_ = Phase::aborted;
      reason_ = r;
    }
  }

  const auto& w = in.wheel_speed_radps;
  const std::array<double, kDifferentials> diff{0.5 * (w[0] + w[1] - w[2] - w[3]), w[0] - w[1],
                                                w[2] - w[3]};
  if (phase_ == Phase::inactive) {
    bool spin = false;
    bool all_locked = true;
    for (int d = 0; d < kDifferentials; ++d) {
      const auto i = static_cast<std::size_t>(d);
      all_locked = all_locked && in.lock_engaged[i];
      spin = spin || (!in.lock_engaged[i] && std::abs(diff[i]) > cfg_.omega_controller_radps);
    }
    if (spin && !all_locked) {
      t_start_s_ = in.t_s;
      // After a spin_gone release the driver's integrator, wound up against the brakes, may
      // have carried the truck past the driver's speed before this spin-out: the speed
      // latched at the first activation stays the reference unless the truck is slower now.
      const bool rearmed = reason_ == AbortReason::spin_gone;
      driver_speed_mps_ =
          rearmed ? std::min(driver_speed_mps_, in.est_speed_mps) : in.est_speed_mps;
      reason_ = AbortReason::none;  // a new synchronization (after a spin_gone release)
      driver_hold_Nm_ = have_last_driver_ ? last_driver_request_Nm_ : in.driver_engine_request_Nm;
      latch_signs(in.est_omega);
      for (int d = 0; d < kDifferentials; ++d)
        spin_sign_[static_cast<std::size_t>(d)] = sign_of(in.est_omega(d + 1));
      phase_ = in.lock_engaged[kIa] ? Phase::sync_iw : Phase::sync_ia;
    }
  }
  if (phase_ == Phase::sync_ia && in.lock_engaged[kIa]) phase_ = Phase::sync_iw;
  if (phase_ == Phase::sync_iw && in.lock_engaged[kIa] && in.lock_engaged[kIwf] &&
      in.lock_engaged[kIwr]) {
    phase_ = Phase::done;
  }
  if ((phase_ == Phase::sync_ia || phase_ == Phase::sync_iw) &&
      in.t_s - t_start_s_ > cfg_.timeout_s) {
    phase_ = Phase::aborted;
    reason_ = AbortReason::timeout;
  }
  if ((phase_ == Phase::sync_ia || phase_ == Phase::sync_iw) && cfg_.spin_gone_time_s > 0.0 &&
      spin_gone(in, diff)) {
    rearm();  // released, ready for the next spin-out
  }
  if (phase_ != last_phase_) {  // a synchronization phase begins: nothing entered yet
    phase_start_s_ = in.t_s;
    entered_.fill(false);
    last_phase_ = phase_;
  }
  if (std::isfinite(in.driver_engine_request_Nm)) {
    last_driver_request_Nm_ = in.driver_engine_request_Nm;
    have_last_driver_ = true;
  }
  fill_outputs(in, out);
  if (out.controlling) {
    if (const AbortReason r = lock_switch_silent(in, out, diff); r != AbortReason::none) {
      phase_ = Phase::aborted;
      reason_ = r;
      fill_outputs(in, out);
    }
  }
  // Never a lock request for an open differential outside the engagement window, and
  // none at all for an open one unless synchronizing (after an abort or when done only the
  // engaged locks stay requested).
#if DIFFLOCK_INVARIANTS_ENABLED
  for (int d = 0; d < kDifferentials; ++d) {
    const auto i = static_cast<std::size_t>(d);
    DIFFLOCK_INVARIANT(!out.lock_request[i] || in.lock_engaged[i] ||
                       (out.controlling && in_window(in.est_omega(d + 1))));
  }
#endif
}

}  // namespace difflock::control
