// Run time of the ECU (part of difflock::ecu): one tick, noexcept and allocation-free.
#include "difflock/control/ecu.hpp"

#include <algorithm>
#include <cmath>

#include "difflock/common/invariant.hpp"

namespace difflock::control {

Ecu::Ecu(const Calibration& c) noexcept
    : cal_(c),
      estimator_(c.estimator, c.vehicle.mass_kg, c.vehicle.gravity_mps2),
      supervisor_(c.supervisor, c.vehicle.wheel_radius_m, Supervisor::Trusted{}),
      lqr_(c.lqr, c.Ts_s),
      mpc_(c.mpc),
      smc_(c.smc),
      mpc_act_(c.mpc_act),
      smc_exp_(c.smc_exp),
      alloc_(c.alloc),
      monitor_(c.monitor, c.vehicle.mass_kg, c.vehicle.gravity_mps2, c.Ts_s) {
  // The governor's constants from the monitor's model rows and nominal engine response
  // (supervisor.hpp, SpeedGovernor).
  const auto governor = [&c](const MonitorModelRow& row) noexcept {
    SpeedGovernor g;
    const double den = 1.0 / c.vehicle.wheel_radius_m - row.g_avg * c.vehicle.mass_kg / 4.0;
    if (!(den > 0.0)) return g;  // no rolling model: the cap releases the engine
    g.accel_per_engine_Nm = row.b_engine / den;
    g.accel_per_brake_Nm = row.b_brake / den;
    g.accel_per_sin_grade = row.g_avg * c.vehicle.mass_kg / 4.0 * c.vehicle.gravity_mps2 / den;
    g.lead_s = c.monitor.config.engine_dead_time_s + c.monitor.config.engine_lag_s + c.Ts_s;
    g.time_constant_s = 4.0 * g.lead_s;
    return g;
  };
  governor_open_ = governor(c.monitor.open);
  governor_locked_ = governor(c.monitor.locked);
}

SyncController* Ecu::active_controller() noexcept {
  switch (cal_.controller) {
    case ControllerKind::none:
      return nullptr;
    case ControllerKind::lqr:
      return &lqr_;
    case ControllerKind::mpc:
      return &mpc_;
    case ControllerKind::smc:
      return &smc_;
    case ControllerKind::mpc_act:
      return &mpc_act_;
    case ControllerKind::smc_exp:
      return &smc_exp_;
    case ControllerKind::alloc:
      return &alloc_;
  }
  return nullptr;
}

void Ecu::reset() noexcept {
  estimator_.reset();
  supervisor_.reset();
  if (SyncController* c = active_controller()) c->reset();
  monitor_.reset();
  last_engine_request_Nm_ = 0.0;
  last_brakes_.setZero();
  last_override_ = false;
  diag_ = EcuDiagnostics{};
}

void Ecu::limits(const EcuInput& in, double hold_Nm, double v_excess_mps, double accel_mps2,
                 bool ia_locked, Vec5& lo, Vec5& hi) const noexcept {
  const double emax =
      std::isfinite(in.engine_max_torque_Nm) ? std::max(0.0, in.engine_max_torque_Nm) : 0.0;
  const double driver = std::isfinite(in.driver_engine_request_Nm)
                            ? std::clamp(in.driver_engine_request_Nm, 0.0, emax)
                            : 0.0;
  double elo = 0.0;
  double ehi = 0.0;
  switch (cal_.engine_mode) {
    case EngineMode::zero:
      break;
    case EngineMode::driver_hold:
      elo = ehi = std::isfinite(hold_Nm) ? std::clamp(hold_Nm, 0.0, emax) : 0.0;
      break;
    case EngineMode::free:
      ehi = emax;
      break;
    case EngineMode::limit_only:
      ehi = cal_.limit_reference == LimitReference::live
                ? driver
                : (std::isfinite(hold_Nm) ? std::clamp(hold_Nm, 0.0, emax) : 0.0);
      break;
  }
  // supervisor.driver_speed_bound_mps: the speed governor caps the upper limit, below the
  // driver's request too (supervisor.hpp, driver_speed_cap_Nm).
  const double bound = cal_.supervisor.driver_speed_bound_mps;
  if (bound > 0.0) {
    const SpeedGovernor& g = ia_locked ? governor_locked_ : governor_open_;
    const double brakes_Nm = last_brakes_(1) + last_brakes_(2) + last_brakes_(3) + last_brakes_(4);
    ehi = std::min(ehi, driver_speed_cap_Nm(g, bound, v_excess_mps, accel_mps2, in.engine_torque_Nm,
                                            brakes_Nm, in.grade_rad));
    elo = std::min(elo, ehi);
  }
  lo(0) = elo;
  hi(0) = ehi;
  for (int i = 1; i < kInputs; ++i) {
    lo(i) = 0.0;
    hi(i) = cal_.vehicle.brake_capacity_Nm;
  }
}

void Ecu::check_output(const EcuOutput& out, const Vec5& lo, const Vec5& hi) const noexcept {
#if DIFFLOCK_INVARIANTS_ENABLED
  // Every request finite; brakes in [0, capacity] and released unless overriding; the
  // engine request ≥ 0 and, while overriding, inside the engine-mode limits of this tick.
  const double cap = cal_.vehicle.brake_capacity_Nm;
  for (double b : out.brake_request_Nm) {
    DIFFLOCK_INVARIANT(std::isfinite(b) && b >= 0.0 && b <= cap);
    DIFFLOCK_INVARIANT(out.engine_override || b == 0.0);
  }
  DIFFLOCK_INVARIANT(std::isfinite(out.engine_request_Nm) && out.engine_request_Nm >= 0.0);
  DIFFLOCK_INVARIANT(!out.engine_override ||
                     (lo(0) <= out.engine_request_Nm && out.engine_request_Nm <= hi(0)));
  DIFFLOCK_INVARIANT(!out.engine_override || out.phase == Phase::sync_ia ||
                     out.phase == Phase::sync_iw);
#else
  static_cast<void>(out);
  static_cast<void>(lo);
  static_cast<void>(hi);
#endif
}

void Ecu::tick(const EcuInput& in, EcuOutput& out) noexcept {
  // 1. Estimator: torques applied over the last period.
  Eigen::Matrix<double, estimation::kWheels + 1, 1> y;
  for (int i = 0; i < estimation::kWheels; ++i)
    y(i) = in.wheel_speed_radps[static_cast<std::size_t>(i)];
  y(estimation::kWheels) = in.speed_mps;
  Vec5 u_applied = last_brakes_;
  u_applied(0) = in.engine_torque_Nm;
  const bool ia_locked = in.lock_engaged[static_cast<std::size_t>(Diff::ia)];
  const auto est_status = estimator_.update(y, u_applied, in.grade_rad, ia_locked);
  const estimation::TireForceEstimate& est = estimator_.estimate();

  // 2. Supervisor.
  SupervisorInput sin;
  sin.t_s = in.t_s;
  sin.wheel_speed_radps = in.wheel_speed_radps;
  sin.speed_mps = in.speed_mps;
  sin.lock_engaged = in.lock_engaged;
  sin.driver_engine_request_Nm = in.driver_engine_request_Nm;
  sin.est_omega = est.omega;
  sin.est_speed_mps = est.speed_mps;
  sin.est_accel_mps2 = est.accel_mps2;
  for (int i = 0; i < kDrivenWheels; ++i)
    sin.brake_command_Nm[static_cast<std::size_t>(i)] = last_brakes_(i + 1);
  SupervisorOutput sup;
  supervisor_.step(sin, sup);
  if (sup.controlling && !estimator_.initialized())
    supervisor_.abort(AbortReason::wheel_speed_fault, sin, sup);
  std::array<double, kDrivenWheels> last_brake_requests{};
  for (int i = 0; i < kDrivenWheels; ++i)
    last_brake_requests[static_cast<std::size_t>(i)] = last_brakes_(i + 1);
  if (monitor_.update(in, last_engine_request_Nm_, last_brake_requests) != ActuatorFault::none &&
      sup.phase != Phase::done && sup.phase != Phase::aborted) {
    supervisor_.abort(AbortReason::actuator_fault, sin, sup);
  }

  // 3. Controller.
  Vec5 lo, hi;
  limits(in, sup.driver_hold_Nm, est.speed_mps - sup.driver_speed_mps, est.accel_mps2,
         est.ia_locked, lo, hi);
  Vec5 u = Vec5::Zero();
  StepInfo info;
  SyncController* const controller = active_controller();
  const bool commanding = sup.controlling && controller != nullptr;
  if (commanding) {
    if (!last_override_) controller->reset();  // fresh activation
    if (!est.ia_locked) {
      ControlProblem<4> p;
      p.omega = est.omega;
      p.force = est.force;
      p.ref = sup.ref;
      p.ref_avg_rate = sup.ref_avg_rate;
      p.u_min = lo;
      p.u_max = hi;
      p.u_applied = u_applied;
      info = controller->step(p, u);
    } else {
      ControlProblem<3> p;
      for (int i = 0; i < 3; ++i) {
        p.omega(i) = est.omega(estimation::kLockedKeep[i]);
        p.force(i) = est.force(estimation::kLockedKeep[i]);
        p.ref(i) = sup.ref(estimation::kLockedKeep[i]);
      }
      p.ref_avg_rate = sup.ref_avg_rate;
      p.u_min = lo;
      p.u_max = hi;
      p.u_applied = u_applied;
      info = controller->step(p, u);
    }
    if (info.status == ControllerStatus::qp_failed || info.status == ControllerStatus::bad_input) {
      supervisor_.abort(AbortReason::controller_fault, sin, sup);
    }
  }
  const bool override_now = sup.controlling && controller != nullptr;

  // 4. Output.
  out.phase = sup.phase;
  out.abort_reason = sup.abort_reason;
  out.lock_request = sup.lock_request;
  out.engine_override = override_now;
  if (override_now) {
    out.engine_request_Nm = u(0);
    for (int i = 0; i < kDrivenWheels; ++i)
      out.brake_request_Nm[static_cast<std::size_t>(i)] = u(i + 1);
  } else {
    out.engine_request_Nm = std::isfinite(in.driver_engine_request_Nm)
                                ? std::max(0.0, in.driver_engine_request_Nm)
                                : 0.0;
    out.brake_request_Nm.fill(0.0);
  }
  for (int i = 1; i < kInputs; ++i)
    last_brakes_(i) = out.brake_request_Nm[static_cast<std::size_t>(i - 1)];
  last_override_ = override_now;
  last_engine_request_Nm_ = out.engine_request_Nm;
  check_output(out, lo, hi);

  // Diagnostics.
  for (int i = 0; i < 4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    diag_.est_omega_radps[k] = est.omega(i);
    diag_.est_force_N[k] = est.force(i);
    diag_.ref_omega_radps[k] = sup.ref(i);
  }
  diag_.est_speed_mps = est.speed_mps;
  diag_.est_accel_mps2 = est.accel_mps2;
  diag_.ref_avg_rate_radps2 = sup.ref_avg_rate;
  for (int i = 0; i < kInputs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    diag_.u_min[k] = lo(i);
    diag_.u_max[k] = hi(i);
    diag_.u_request[k] = commanding ? u(i) : 0.0;
  }
  diag_.controller_status = commanding ? info.status : ControllerStatus::idle;
  diag_.qp_iterations = info.qp_iterations;
  diag_.estimate_held = est_status == estimation::EstimatorStatus::held;
  diag_.ia_locked_model = est.ia_locked;
  diag_.t_active_s = sup.t_active_s;
  diag_.act_engine_residual_Nm = monitor_.engine_residual_Nm();
  diag_.act_brake_residual_Nm = monitor_.brake_statistic_Nm();
}

}  // namespace difflock::control
