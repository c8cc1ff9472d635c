#include "difflock/control/tuning.hpp"

#include "difflock/control/calibration.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace difflock::control {

namespace {

/// mpc_act's longest horizon (calibration.hpp's fixed storage).
constexpr long long kMpcActMaxHorizonTicks = kMpcActMaxHorizon;

template <std::size_t N>
std::array<double, N> read_array(const ConfigTable& t, const char* key,
                                 const std::array<double, N>& fallback, NumberRule rule) {
  const std::vector<double> v =
      t.numbers(key, std::vector<double>(fallback.begin(), fallback.end()), N, rule);
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i)
    out[i] = v[i];
  return out;
}

// The thresholds of [monitor]: one list for reading, writing and the ranges.
struct MonitorKey {
  const char* key;
  double ActuatorMonitorConfig::*member;
  NumberRule rule;
};
// Torques are bounded by the largest brake (100 kN m, truck.brake_capacity_Nm's range) or
// engine torque at the transmission output; times by an hour (sim.duration_s's range),
// which also keeps every count of ECU ticks far inside an int.
constexpr double kTorque = 1e5;
constexpr double kTime = 3600.0;
const MonitorKey kMonitorKeys[] = {
    {"engine_abs_tol_Nm", &ActuatorMonitorConfig::engine_abs_tol_Nm,
     NumberRule::above(0.0, kTorque, "a torque")},
    {"engine_rel_tol", &ActuatorMonitorConfig::engine_rel_tol,
     NumberRule::closed(0.0, 10.0, "a fraction of the request")},
    {"engine_persist_s", &ActuatorMonitorConfig::engine_persist_s,
     NumberRule::above(0.0, kTime, "a time")},
    {"brake_window_s", &ActuatorMonitorConfig::brake_window_s,
     NumberRule::above(0.0, 10.0, "a few ECU ticks; see its tick range")},
    {"brake_extra_Nm", &ActuatorMonitorConfig::brake_extra_Nm,
     NumberRule::above(0.0, kTorque, "a torque")},
    {"brake_missing_Nm", &ActuatorMonitorConfig::brake_missing_Nm,
     NumberRule::above(0.0, kTorque, "a torque")},
    {"brake_persist_s", &ActuatorMonitorConfig::brake_persist_s,
     NumberRule::above(0.0, kTime, "a time")},
    {"baseline_tau_s", &ActuatorMonitorConfig::baseline_tau_s,
     NumberRule::above(0.0, kTime, "a time")},
    {"baseline_max_Nm", &ActuatorMonitorConfig::baseline_max_Nm,
     NumberRule::closed(0.0, kTorque, "a torque")},
    {"brake_active_Nm", &ActuatorMonitorConfig::brake_active_Nm,
     NumberRule::closed(0.0, kTorque, "a torque")},
    {"standstill_radps", &ActuatorMonitorConfig::standstill_radps,
     NumberRule::closed(0.0, 20.0, "a creep wheel speed")},
    {"max_wheel_step_radps", &ActuatorMonitorConfig::max_wheel_step_radps,
     NumberRule::above(0.0, 1000.0, "below the supervisor's wheel speed bound range")},
    {"max_speed_step_mps", &ActuatorMonitorConfig::max_speed_step_mps,
     NumberRule::above(0.0, 100.0, "below the supervisor's speed bound range")},
};

// Cost weights of the LQR, MPC and SMC: beyond 1e15 (or below 1e-15) relative to the unit
// weights, the Riccati equation and the QP's Hessian lose every digit of a double
// (eps = 2.2e-16); the thesis grids span 1e4..1e8.
const NumberRule kWeight = NumberRule::closed(0.0, 1e15, "a cost weight; 1e15 exhausts doubles");
const NumberRule kPositiveWeight =
    NumberRule::closed(1e-15, 1e15, "a cost weight; 1e+-15 exhaust doubles");

template <std::size_t N>
toml::array to_toml_array(const std::array<double, N>& a) {
  toml::array out;
  for (double x : a)
    out.push_back(x);
  return out;
}

}  // namespace

