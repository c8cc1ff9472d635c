#include "difflock/fmu/variables.hpp"

#include <array>
#include <cmath>

namespace difflock::fmu {

namespace {

using control::EcuDiagnostics;
using control::EcuInput;
using control::EcuOutput;

class Table {
 public:
  std::vector<Variable> v;

  /// A real field reached through `ref` (input or parameter: also settable).
  template <class Ref>
  void real(std::string name, Causality c, std::string unit, std::string description, Ref ref) {
    Variable x;
    x.name = std::move(name);
    x.type = VarType::real;
    x.causality = c;
    x.unit = std::move(unit);
    x.description = std::move(description);
    x.get = [ref](const Slots& s) { return ref(const_cast<Slots&>(s)); };
    if (c != Causality::output) x.set = [ref](Slots& s, double value) { ref(s) = value; };
    v.push_back(std::move(x));
  }
  template <class Ref>
  void boolean(std::string name, Causality c, std::string description, Ref ref) {
    Variable x;
    x.name = std::move(name);
    x.type = VarType::boolean;
    x.causality = c;
    x.description = std::move(description);
    x.get = [ref](const Slots& s) { return ref(const_cast<Slots&>(s)) ? 1.0 : 0.0; };
    if (c != Causality::output) x.set = [ref](Slots& s, double value) { ref(s) = value != 0.0; };
    v.push_back(std::move(x));
  }
  /// An integer shown through get/set functions (enums).
  void integer(std::string name, Causality c, std::string description,
               std::function<double(const Slots&)> get, std::function<void(Slots&, double)> set) {
    Variable x;
    x.name = std::move(name);
    x.type = VarType::integer;
    x.causality = c;
    x.description = std::move(description);
    x.get = std::move(get);
    x.set = std::move(set);
    v.push_back(std::move(x));
  }
};

std::string indexed(const std::string& base, int k) {
  return base + "[" + std::to_string(k + 1) + "]";
}

const char* kWheelNames[4] = {"front left", "front right", "rear left", "rear right"};
const char* kDiffNames[3] = {"inter-axle (ia)", "inter-wheel front (iw_front)",
                             "inter-wheel rear (iw_rear)"};
const char* kCoords[4] = {"avg", "ia", "iw_front", "iw_rear"};
const char* kInputsNames[5] = {"u_e (engine)", "u_b1", "u_b2", "u_b3", "u_b4"};

Table build() {
  Table t;
  const Causality in = Causality::input;
  const Causality out = Causality::output;
  const Causality par = Causality::parameter;
  // Inputs (EcuInput; t_s is the FMU's time).
  for (int k = 0; k < 4; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.real(indexed("wheel_speed_radps", k), in, "rad/s",
           std::string("measured wheel speed, driven wheel ") + std::to_string(k + 1) + " (" +
               kWheelNames[k] + "); NaN on a sensor fault",
           [i](Slots& s) -> double& { return s.in.wheel_speed_radps[i]; });
  }
  t.real("speed_mps", in, "m/s", "vehicle speed from the undriven steer-axle sensors",
         [](Slots& s) -> double& { return s.in.speed_mps; });
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.boolean(indexed("lock_engaged", k), in,
              std::string("lock-engaged switch of the ") + kDiffNames[k] + " differential",
              [i](Slots& s) -> bool& { return s.in.lock_engaged[i]; });
  }
  t.real("grade_rad", in, "rad", "known road grade, positive uphill",
         [](Slots& s) -> double& { return s.in.grade_rad; });
  t.real("driver_engine_request_Nm", in, "N.m",
         "driver's torque request at the transmission output",
         [](Slots& s) -> double& { return s.in.driver_engine_request_Nm; });
  t.real("engine_max_torque_Nm", in, "N.m", "engine's available torque at its current speed",
         [](Slots& s) -> double& { return s.in.engine_max_torque_Nm; });
  t.real("engine_torque_Nm", in, "N.m", "delivered engine torque (transmission output)",
         [](Slots& s) -> double& { return s.in.engine_torque_Nm; });
  t.real("engine_speed_rpm", in, "rpm",
         "crank speed (as on CAN); NaN when unknown (the actuator monitor then ignores the "
         "engine side of the driveline)",
         [](Slots& s) -> double& { return s.in.engine_speed_rpm; });

