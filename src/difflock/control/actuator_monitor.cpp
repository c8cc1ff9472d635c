// Run time of the actuator monitor (part of difflock::ecu): allocation-free, noexcept.
#include "difflock/control/actuator_monitor.hpp"

#include <algorithm>
#include <cmath>

namespace difflock::control {

namespace {
constexpr double kRpmToRadps = 6.283185307179586 / 60.0;
}  // namespace

int ActuatorMonitor::ticks_of(double t_s, double Ts_s) noexcept {
  return static_cast<int>(std::lround(t_s / Ts_s));
}

int ActuatorMonitor::brake_window_ticks(double window_s, double Ts_s) noexcept {
  return ticks_of(window_s, Ts_s);
}

ActuatorMonitor::ActuatorMonitor(const MonitorCalibration& c, double mass_kg, double gravity_mps2,
                                 double Ts_s) noexcept
    : cfg_(c.config),
      open_(c.open),
      locked_(c.locked),
      mass_kg_(mass_kg),
      gravity_(gravity_mps2),
      Ts_(Ts_s) {
  setup();
}

void ActuatorMonitor::setup() noexcept {
  delay_e_ = std::clamp(ticks_of(cfg_.engine_dead_time_s, Ts_), 0, kMaxDelay);
  delay_b_ = std::clamp(ticks_of(cfg_.brake_dead_time_s, Ts_), 0, kMaxDelay);
  window_ = std::clamp(brake_window_ticks(cfg_.brake_window_s, Ts_), kMinWindow, kMaxWindow);
  persist_e_ = std::max(1, ticks_of(cfg_.engine_persist_s, Ts_));
  persist_b_ = std::max(1, ticks_of(cfg_.brake_persist_s, Ts_));
  alpha_e_ = cfg_.engine_lag_s > 0.0 ? 1.0 - std::exp(-Ts_ / cfg_.engine_lag_s) : 1.0;
  alpha_b_ = cfg_.brake_lag_s > 0.0 ? 1.0 - std::exp(-Ts_ / cfg_.brake_lag_s) : 1.0;
  reset();
}

void ActuatorMonitor::reset() noexcept {
  primed_ = false;
  fault_ = ActuatorFault::none;
  engine_count_ = 0;
  engine_residual_ = engine_threshold_ = 0.0;
  baseline_ = 0.0;
  peak_engine_ = peak_extra_ = peak_missing_ = 0.0;
  line_pos_ = 0;
  eng_pred_ = 0.0;
  brk_pred_.fill(0.0);
  gov_int_rad_ = 0.0;
  released_ = false;
  restart_window();
}

void ActuatorMonitor::restart_window() noexcept {
  s_ = 0.0;
  ring_pos_ = 0;
  ring_fill_ = 0;
  brake_count_ = 0;
  brake_residual_ = 0.0;
  brake_stat_ = 0.0;
}

ActuatorFault ActuatorMonitor::update(
    const EcuInput& in, double engine_request_Nm,
    const std::array<double, kDrivenWheels>& brake_request_Nm) noexcept {
  if (!cfg_.enabled || fault_ != ActuatorFault::none) return fault_;
  bool finite = std::isfinite(in.speed_mps) && std::isfinite(in.engine_torque_Nm) &&
                std::isfinite(in.engine_max_torque_Nm) && std::isfinite(in.grade_rad) &&
                std::isfinite(engine_request_Nm);
  for (int i = 0; i < kDrivenWheels; ++i) {
    const auto k = static_cast<std::size_t>(i);
    finite = finite && std::isfinite(in.wheel_speed_radps[k]) && std::isfinite(brake_request_Nm[k]);
  }
  if (!finite) {
    // Nothing to compare; the supervisor owns non-finite signals. Start over when they
    // return (the predictions restart from the measured engine torque).
    primed_ = false;
    engine_count_ = 0;
    restart_window();
    return fault_;
  }
  if (!primed_) {
    // Steady state at the first sample: the engine delivers what it was last asked for,
    // no brake is applied.
    eng_pred_ = in.engine_torque_Nm;
    eng_line_.fill(in.engine_torque_Nm);
    for (auto& line : brk_line_)
      line.fill(0.0);
    brk_pred_.fill(0.0);
    last_w_ = in.wheel_speed_radps;
    last_v_ = in.speed_mps;
    last_engine_Nm_ = in.engine_torque_Nm;
    last_rpm_ = in.engine_speed_rpm;
    primed_ = true;
    return fault_;
  }
  // The engine speed signal, when there is one (this tick and the last).
  const bool have_rpm =
      cfg_.gear_ratio > 0.0 && std::isfinite(in.engine_speed_rpm) && in.engine_speed_rpm >= 0.0;
  const bool had_rpm = cfg_.gear_ratio > 0.0 && std::isfinite(last_rpm_) && last_rpm_ >= 0.0;

  // The engine's idle governor over the last period (the plant's law, actuator_monitor.hpp),
  // on the mean crank speed of the period.
  // The AMT releases at the first plant step below clutch_release_rpm: within the last
  // period at the crossing of the sampled speed (linear between the samples), so the
  // period's request is the governor's for the rest of it.
  double governor_Nm = 0.0;
  const bool released = released_;
  double engaged_share = 1.0;  // of the last period before the release
  if (have_rpm && had_rpm && cfg_.idle_rpm > 0.0) {
    if (!released_ && in.engine_speed_rpm < cfg_.clutch_release_rpm) {
      released_ = true;
      const double drop = last_rpm_ - in.engine_speed_rpm;
      engaged_share =
          drop > 0.0 ? std::clamp((last_rpm_ - cfg_.clutch_release_rpm) / drop, 0.0, 1.0) : 0.0;
    }
    const double eta_ig = cfg_.gear_ratio * cfg_.gearbox_efficiency;
    const double limit_crank = std::max(in.engine_max_torque_Nm, 0.0) / eta_ig;
    const double err = (cfg_.idle_rpm - 0.5 * (in.engine_speed_rpm + last_rpm_)) * kRpmToRadps;
    const double ki = cfg_.governor_ki_Nm_per_rad;
    gov_int_rad_ = std::clamp(gov_int_rad_ + err * Ts_, 0.0, ki > 0.0 ? limit_crank / ki : 0.0);
    governor_Nm =
        std::clamp(cfg_.governor_kp_Nm_per_radps * err + ki * gov_int_rad_, 0.0, limit_crank) *
        eta_ig;
  }

  // Actuator predictions over the last period: the request of `delay` ticks before it.
  line_pos_ = (line_pos_ + 1) % (kMaxDelay + 1);
  const auto p = static_cast<std::size_t>(line_pos_);
  // The engine follows the governor's floor under the request, or the governor alone once
  // the AMT has released the clutch.
  const double driven = std::max(std::max(engine_request_Nm, 0.0), governor_Nm);
  eng_line_[p] =
      released ? governor_Nm : engaged_share * driven + (1.0 - engaged_share) * governor_Nm;
  const auto de =
      static_cast<std::size_t>((line_pos_ - delay_e_ + kMaxDelay + 1) % (kMaxDelay + 1));
  const auto db =
      static_cast<std::size_t>((line_pos_ - delay_b_ + kMaxDelay + 1) % (kMaxDelay + 1));
  eng_pred_ += alpha_e_ * (eng_line_[de] - eng_pred_);
  double brake_sum_Nm = 0.0;
  bool braked_standstill = false;
  for (int i = 0; i < kDrivenWheels; ++i) {
    const auto k = static_cast<std::size_t>(i);
    brk_line_[k][p] = std::max(brake_request_Nm[k], 0.0);
    const double before = brk_pred_[k];
    brk_pred_[k] += alpha_b_ * (brk_line_[k][db] - brk_pred_[k]);
    brake_sum_Nm += 0.5 * (before + brk_pred_[k]);
    braked_standstill =
        braked_standstill || (std::max(before, brk_pred_[k]) > cfg_.brake_active_Nm &&
                              std::abs(in.wheel_speed_radps[k]) < cfg_.standstill_radps);
  }

  // 1. Engine.
  const double predicted = std::min(eng_pred_, std::max(in.engine_max_torque_Nm, 0.0));
  engine_residual_ = in.engine_torque_Nm - predicted;
  engine_threshold_ =
      cfg_.engine_abs_tol_Nm +
      cfg_.engine_rel_tol * std::max(std::abs(predicted), std::abs(in.engine_torque_Nm));
  const double engine_ratio = std::abs(engine_residual_) / engine_threshold_;
  peak_engine_ = std::max(peak_engine_, engine_ratio);
  engine_count_ = engine_ratio > 1.0 ? engine_count_ + 1 : 0;

  // 2. Brakes: the average channel against the vehicle speed.
  bool jump = false;
  Eigen::Vector4d dw;
  for (int i = 0; i < kDrivenWheels; ++i) {
    const auto k = static_cast<std::size_t>(i);
    dw(i) = in.wheel_speed_radps[k] - last_w_[k];
    jump = jump || std::abs(dw(i)) > cfg_.max_wheel_step_radps;
  }
  const double dv = in.speed_mps - last_v_;
  jump = jump || std::abs(dv) > cfg_.max_speed_step_mps;
  last_w_ = in.wheel_speed_radps;
  last_v_ = in.speed_mps;
  if (jump || braked_standstill || have_rpm != had_rpm) {
    restart_window();
  } else {
    const Row& r = in.lock_engaged[static_cast<std::size_t>(Diff::ia)] ? locked_ : open_;
    const double c = r.g_avg * mass_kg_ / 4.0;
    const double drive = r.b_engine * 0.5 * (in.engine_torque_Nm + last_engine_Nm_) +
                         r.b_brake * brake_sum_Nm + c * gravity_ * std::sin(in.grade_rad);
    // The momentum-weighted speed change (the wheel-end average alone without an engine
    // speed).
    const double dw_avg = r.t_avg.dot(dw);
    const double dw_m = have_rpm ? r.k_avg * dw_avg + r.k_out * (in.engine_speed_rpm - last_rpm_) *
                                                          kRpmToRadps / cfg_.gear_ratio
                                 : dw_avg;
    s_ += dw_m - c * dv - Ts_ * drive;
    ring_[static_cast<std::size_t>(ring_pos_)] = s_;
    if (++ring_pos_ == window_) ring_pos_ = 0;
    ring_fill_ = std::min(ring_fill_ + 1, window_);
    if (ring_fill_ == window_) {
      // Least-squares slope over the window; the oldest sample sits at ring_pos_.
      const double n = static_cast<double>(window_);
      const double j_mean = 0.5 * (n - 1.0);
      double s_mean = 0.0;
      for (int j = 0; j < window_; ++j)
        s_mean += ring_[static_cast<std::size_t>(j)];
      s_mean /= n;
      // In two runs (ring_pos_ to the end, then from the start) instead of a modulo per
      // sample: the same terms in the same order.
      double num = 0.0;
      const int tail = window_ - ring_pos_;
      for (int j = 0; j < tail; ++j) {
        const auto idx = static_cast<std::size_t>(ring_pos_ + j);
        num += (static_cast<double>(j) - j_mean) * (ring_[idx] - s_mean);
      }
      for (int j = tail; j < window_; ++j) {
        const auto idx = static_cast<std::size_t>(j - tail);
        num += (static_cast<double>(j) - j_mean) * (ring_[idx] - s_mean);
      }
      const double slope = num / (n * (n * n - 1.0) / 12.0) / Ts_;
      brake_residual_ = slope / r.b_brake;
      const double d = brake_residual_ - baseline_;
      brake_stat_ = d;
      peak_extra_ = std::max(peak_extra_, d / cfg_.brake_extra_Nm);
      peak_missing_ = std::max(peak_missing_, -d / cfg_.brake_missing_Nm);
      const bool out = d > cfg_.brake_extra_Nm || -d > cfg_.brake_missing_Nm;
      brake_count_ = out ? brake_count_ + 1 : 0;
      // The resistances drift with speed and surface: learn them while no brake is asked
      // for (then ΔT is the resistance plus any stuck-on brake, hence the bound).
      if (!out && brake_sum_Nm < cfg_.brake_active_Nm) {
        baseline_ += Ts_ / cfg_.baseline_tau_s * (brake_residual_ - baseline_);
        baseline_ = std::clamp(baseline_, 0.0, cfg_.baseline_max_Nm);
      }
    }
  }
  last_engine_Nm_ = in.engine_torque_Nm;
  last_rpm_ = in.engine_speed_rpm;

  if (engine_count_ >= persist_e_) {
    fault_ = ActuatorFault::engine;
  } else if (brake_count_ >= persist_b_) {
    fault_ = ActuatorFault::brake;
  }
  return fault_;
}

}  // namespace difflock::control