ControllerKind parse_controller_kind(std::string_view name, const InputLocation& where) {
  const std::vector<std::string> names{"none", "lqr", "mpc", "smc", "mpc_act", "smc_exp", "alloc"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (name == names[i]) return static_cast<ControllerKind>(i);
  }
  const std::string hint = closest_match(name, names);
  throw InputError(where, "expected one of none|lqr|mpc|smc|mpc_act|smc_exp|alloc, got '" +
                              std::string(name) + "'" +
                              (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
}

SupervisorConfig read_supervisor(const ConfigTable& t) {
  SupervisorConfig c;
  // Speed differences the supervisor acts on: a few rad/s (thesis 2.3); 100 rad/s between
  // two wheels is 50 m/s of slip at r = 0.5 m.
  const NumberRule dw = NumberRule::above(0.0, 100.0, "a wheel speed difference");
  const NumberRule time = NumberRule::above(0.0, kTime, "a time");
  c.omega_controller_radps = t.number("omega_controller_radps", c.omega_controller_radps, dw);
  c.omega_lb_radps = t.number("omega_lb_radps", c.omega_lb_radps,
                              NumberRule::closed(0.0, 100.0, "a wheel speed difference"));
  c.omega_ub_radps = t.number("omega_ub_radps", c.omega_ub_radps, dw);
  if (!(c.omega_ub_radps > c.omega_lb_radps)) {
    t.fail("omega_ub_radps", "must be greater than omega_lb_radps");
  }
  const double mid = 0.5 * (c.omega_lb_radps + c.omega_ub_radps);
  c.omega_ref_radps =
      t.number("omega_ref_radps", mid, {c.omega_lb_radps, c.omega_ub_radps, true, true});
  if (!(c.omega_controller_radps > c.omega_ub_radps)) {
    t.fail("omega_controller_radps", "must be greater than omega_ub_radps");
  }
  c.kappa_ref = t.number("kappa_ref", c.kappa_ref, {0.0, 1.0, false, true});
  c.timeout_s = t.number("timeout_s", c.timeout_s, time);
  const std::string policy =
      t.string("reference_policy", std::string(to_string(c.policy)), {"keep_sign", "yaw_cancel"});
  c.policy = policy == "keep_sign" ? RefSidePolicy::keep_sign : RefSidePolicy::yaw_cancel;
  c.max_wheel_speed_radps =
      t.number("max_wheel_speed_radps", c.max_wheel_speed_radps,
               NumberRule::above(0.0, 1000.0, "1000 rad/s is 1800 km/h at r = 0.5 m"));
  c.max_speed_mps = t.number("max_speed_mps", c.max_speed_mps,
                             NumberRule::above(0.0, 200.0, "a plausibility bound on speed"));
  c.plausibility_time_s = t.number("plausibility_time_s", c.plausibility_time_s, time);
  c.plausibility_margin_mps = t.number("plausibility_margin_mps", c.plausibility_margin_mps,
                                       NumberRule::closed(0.0, 100.0, "a speed"));
  c.wheel_stuck_time_s = t.number("wheel_stuck_time_s", c.wheel_stuck_time_s, time);
  c.lock_switch_timeout_s = t.number("lock_switch_timeout_s", c.lock_switch_timeout_s, time);
  c.lock_engage_time_s = t.number("lock_engage_time_s", c.lock_engage_time_s,
                                  NumberRule::closed(0.0, 5.0, "clutch.t_engage_s's range"));
  c.spin_gone_time_s = t.number("spin_gone_time_s", c.spin_gone_time_s,
                                NumberRule::closed(0.0, kTime, "a time, 0 for off"));
  c.driver_speed_bound_mps = t.number("driver_speed_bound_mps", c.driver_speed_bound_mps,
                                      NumberRule::closed(0.0, 100.0, "a speed, 0 for off"));
  c.window_entry_faults = t.boolean("window_entry_faults", c.window_entry_faults);
  t.finish();
  return c;
}

LqrTuning read_lqr(const ConfigTable& t) {
  LqrTuning c;
  const char* keys[6] = {"q1", "q2", "q3", "q4", "q5", "q6"};
  for (std::size_t i = 0; i < 6; ++i) {
    // All > 0: every state and integral must be seen by the cost (detectability).
    c.q[i] = t.number(keys[i], c.q[i], kPositiveWeight);
  }
  c.r = read_array(t, "r", c.r, kPositiveWeight);
  const std::string ff = t.string("feedforward", std::string(to_string(c.feedforward)),
                                  {"pinv_saturate", "allocated"});
  c.feedforward = ff == "pinv_saturate" ? LqrFeedforward::pinv_saturate : LqrFeedforward::allocated;
  c.integral_clamp = t.boolean("integral_clamp", c.integral_clamp);
  c.integral_limit_rads = t.number("integral_limit_rads", c.integral_limit_rads,
                                   NumberRule::above(0.0, 1e4, "an integral of rad/s, rad"));
  t.finish();
  return c;
}

MpcTuning read_mpc(const ConfigTable& t) {
  MpcTuning c;
  const char* keys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    c.q[i] = t.number(keys[i], c.q[i], kWeight);
  c.r = read_array(t, "r", c.r, kPositiveWeight);
  t.finish();
  return c;
}

SmcTuning read_smc(const ConfigTable& t) {
  SmcTuning c;
  const char* kkeys[3] = {"k1", "k2", "k3"};
  const char* qkeys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    c.k[i] = t.number(kkeys[i], c.k[i], NumberRule::closed(0.0, 1e6, "a sliding gain, 1/s"));
  for (std::size_t i = 0; i < 3; ++i)
    c.q[i] = t.number(qkeys[i], c.q[i], kWeight);
  c.phi_radps = t.number("phi_radps", c.phi_radps,
                         NumberRule::above(0.0, 100.0, "a boundary layer of wheel speed"));
  // > 0: B̃ᵀQB̃ has rank N < 5 inputs, so ε alone makes the SMC's QP strictly convex.
  c.effort_eps =
      t.number("effort_eps", c.effort_eps, NumberRule::closed(1e-15, 1.0, "a regularization"));
  t.finish();
  return c;
}

SmcExpTuning read_smc_exp(const ConfigTable& t) {
  SmcExpTuning c;
  const char* kkeys[3] = {"k1", "k2", "k3"};
  const char* qkeys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    c.k[i] = t.number(kkeys[i], c.k[i], NumberRule::closed(0.0, 1e6, "a sliding gain, 1/s"));
  for (std::size_t i = 0; i < 3; ++i)
    c.q[i] = t.number(qkeys[i], c.q[i], kWeight);
  c.phi_radps = t.number("phi_radps", c.phi_radps,
                         NumberRule::above(0.0, 100.0, "a boundary layer of wheel speed"));
  c.effort_eps =
      t.number("effort_eps", c.effort_eps, NumberRule::closed(1e-15, 1.0, "a regularization"));
  // δ0 > 0: the far-field gain k/δ0 stays finite; δ0 = 1 is the thesis's constant gain.
  c.delta0 = t.number("delta0", c.delta0, NumberRule::above(0.0, 1.0, "N(s)'s floor, (0, 1]"));
  c.alpha_per_radps = t.number("alpha_per_radps", c.alpha_per_radps,
                               NumberRule::closed(0.0, 1e3, "N(s)'s decay rate"));
  c.p = t.number("p", c.p, NumberRule::above(0.0, 10.0, "N(s)'s exponent"));
  c.lambda_per_s = t.number("lambda_per_s", c.lambda_per_s,
                            NumberRule::closed(0.0, 1e3, "a proportional reaching rate, 1/s"));
  t.finish();
  return c;
}

AllocTuning read_alloc(const ConfigTable& t) {
  AllocTuning c;
  c.bandwidth_radps = read_array(t, "bandwidth_radps", c.bandwidth_radps,
                                 NumberRule::closed(0.0, 1e3, "a closed-loop bandwidth, rad/s"));
  c.w_engine = t.number("w_engine", c.w_engine, kPositiveWeight);
  c.w_brake = t.number("w_brake", c.w_brake, kPositiveWeight);
  const char* keys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    c.q[i] = t.number(keys[i], c.q[i], kPositiveWeight);
  t.finish();
  return c;
}

MpcActTuning read_mpc_act(const ConfigTable& t) {
  MpcActTuning c;
  const char* keys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    c.q[i] = t.number(keys[i], c.q[i], kWeight);
  c.r_move = read_array(t, "r_move", c.r_move, kPositiveWeight);
  c.effort_eps =
      t.number("effort_eps", c.effort_eps, NumberRule::closed(0.0, 1.0, "a regularization"));
  c.horizon = static_cast<int>(t.integer("horizon", c.horizon, 1, kMpcActMaxHorizonTicks));
  const std::vector<double> b =
      t.numbers("blocks", std::vector<double>(c.blocks.begin(), c.blocks.end()), c.blocks.size(),
                NumberRule::closed(1.0, kMpcActMaxHorizonTicks, "a move block of whole ECU ticks"));
  int sum = 0;
  for (std::size_t i = 0; i < c.blocks.size(); ++i) {
    if (b[i] != std::floor(b[i])) t.fail("blocks", "expected whole numbers of ECU ticks");
    c.blocks[i] = static_cast<int>(b[i]);
    sum += c.blocks[i];
  }
  if (sum != c.horizon) {
    t.fail("blocks", "the move blocks must sum to mpc_act.horizon = " + std::to_string(c.horizon) +
                         " ticks, got " + std::to_string(sum));
  }
  t.finish();
  return c;
}

EngineConfig read_engine(const ConfigTable& t) {
  EngineConfig c;
  const std::string m = t.string("mode", std::string(to_string(c.mode)),
                                 {"zero", "driver_hold", "free", "limit_only"});
  if (m == "zero") c.mode = EngineMode::zero;
  if (m == "driver_hold") c.mode = EngineMode::driver_hold;
  if (m == "free") c.mode = EngineMode::free;
  if (m == "limit_only") c.mode = EngineMode::limit_only;
  const std::string ref =
      t.string("limit_reference", std::string(to_string(c.limit_reference)), {"held", "live"});
  c.limit_reference = ref == "held" ? LimitReference::held : LimitReference::live;
  t.finish();
  return c;
}

ActuatorMonitorConfig read_monitor(const ConfigTable& t, const ActuatorMonitorConfig& nominal) {
  ActuatorMonitorConfig c = nominal;
  c.enabled = t.boolean("enabled", c.enabled);
  for (const MonitorKey& k : kMonitorKeys)
    c.*k.member = t.number(k.key, c.*k.member, k.rule);
  t.finish();
  return c;
}

ControlConfig from_config(const ConfigTable& root, ControllerKind controller) {
  ControlConfig c;
  c.controller = controller;
  c.supervisor = read_supervisor(root.table("supervisor"));
  c.lqr = read_lqr(root.table("lqr"));
  c.mpc = read_mpc(root.table("mpc"));
  c.smc = read_smc(root.table("smc"));
  c.mpc_act = read_mpc_act(root.table("mpc_act"));
  c.smc_exp = read_smc_exp(root.table("smc_exp"));
  c.alloc = read_alloc(root.table("alloc"));
  c.engine = read_engine(root.table("engine"));
  c.monitor = read_monitor(root.table("monitor"), c.monitor);
  return c;
}

void write_supervisor(const SupervisorConfig& c, toml::table& t) {
  t.insert_or_assign("omega_controller_radps", c.omega_controller_radps);
  t.insert_or_assign("omega_lb_radps", c.omega_lb_radps);
  t.insert_or_assign("omega_ub_radps", c.omega_ub_radps);
  t.insert_or_assign("omega_ref_radps", c.omega_ref_radps);
  t.insert_or_assign("kappa_ref", c.kappa_ref);
  t.insert_or_assign("timeout_s", c.timeout_s);
  t.insert_or_assign("reference_policy", std::string(to_string(c.policy)));
  t.insert_or_assign("max_wheel_speed_radps", c.max_wheel_speed_radps);
  t.insert_or_assign("max_speed_mps", c.max_speed_mps);
  t.insert_or_assign("plausibility_time_s", c.plausibility_time_s);
  t.insert_or_assign("plausibility_margin_mps", c.plausibility_margin_mps);
  t.insert_or_assign("wheel_stuck_time_s", c.wheel_stuck_time_s);
  t.insert_or_assign("lock_switch_timeout_s", c.lock_switch_timeout_s);
  t.insert_or_assign("lock_engage_time_s", c.lock_engage_time_s);
  t.insert_or_assign("spin_gone_time_s", c.spin_gone_time_s);
  t.insert_or_assign("driver_speed_bound_mps", c.driver_speed_bound_mps);
  t.insert_or_assign("window_entry_faults", c.window_entry_faults);
}

void write_lqr(const LqrTuning& c, toml::table& t) {
  const char* keys[6] = {"q1", "q2", "q3", "q4", "q5", "q6"};
  for (std::size_t i = 0; i < 6; ++i)
    t.insert_or_assign(keys[i], c.q[i]);
  t.insert_or_assign("r", to_toml_array(c.r));
  t.insert_or_assign("feedforward", std::string(to_string(c.feedforward)));
  t.insert_or_assign("integral_clamp", c.integral_clamp);
  t.insert_or_assign("integral_limit_rads", c.integral_limit_rads);
}

void write_mpc(const MpcTuning& c, toml::table& t) {
  const char* keys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(keys[i], c.q[i]);
  t.insert_or_assign("r", to_toml_array(c.r));
}

void write_smc(const SmcTuning& c, toml::table& t) {
  const char* kkeys[3] = {"k1", "k2", "k3"};
  const char* qkeys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(kkeys[i], c.k[i]);
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(qkeys[i], c.q[i]);
  t.insert_or_assign("phi_radps", c.phi_radps);
  t.insert_or_assign("effort_eps", c.effort_eps);
}

void write_smc_exp(const SmcExpTuning& c, toml::table& t) {
  const char* kkeys[3] = {"k1", "k2", "k3"};
  const char* qkeys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(kkeys[i], c.k[i]);
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(qkeys[i], c.q[i]);
  t.insert_or_assign("phi_radps", c.phi_radps);
  t.insert_or_assign("effort_eps", c.effort_eps);
  t.insert_or_assign("delta0", c.delta0);
  t.insert_or_assign("alpha_per_radps", c.alpha_per_radps);
  t.insert_or_assign("p", c.p);
  t.insert_or_assign("lambda_per_s", c.lambda_per_s);
}

void write_alloc(const AllocTuning& c, toml::table& t) {
  t.insert_or_assign("bandwidth_radps", to_toml_array(c.bandwidth_radps));
  t.insert_or_assign("w_engine", c.w_engine);
  t.insert_or_assign("w_brake", c.w_brake);
  const char* keys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(keys[i], c.q[i]);
}

void write_mpc_act(const MpcActTuning& c, toml::table& t) {
  const char* keys[3] = {"q1", "q2", "q3"};
  for (std::size_t i = 0; i < 3; ++i)
    t.insert_or_assign(keys[i], c.q[i]);
  t.insert_or_assign("r_move", to_toml_array(c.r_move));
  t.insert_or_assign("effort_eps", c.effort_eps);
  t.insert_or_assign("horizon", static_cast<std::int64_t>(c.horizon));
  toml::array b;
  for (int x : c.blocks)
    b.push_back(static_cast<double>(x));
  t.insert_or_assign("blocks", std::move(b));
}

void write_engine(const EngineConfig& c, toml::table& t) {
  t.insert_or_assign("mode", std::string(to_string(c.mode)));
  t.insert_or_assign("limit_reference", std::string(to_string(c.limit_reference)));
}

void write_monitor(const ActuatorMonitorConfig& c, toml::table& t) {
  t.insert_or_assign("enabled", c.enabled);
  for (const MonitorKey& k : kMonitorKeys)
    t.insert_or_assign(k.key, c.*k.member);
}

void to_config(const ControlConfig& c, toml::table& root) {
  toml::table sup, lqr, mpc, smc, mpc_act, smc_exp, alloc, eng, mon;
  write_supervisor(c.supervisor, sup);
  write_lqr(c.lqr, lqr);
  write_mpc(c.mpc, mpc);
  write_smc(c.smc, smc);
  write_mpc_act(c.mpc_act, mpc_act);
  write_smc_exp(c.smc_exp, smc_exp);
  write_alloc(c.alloc, alloc);
  write_engine(c.engine, eng);
  write_monitor(c.monitor, mon);
  root.insert_or_assign("supervisor", std::move(sup));
  root.insert_or_assign("lqr", std::move(lqr));
  root.insert_or_assign("mpc", std::move(mpc));
  root.insert_or_assign("smc", std::move(smc));
  root.insert_or_assign("mpc_act", std::move(mpc_act));
  root.insert_or_assign("smc_exp", std::move(smc_exp));
  root.insert_or_assign("alloc", std::move(alloc));
  root.insert_or_assign("engine", std::move(eng));
  root.insert_or_assign("monitor", std::move(mon));
}

void validate(const ControlConfig& c) {
  // One set of rules: round-trip through the readers, which report the offending key.
  ConfigDocument doc;
  doc.file = "<control config>";
  to_config(c, doc.root);
  ConfigTable root(doc);
  (void)from_config(root, c.controller);
}

}  // namespace difflock::control