  // Outputs (EcuOutput).
  t.boolean("engine_override", out, "true while the ECU, not the driver, sets the engine torque",
            [](Slots& s) -> bool& { return s.out.engine_override; });
  t.real("engine_request_Nm", out, "N.m", "engine torque request (transmission output), >= 0",
         [](Slots& s) -> double& { return s.out.engine_request_Nm; });
  for (int k = 0; k < 4; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.real(indexed("brake_request_Nm", k), out, "N.m",
           std::string("brake torque request, wheel end ") + std::to_string(k + 1) + ", >= 0",
           [i](Slots& s) -> double& { return s.out.brake_request_Nm[i]; });
  }
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.boolean(indexed("lock_request", k), out,
              std::string("lock request of the ") + kDiffNames[k] + " differential",
              [i](Slots& s) -> bool& { return s.out.lock_request[i]; });
  }
  t.integer(
      "phase", out, "supervisor phase: 0 inactive, 1 sync_ia, 2 sync_iw, 3 done, 4 aborted",
      [](const Slots& s) { return static_cast<double>(static_cast<int>(s.out.phase)); }, nullptr);
  t.integer(
      "abort_reason", out,
      "why a synchronization was aborted: 0 none, 1 timeout, 2 wheel_speed_fault, "
      "3 speed_fault, 4 lock_switch_fault, 5 actuator_fault, 6 controller_fault, "
      "7 spin_gone, 8 not_synchronized",
      [](const Slots& s) { return static_cast<double>(static_cast<int>(s.out.abort_reason)); },
      nullptr);

  // Outputs (EcuDiagnostics).
  for (int k = 0; k < 4; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.real(indexed("est_omega_radps", k), out, "rad/s",
           std::string("estimated transformed wheel speed ") + kCoords[k],
           [i](Slots& s) -> double& { return s.diag.est_omega_radps[i]; });
  }
  for (int k = 0; k < 4; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.real(indexed("est_force_N", k), out, "N",
           std::string("estimated transformed tire force ") + kCoords[k],
           [i](Slots& s) -> double& { return s.diag.est_force_N[i]; });
  }
  t.real("est_speed_mps", out, "m/s", "estimated vehicle speed",
         [](Slots& s) -> double& { return s.diag.est_speed_mps; });
  t.real("est_accel_mps2", out, "m/s2", "model acceleration 4 F_avg / m - g sin(grade)",
         [](Slots& s) -> double& { return s.diag.est_accel_mps2; });
  for (int k = 0; k < 4; ++k) {
    const auto i = static_cast<std::size_t>(k);
    t.real(indexed("ref_omega_radps", k), out, "rad/s",
           std::string("reference of ") + kCoords[k] + " (0 where not controlled)",
           [i](Slots& s) -> double& { return s.diag.ref_omega_radps[i]; });
  }
  t.real("ref_avg_rate_radps2", out, "rad/s2", "rate of the average-speed reference (3.72)",
         [](Slots& s) -> double& { return s.diag.ref_avg_rate_radps2; });
  const char* limits[3] = {"u_min", "u_max", "u_request"};
  const char* limit_text[3] = {"lower limit given to the controller, ",
                               "upper limit given to the controller, ",
                               "the controller's request (0 when idle), "};
  for (int l = 0; l < 3; ++l) {
    for (int k = 0; k < 5; ++k) {
      const auto i = static_cast<std::size_t>(k);
      t.real(indexed(limits[l], k), out, "N.m", std::string(limit_text[l]) + kInputsNames[k],
             [i, l](Slots& s) -> double& {
               return l == 0 ? s.diag.u_min[i] : l == 1 ? s.diag.u_max[i] : s.diag.u_request[i];
             });
    }
  }
  t.integer(
      "controller_status", out,
      "controller step: 0 idle, 1 ok, 2 saturated, 3 qp_max_iterations, 4 qp_failed, "
      "5 bad_input",
      [](const Slots& s) {
        return static_cast<double>(static_cast<int>(s.diag.controller_status));
      },
      nullptr);
  t.integer(
      "qp_iterations", out, "QP iterations of the last step",
      [](const Slots& s) { return static_cast<double>(s.diag.qp_iterations); }, nullptr);
  t.boolean("estimate_held", out, "the estimator skipped a non-finite sample",
            [](Slots& s) -> bool& { return s.diag.estimate_held; });
  t.boolean("ia_locked_model", out, "the IA-locked model is in use",
            [](Slots& s) -> bool& { return s.diag.ia_locked_model; });
  t.real("t_active_s", out, "s", "time since activation (0 while inactive)",
         [](Slots& s) -> double& { return s.diag.t_active_s; });
  t.real("act_engine_residual_Nm", out, "N.m", "actuator monitor: delivered - predicted T_e",
         [](Slots& s) -> double& { return s.diag.act_engine_residual_Nm; });
  t.real("act_brake_residual_Nm", out, "N.m", "actuator monitor: brake statistic",
         [](Slots& s) -> double& { return s.diag.act_brake_residual_Nm; });

