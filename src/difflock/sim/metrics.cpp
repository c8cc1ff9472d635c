#include "difflock/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace difflock::sim {
namespace {

double brake_sum(const PlantTruth& t) noexcept {
  double s = 0.0;
  for (double b : t.T_b_Nm)
    s += std::abs(b);
  return s;
}

nlohmann::json num(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

}  // namespace

const char* abort_reason_name(control::AbortReason r) noexcept {
  using R = control::AbortReason;
  switch (r) {
    case R::none:
      return "none";
    case R::timeout:
      return "timeout";
    case R::wheel_speed_fault:
      return "wheel_speed_fault";
    case R::speed_fault:
      return "speed_fault";
    case R::lock_switch_fault:
      return "lock_switch_fault";
    case R::actuator_fault:
      return "actuator_fault";
    case R::controller_fault:
      return "controller_fault";
    case R::spin_gone:
      return "spin_gone";
    case R::not_synchronized:
      return "not_synchronized";
  }
  return "unknown";
}

const char* phase_name(control::Phase p) noexcept {
  using P = control::Phase;
  switch (p) {
    case P::inactive:
      return "inactive";
    case P::sync_ia:
      return "sync_ia";
    case P::sync_iw:
      return "sync_iw";
    case P::done:
      return "done";
    case P::aborted:
      return "aborted";
  }
  return "unknown";
}

std::string failure_reason(const Metrics& m) {
  if (m.synchronized) return {};
  switch (m.end) {
    case EndReason::aborted:
      return std::string("aborted:") + abort_reason_name(m.abort_reason);
    case EndReason::stopped:
      return "stopped";
    case EndReason::stalled:
      return "stalled";
    case EndReason::plant_fault:
      return "plant:non_finite";
    case EndReason::timeout:
    case EndReason::synchronized:  // end_on_lock off and not all locked: ran out of time
      return m.activated ? "timeout" : "never_activated";
    case EndReason::road_end:
      return m.activated ? "road_end" : "never_activated";
  }
  return "unknown";
}

nlohmann::json to_json(const Metrics& m) {
  nlohmann::json j;
  j["synchronized"] = m.synchronized;
  const std::string f = failure_reason(m);
  j["failure"] = f.empty() ? nlohmann::json(nullptr) : nlohmann::json(f);
  // Separate from `failure`: a supervisor abort after every clutch engaged (a lock switch that
  // never reports) leaves a synchronized run whose failure is null.
  j["abort_reason"] = m.end == EndReason::aborted
                          ? nlohmann::json(abort_reason_name(m.abort_reason))
                          : nlohmann::json(nullptr);
  j["t_start_s"] = num(m.t_start_s);
  j["t_end_s"] = num(m.t_end_s);
  j["t_sync_s"] = num(m.t_sync_s);
  j["v_loss_mps"] = num(m.v_loss_mps);
  j["jerk_rms_mps3"] = num(m.jerk_rms_mps3);
  j["brake_impulse_Nms"] = num(m.brake_impulse_Nms);
  j["engine_impulse_Nms"] = num(m.engine_impulse_Nms);
  j["lock_times_s"] = {{"ia", num(m.lock_times_s[0])},
                       {"iw_front", num(m.lock_times_s[1])},
                       {"iw_rear", num(m.lock_times_s[2])}};
  j["shock_energy_J"] = num(m.shock_energy_J);
  j["peak_yaw_moment_Nm"] = num(m.peak_yaw_moment_Nm);
  j["peak_brake_torque_Nm"] = num(m.peak_brake_torque_Nm);
  j["peak_brake_request_Nm"] = num(m.peak_brake_request_Nm);
  j["overspeed_max_mps"] = num(m.overspeed_max_mps);
  return j;
}

void MetricsWindow::track_peaks(const PlantTruth& now) noexcept {
  peak_yaw_ = std::max(peak_yaw_, std::abs(now.yaw_moment_Nm));
  for (double b : now.T_b_Nm)
    peak_brake_ = std::max(peak_brake_, std::abs(b));
}

void MetricsWindow::open(const PlantTruth& now) noexcept {
  const double overspeed = overspeed_;  // tracked by the ECU's phase, not by the window
  *this = MetricsWindow{};
  overspeed_ = overspeed;
  open_ = opened_ = true;
  t0_ = t1_ = now.t_s;
  v0_ = v1_ = now.v_mps;
  shock0_ = shock1_ = now.shock_energy_J;
  a_prev_ = now.a_mps2;
  e_prev_ = std::abs(now.T_e_Nm);
  b_prev_ = brake_sum(now);
  track_peaks(now);
}

void MetricsWindow::add_step(const PlantTruth& now, double h_s) noexcept {
  if (!open_) return;
  const double j = (now.a_mps2 - a_prev_) / h_s;
  jerk_sq_int_ += j * j * h_s;
  const double e = std::abs(now.T_e_Nm);
  const double b = brake_sum(now);
  engine_int_ += 0.5 * (e_prev_ + e) * h_s;
  brake_int_ += 0.5 * (b_prev_ + b) * h_s;
  a_prev_ = now.a_mps2;
  e_prev_ = e;
  b_prev_ = b;
  t1_ = now.t_s;
  v1_ = now.v_mps;
  shock1_ = now.shock_energy_J;
  track_peaks(now);
}

void MetricsWindow::add_requests(const std::array<double, 4>& brake_request_Nm) noexcept {
  if (!open_) return;
  for (double b : brake_request_Nm)
    peak_request_ = std::max(peak_request_, std::abs(b));
}

void MetricsWindow::add_overspeed(double excess_mps) noexcept {
  if (excess_mps > overspeed_) overspeed_ = excess_mps;  // false for NaN
}

void MetricsWindow::close(const PlantTruth& now) noexcept {
  if (!open_) return;
  t1_ = now.t_s;
  v1_ = now.v_mps;
  shock1_ = now.shock_energy_J;
  open_ = false;
}

void MetricsWindow::write(Metrics& m, bool synchronized) const noexcept {
  m.overspeed_max_mps = std::isfinite(overspeed_) ? overspeed_ : Metrics::kNaN;
  m.activated = opened_;
  if (!opened_) return;
  const double dt = t1_ - t0_;
  m.t_start_s = t0_;
  m.t_end_s = synchronized ? t1_ : Metrics::kNaN;
  m.t_sync_s = synchronized ? dt : Metrics::kNaN;
  m.v_loss_mps = v0_ - v1_;
  m.jerk_rms_mps3 = dt > 0.0 ? std::sqrt(jerk_sq_int_ / dt) : 0.0;
  m.brake_impulse_Nms = brake_int_;
  m.engine_impulse_Nms = engine_int_;
  m.shock_energy_J = shock1_ - shock0_;
  m.peak_yaw_moment_Nm = peak_yaw_;
  m.peak_brake_torque_Nm = peak_brake_;
  m.peak_brake_request_Nm = peak_request_;
}

}  // namespace difflock::sim