  // Parameters: settings the run time uses as they are (no gain depends on them).
  t.integer(
      "engine_mode", par,
      "engine-torque mode while synchronizing: 0 zero, 1 driver_hold, 2 free, 3 limit_only",
      [](const Slots& s) { return static_cast<double>(static_cast<int>(s.cal.engine_mode)); },
      [](Slots& s, double x) {
        s.cal.engine_mode = static_cast<control::EngineMode>(static_cast<int>(x));
      });
  t.integer(
      "supervisor.reference_policy", par,
      "side of the engagement window the difference references take: 0 keep_sign, "
      "1 yaw_cancel",
      [](const Slots& s) { return static_cast<double>(static_cast<int>(s.cal.supervisor.policy)); },
      [](Slots& s, double x) {
        s.cal.supervisor.policy = static_cast<control::RefSidePolicy>(static_cast<int>(x));
      });
  struct SupKey {
    const char* name;
    const char* unit;
    double control::SupervisorConfig::*member;
  };
  using S = control::SupervisorConfig;
  const SupKey sup[] = {
      {"omega_controller_radps", "rad/s", &S::omega_controller_radps},
      {"omega_lb_radps", "rad/s", &S::omega_lb_radps},
      {"omega_ub_radps", "rad/s", &S::omega_ub_radps},
      {"omega_ref_radps", "rad/s", &S::omega_ref_radps},
      {"kappa_ref", "", &S::kappa_ref},
      {"timeout_s", "s", &S::timeout_s},
      {"max_wheel_speed_radps", "rad/s", &S::max_wheel_speed_radps},
      {"max_speed_mps", "m/s", &S::max_speed_mps},
      {"plausibility_time_s", "s", &S::plausibility_time_s},
      {"plausibility_margin_mps", "m/s", &S::plausibility_margin_mps},
      {"wheel_stuck_time_s", "s", &S::wheel_stuck_time_s},
      {"lock_switch_timeout_s", "s", &S::lock_switch_timeout_s},
      {"lock_engage_time_s", "s", &S::lock_engage_time_s},
  };
  for (const SupKey& k : sup) {
    const auto m = k.member;
    t.real(std::string("supervisor.") + k.name, par, k.unit,
           std::string("[supervisor] ") + k.name + " (control/tuning_types.hpp)",
           [m](Slots& s) -> double& { return s.cal.supervisor.*m; });
  }
  t.boolean("monitor.enabled", par, "actuator monitor on",
            [](Slots& s) -> bool& { return s.cal.monitor.config.enabled; });
  struct MonKey {
    const char* name;
    const char* unit;
    double control::ActuatorMonitorConfig::*member;
  };
  using M = control::ActuatorMonitorConfig;
  const MonKey mon[] = {
      {"engine_dead_time_s", "s", &M::engine_dead_time_s},
      {"engine_lag_s", "s", &M::engine_lag_s},
      {"brake_dead_time_s", "s", &M::brake_dead_time_s},
      {"brake_lag_s", "s", &M::brake_lag_s},
      {"engine_abs_tol_Nm", "N.m", &M::engine_abs_tol_Nm},
      {"engine_rel_tol", "", &M::engine_rel_tol},
      {"engine_persist_s", "s", &M::engine_persist_s},
      {"brake_window_s", "s", &M::brake_window_s},
      {"brake_extra_Nm", "N.m", &M::brake_extra_Nm},
      {"brake_missing_Nm", "N.m", &M::brake_missing_Nm},
      {"brake_persist_s", "s", &M::brake_persist_s},
      {"baseline_tau_s", "s", &M::baseline_tau_s},
      {"baseline_max_Nm", "N.m", &M::baseline_max_Nm},
      {"brake_active_Nm", "N.m", &M::brake_active_Nm},
      {"standstill_radps", "rad/s", &M::standstill_radps},
      {"max_wheel_step_radps", "rad/s", &M::max_wheel_step_radps},
      {"max_speed_step_mps", "m/s", &M::max_speed_step_mps},
  };
  for (const MonKey& k : mon) {
    const auto m = k.member;
    t.real(std::string("monitor.") + k.name, par, k.unit,
           std::string("[monitor] ") + k.name + " (control/actuator_monitor.hpp)",
           [m](Slots& s) -> double& { return s.cal.monitor.config.*m; });
  }
  return t;
}

}  // namespace

const std::vector<Variable>& variables() {
  static const std::vector<Variable> table = build().v;
  return table;
}

const std::vector<Unit>& units() {
  static const std::vector<Unit> u = {
      {"rad/s", 0, 0, -1, 1},
      {"rad/s2", 0, 0, -2, 1},
      {"m/s", 0, 1, -1, 0},
      {"m/s2", 0, 1, -2, 0},
      {"rad", 0, 0, 0, 1},
      {"N.m", 1, 2, -2, 0},
      {"N", 1, 1, -2, 0},
      {"s", 0, 0, 1, 0},
      {"rpm", 0, 0, -1, 1, 6.283185307179586 / 60.0},
  };
  return u;
}

}  // namespace difflock::fmu
