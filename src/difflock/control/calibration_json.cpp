// The JSON form of a Calibration: one field list per struct (visit_*), walked by a writer
// and by a validating reader, so a new field is one line in its visit_* function.
#include "difflock/control/calibration_json.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "difflock/common/error.hpp"

namespace difflock::control {

namespace {

using Json = nlohmann::ordered_json;

constexpr const char* kFormat = "difflock-ecu-calibration";
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A number's allowed range, with its reason (the ranges of control/tuning.cpp).
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;
  const char* why = nullptr;
  bool accepts(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  std::string describe() const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "a number in %c%.17g, %.17g%c%s%s%s", lo_open ? '(' : '[', lo,
                  hi, hi_open ? ')' : ']', why ? " (" : "", why ? why : "", why ? ")" : "");
    return buf;
  }
};
Range closed(double lo, double hi, const char* why = nullptr) {
  return {lo, hi, false, false, why};
}
Range above(double lo, double hi, const char* why = nullptr) {
  return {lo, hi, true, false, why};
}
const Range kAny{};
// Torques up to the largest brake (truck.brake_capacity_Nm's range), times up to an hour
// (sim.duration_s's range), as in control/tuning.cpp.
constexpr double kTorque = 1e5;
constexpr double kTime = 3600.0;
const Range kTimeRange = above(0.0, kTime, "a time");
const Range kDw = above(0.0, 100.0, "a wheel speed difference");

template <class E>
struct Choice {
  const char* name;
  E value;
};
const Choice<ControllerKind> kControllers[] = {
    {"none", ControllerKind::none},       {"lqr", ControllerKind::lqr},
    {"mpc", ControllerKind::mpc},         {"smc", ControllerKind::smc},
    {"mpc_act", ControllerKind::mpc_act}, {"smc_exp", ControllerKind::smc_exp},
    {"alloc", ControllerKind::alloc}};
const Choice<EngineMode> kEngineModes[] = {{"zero", EngineMode::zero},
                                           {"driver_hold", EngineMode::driver_hold},
                                           {"free", EngineMode::free},
                                           {"limit_only", EngineMode::limit_only}};
const Choice<LimitReference> kLimitReferences[] = {{"held", LimitReference::held},
                                                   {"live", LimitReference::live}};
const Choice<LqrFeedforward> kFeedforwards[] = {{"pinv_saturate", LqrFeedforward::pinv_saturate},
                                                {"allocated", LqrFeedforward::allocated}};
// The first entry is the default an optional_choice leaves unwritten.
const Choice<estimation::ForceModel> kForceModels[] = {
    {"random_walk", estimation::ForceModel::random_walk},
    {"integrated_random_walk", estimation::ForceModel::integrated_random_walk}};
const Choice<estimation::BrakeInput> kBrakeInputs[] = {
    {"request", estimation::BrakeInput::request},
    {"actuator_model", estimation::BrakeInput::actuator_model}};
const Choice<RefSidePolicy> kPolicies[] = {{"keep_sign", RefSidePolicy::keep_sign},
                                           {"yaw_cancel", RefSidePolicy::yaw_cancel}};

std::string number_text(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// ---- writer ----------------------------------------------------------------------------

class Writer {
 public:
  explicit Writer(Json& j) : j_(j) {}
  void number(const char* key, double& x, const Range& = kAny) { j_[key] = x; }
  void integer(const char* key, int& x, int, int) { j_[key] = x; }
  void flag(const char* key, bool& b) { j_[key] = b; }
  void text(const char* key, std::string& s) { j_[key] = s; }
  template <class E, std::size_t K>
  void choice(const char* key, E& e, const Choice<E> (&choices)[K]) {
    for (const auto& c : choices)
      if (c.value == e) j_[key] = c.name;
  }
  /// Written only when not choices[0] (the default).
  template <class E, std::size_t K>
  void optional_choice(const char* key, E& e, const Choice<E> (&choices)[K]) {
    if (e != choices[0].value) choice(key, e, choices);
  }
  template <int R, int C>
  void matrix(const char* key, Eigen::Matrix<double, R, C>& m) {
    Json rows = Json::array();
    for (int i = 0; i < R; ++i) {
      Json row = Json::array();
      for (int k = 0; k < C; ++k)
        row.push_back(m(i, k));
      if constexpr (C == 1) {
        rows.push_back(m(i, 0));
      } else {
        rows.push_back(std::move(row));
      }
    }
    j_[key] = std::move(rows);
  }
  template <std::size_t N>
  void numbers(const char* key, std::array<double, N>& a, const Range& = kAny) {
    Json arr = Json::array();
    for (double x : a)
      arr.push_back(x);
    j_[key] = std::move(arr);
  }
  template <class F>
  void object(const char* key, F&& fields) {
    Json sub = Json::object();
    Writer w(sub);
    fields(w);
    j_[key] = std::move(sub);
  }

 private:
  Json& j_;
};

// ---- reader ----------------------------------------------------------------------------

class Reader {
 public:
  Reader(const Json& j, const std::string& source, std::string path)
      : j_(j), source_(source), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw InputError(InputLocation{source_, 0, dotted(key)}, problem);
  }

  void number(const char* key, double& x, const Range& range = kAny) {
    const Json& v = get(key);
    x = to_number(v, key);
    if (!range.accepts(x)) fail(key, "expected " + range.describe() + ", got " + number_text(x));
  }
  void integer(const char* key, int& x, int lo, int hi) {
    const Json& v = get(key);
    if (!v.is_number_integer()) fail(key, "expected an integer, got " + std::string(v.type_name()));
    const auto n = v.get<long long>();
    if (n < lo || n > hi) {
      fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                    "], got " + std::to_string(n));
    }
    x = static_cast<int>(n);
  }
  void flag(const char* key, bool& b) {
    const Json& v = get(key);
    if (!v.is_boolean()) fail(key, "expected true or false, got " + std::string(v.type_name()));
    b = v.get<bool>();
  }
  void text(const char* key, std::string& s) {
    const Json& v = get(key);
    if (!v.is_string()) fail(key, "expected a string, got " + std::string(v.type_name()));
    s = v.get<std::string>();
  }
  template <class E, std::size_t K>
  void choice(const char* key, E& e, const Choice<E> (&choices)[K]) {
    const Json& v = get(key);
    std::string names;
    for (const auto& c : choices) {
      if (v.is_string() && v.get<std::string>() == c.name) {
        e = c.value;
        return;
      }
      names += (names.empty() ? "" : "|") + std::string(c.name);
    }
    fail(key, "expected one of " + names + ", got " + excerpt(v));
  }
  /// Absent: choices[0] (the default). Present: must be one of them.
  template <class E, std::size_t K>
  void optional_choice(const char* key, E& e, const Choice<E> (&choices)[K]) {
    if (j_.find(key) == j_.end()) {
      seen_.insert(key);
      e = choices[0].value;
      return;
    }
    choice(key, e, choices);
  }
  template <int R, int C>
  void matrix(const char* key, Eigen::Matrix<double, R, C>& m) {
    const Json& v = get(key);
    if (!v.is_array() || v.size() != R)
      fail(key, "expected " + shape(R, C) + ", got " + excerpt(v));
    for (int i = 0; i < R; ++i) {
      const Json& row = v[static_cast<std::size_t>(i)];
      if constexpr (C == 1) {
        m(i, 0) = to_number(row, key);
      } else {
        if (!row.is_array() || row.size() != C)
          fail(key,
               "expected " + shape(R, C) + ": row " + std::to_string(i) + " is " + excerpt(row));
        for (int k = 0; k < C; ++k)
          m(i, k) = to_number(row[static_cast<std::size_t>(k)], key);
      }
    }
  }
  template <std::size_t N>
  void numbers(const char* key, std::array<double, N>& a, const Range& range = kAny) {
    const Json& v = get(key);
    if (!v.is_array() || v.size() != N)
      fail(key, "expected an array of " + std::to_string(N) + " numbers, got " + excerpt(v));
    for (std::size_t i = 0; i < N; ++i) {
      a[i] = to_number(v[i], key);
      if (!range.accepts(a[i]))
        fail(key, "expected " + range.describe() + ", got " + number_text(a[i]));
    }
  }
  template <class F>
  void object(const char* key, F&& fields) {
    const Json& v = get(key);
    if (!v.is_object()) fail(key, "expected an object, got " + std::string(v.type_name()));
    Reader r(v, source_, dotted(key));
    fields(r);
    r.finish();
  }
  /// Every key of the object must have been read.
  void finish() const {
    for (const auto& item : j_.items()) {
      if (!seen_.count(item.key()))
        fail(item.key(), "unknown key (not part of calibration version " +
                             std::to_string(kCalibrationVersion) + ")");
    }
  }

 private:
  std::string dotted(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const Json& get(const char* key) {
    seen_.insert(key);
    const auto it = j_.find(key);
    if (it == j_.end()) fail(key, "missing");
    return *it;
  }
  double to_number(const Json& v, const char* key) const {
    if (!v.is_number()) fail(key, "expected a number, got " + excerpt(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "expected a finite number");
    return x;
  }
  static std::string shape(int r, int c) {
    return c == 1 ? "an array of " + std::to_string(r) + " numbers"
                  : "a " + std::to_string(r) + "x" + std::to_string(c) + " matrix (" +
                        std::to_string(r) + " rows of " + std::to_string(c) + " numbers)";
  }
  static std::string excerpt(const Json& v) {
    return escaped_excerpt(v.dump(), 60, ExcerptBytes::ascii_only);
  }

  const Json& j_;
  const std::string& source_;
  std::string path_;
  std::set<std::string> seen_;
};

// ---- the field lists (one line per field) ----------------------------------------------

template <class V>
void visit_vehicle(V& v, CalibrationVehicle& c) {
  v.number("mass_kg", c.mass_kg, above(0.0, 1e6, "a vehicle mass"));
  v.number("gravity_mps2", c.gravity_mps2, above(0.0, 100.0, "a gravitational acceleration"));
  v.number("wheel_radius_m", c.wheel_radius_m, above(0.0, 5.0, "a rolling radius"));
  v.number("brake_capacity_Nm", c.brake_capacity_Nm, above(0.0, kTorque, "a brake torque"));
}

template <class V>
void visit_supervisor(V& v, SupervisorConfig& c) {
  v.number("omega_controller_radps", c.omega_controller_radps, kDw);
  v.number("omega_lb_radps", c.omega_lb_radps, closed(0.0, 100.0, "a wheel speed difference"));
  v.number("omega_ub_radps", c.omega_ub_radps, kDw);
  v.number("omega_ref_radps", c.omega_ref_radps, closed(0.0, 100.0, "a wheel speed difference"));
  v.number("kappa_ref", c.kappa_ref, {0.0, 1.0, false, true, "a slip"});
  v.number("timeout_s", c.timeout_s, kTimeRange);
  v.choice("reference_policy", c.policy, kPolicies);
  v.number("max_wheel_speed_radps", c.max_wheel_speed_radps,
           above(0.0, 1000.0, "1000 rad/s is 1800 km/h at r = 0.5 m"));
  v.number("max_speed_mps", c.max_speed_mps, above(0.0, 200.0, "a plausibility bound on speed"));
  v.number("plausibility_time_s", c.plausibility_time_s, kTimeRange);
  v.number("plausibility_margin_mps", c.plausibility_margin_mps, closed(0.0, 100.0, "a speed"));
  v.number("wheel_stuck_time_s", c.wheel_stuck_time_s, kTimeRange);
  v.number("lock_switch_timeout_s", c.lock_switch_timeout_s, kTimeRange);
  v.number("lock_engage_time_s", c.lock_engage_time_s,
           closed(0.0, 5.0, "clutch.t_engage_s's range"));
  v.number("spin_gone_time_s", c.spin_gone_time_s, closed(0.0, kTime, "a time (0: off)"));
  v.number("driver_speed_bound_mps", c.driver_speed_bound_mps,
           closed(0.0, 100.0, "a speed (0: off)"));
  v.flag("window_entry_faults", c.window_entry_faults);
}

template <class V>
void visit_monitor_row(V& v, MonitorModelRow& r) {
  v.number("b_engine", r.b_engine);
  v.number("b_brake", r.b_brake, {-kInf, 0.0, false, true, "brakes slow the wheels"});
  v.number("g_avg", r.g_avg);
  v.matrix("t_avg", r.t_avg);
  v.number("k_avg", r.k_avg, above(0.0, 1.0, "a momentum weight"));
  v.number("k_out", r.k_out, closed(0.0, 1.0, "a momentum weight"));
}

template <class V>
void visit_monitor(V& v, MonitorCalibration& m) {
  ActuatorMonitorConfig& c = m.config;
  const Range torque = above(0.0, kTorque, "a torque");
  const Range torque0 = closed(0.0, kTorque, "a torque");
  const Range delay = closed(0.0, 1.0, "an actuator dead time or lag");
  v.flag("enabled", c.enabled);
  v.number("engine_dead_time_s", c.engine_dead_time_s, delay);
  v.number("engine_lag_s", c.engine_lag_s, delay);
  v.number("brake_dead_time_s", c.brake_dead_time_s, delay);
  v.number("brake_lag_s", c.brake_lag_s, delay);
  v.number("engine_abs_tol_Nm", c.engine_abs_tol_Nm, torque);
  v.number("engine_rel_tol", c.engine_rel_tol, closed(0.0, 10.0, "a fraction of the request"));
  v.number("engine_persist_s", c.engine_persist_s, kTimeRange);
  v.number("brake_window_s", c.brake_window_s, above(0.0, 10.0, "a few ECU ticks"));
  v.number("brake_extra_Nm", c.brake_extra_Nm, torque);
  v.number("brake_missing_Nm", c.brake_missing_Nm, torque);
  v.number("brake_persist_s", c.brake_persist_s, kTimeRange);
  v.number("baseline_tau_s", c.baseline_tau_s, kTimeRange);
  v.number("baseline_max_Nm", c.baseline_max_Nm, torque0);
  v.number("brake_active_Nm", c.brake_active_Nm, torque0);
  v.number("standstill_radps", c.standstill_radps, closed(0.0, 20.0, "a creep wheel speed"));
  v.number("max_wheel_step_radps", c.max_wheel_step_radps, above(0.0, 1000.0, "a wheel speed"));
  v.number("max_speed_step_mps", c.max_speed_step_mps, above(0.0, 100.0, "a speed"));
  v.number("gear_ratio", c.gear_ratio, closed(0.0, 100.0, "a gearbox ratio (0: no engine speed)"));
  v.number("gearbox_efficiency", c.gearbox_efficiency, above(0.0, 1.0, "an efficiency"));
  v.number("idle_rpm", c.idle_rpm, closed(0.0, 3000.0, "an idle speed (0: no governor)"));
  v.number("governor_kp_Nm_per_radps", c.governor_kp_Nm_per_radps, closed(0.0, 1e5, "a gain"));
  v.number("governor_ki_Nm_per_rad", c.governor_ki_Nm_per_rad, closed(0.0, 1e6, "a gain"));
  v.number("clutch_release_rpm", c.clutch_release_rpm, closed(0.0, 3000.0, "an engine speed"));
  v.object("model_open", [&](V& w) { visit_monitor_row(w, m.open); });
  v.object("model_locked", [&](V& w) { visit_monitor_row(w, m.locked); });
}

template <class V, int NS>
void visit_observer(V& v, estimation::DiscreteObserver<NS>& o, Eigen::Matrix<double, NS, NS>& P) {
  v.matrix("Phi", o.Phi);
  v.matrix("Gamma_u", o.Gamma_u);
  v.matrix("Gamma_y0", o.Gamma_y0);
  v.matrix("Gamma_y1", o.Gamma_y1);
  v.matrix("P", P);
}

// The force model (issue 16 option) is written only when it is not the thesis's random walk,
// so a thesis calibration stays the version-2 file it was (same text, same FMU GUID) and
// needs no version bump; a reader that predates the option rejects an integrated-random-walk
// file with "unknown key estimator.force_model" rather than running the wrong observer.
template <class V>
void visit_estimator(V& v, estimation::EstimatorCalibration& e) {
  v.optional_choice("force_model", e.force_model, kForceModels);
  v.matrix("T", e.T);
  if (e.force_model == estimation::ForceModel::integrated_random_walk) {
    v.object("open", [&](V& w) { visit_observer(w, e.open_irw, e.P_open_irw); });
    v.object("locked", [&](V& w) { visit_observer(w, e.locked_irw, e.P_locked_irw); });
  } else {
    v.object("open", [&](V& w) { visit_observer(w, e.open, e.P_open); });
    v.object("locked", [&](V& w) { visit_observer(w, e.locked, e.P_locked); });
  }
  // The brake input option likewise: absent for the thesis's requests.
  v.optional_choice("brake_input", e.brake_input, kBrakeInputs);
  if (e.brake_input == estimation::BrakeInput::actuator_model) {
    v.integer("brake_delay_substeps", e.brake_delay_substeps, 0,
              estimation::kBrakeSubsteps * estimation::kBrakeMaxDelayTicks);
    v.number("brake_alpha", e.brake_alpha, above(0.0, 1.0, "1 - exp(-h/lag) of a lag > 0"));
    v.number("brake_max_change_Nm", e.brake_max_change_Nm,
             closed(0.0, kTorque, "a brake torque per sub-step (0: no rate limit)"));
  }
}

template <class V, int N>
void visit_lqr_gains(V& v, LqrGains<N>& g) {
  v.matrix("K_fb", g.K_fb);
  v.matrix("K_i", g.K_i);
  v.matrix("K_ff", g.K_ff);
  v.matrix("ff_S", g.ff.S);
  v.matrix("ff_Bs", g.ff.Bs);
  v.matrix("ff_G", g.ff.G);
  v.matrix("ff_H", g.ff.H);
}

template <class V>
void visit_lqr(V& v, LqrCalibration& c) {
  v.choice("feedforward", c.feedforward, kFeedforwards);
  v.flag("integral_clamp", c.integral_clamp);
  v.number("integral_limit_rads", c.integral_limit_rads, above(0.0, 1e4, "an integral of rad/s"));
  v.object("open", [&](V& w) { visit_lqr_gains(w, c.open); });
  v.object("locked", [&](V& w) { visit_lqr_gains(w, c.locked); });
}

template <class V, int N>
void visit_mpc_matrices(V& v, MpcMatrices<N>& m) {
  v.matrix("H", m.H);
  v.matrix("M", m.M);
  v.matrix("G_d", m.G_d);
}

template <class V>
void visit_mpc(V& v, MpcCalibration& c) {
  v.object("open", [&](V& w) { visit_mpc_matrices(w, c.open); });
  v.object("locked", [&](V& w) { visit_mpc_matrices(w, c.locked); });
}

template <class V, int N>
void visit_smc_matrices(V& v, SmcMatrices<N>& m) {
  v.matrix("H", m.H);
  v.matrix("M", m.M);
  v.matrix("G", m.G);
  v.matrix("k", m.k);
}

template <class V>
void visit_smc(V& v, SmcCalibration& c) {
  v.number("phi_radps", c.phi_radps, above(0.0, 100.0, "a boundary layer of wheel speed"));
  v.object("open", [&](V& w) { visit_smc_matrices(w, c.open); });
  v.object("locked", [&](V& w) { visit_smc_matrices(w, c.locked); });
}

template <class V>
void visit_smc_exp(V& v, SmcExpCalibration& c) {
  v.number("phi_radps", c.phi_radps, above(0.0, 100.0, "a boundary layer of wheel speed"));
  v.number("delta0", c.delta0, above(0.0, 1.0, "N(s)'s floor, (0, 1]"));
  v.number("alpha_per_radps", c.alpha_per_radps, closed(0.0, 1e3, "N(s)'s decay rate"));
  v.number("p", c.p, above(0.0, 10.0, "N(s)'s exponent"));
  v.number("lambda_per_s", c.lambda_per_s, closed(0.0, 1e3, "a proportional reaching rate"));
  v.object("open", [&](V& w) { visit_smc_matrices(w, c.open); });
  v.object("locked", [&](V& w) { visit_smc_matrices(w, c.locked); });
}

// The 32 pseudo-inverses of the allocation, one key per subset of free inputs (bit i of
// the number: input i free; P_31 all free).
const char* const kAllocKeys[kAllocSubsets] = {
    "P_00", "P_01", "P_02", "P_03", "P_04", "P_05", "P_06", "P_07", "P_08", "P_09", "P_10",
    "P_11", "P_12", "P_13", "P_14", "P_15", "P_16", "P_17", "P_18", "P_19", "P_20", "P_21",
    "P_22", "P_23", "P_24", "P_25", "P_26", "P_27", "P_28", "P_29", "P_30", "P_31"};

template <class V, int N>
void visit_alloc_matrices(V& v, AllocMatrices<N>& m) {
  v.matrix("B", m.B);
  v.matrix("G", m.G);
  v.matrix("gain", m.gain);
  for (int i = 0; i < kAllocSubsets; ++i)
    v.matrix(kAllocKeys[i], m.P[static_cast<std::size_t>(i)]);
}

template <class V>
void visit_alloc(V& v, AllocCalibration& c) {
  v.object("open", [&](V& w) { visit_alloc_matrices(w, c.open); });
  v.object("locked", [&](V& w) { visit_alloc_matrices(w, c.locked); });
}

template <class V, int N>
void visit_mpc_act_matrices(V& v, MpcActMatrices<N>& m) {
  v.matrix("H", m.H);
  v.matrix("M", m.M);
  v.matrix("B1", m.B1);
  v.matrix("B2", m.B2);
  v.matrix("G_d", m.G_d);
}

template <class V>
void visit_mpc_act(V& v, MpcActCalibration& c) {
  v.number("Ts_s", c.Ts_s, above(0.0, 1.0, "an ECU period"));
  v.integer("horizon", c.horizon, 1, kMpcActMaxHorizon);
  v.integer("engine_delay_ticks", c.engine_delay_ticks, 0, kMpcActMaxDelay);
  v.integer("brake_delay_ticks", c.brake_delay_ticks, 0, kMpcActMaxDelay);
  v.matrix("lag_factor", c.lag_factor);
  v.matrix("rate_box_Nm", c.rate_box_Nm);
  v.matrix("r_move", c.r_move);
  v.object("open", [&](V& w) { visit_mpc_act_matrices(w, c.open); });
  v.object("locked", [&](V& w) { visit_mpc_act_matrices(w, c.locked); });
}

template <class V>
void visit_calibration(V& v, Calibration& c, std::string& format) {
  v.text("format", format);
  v.integer("version", c.version, kCalibrationVersion, kCalibrationVersion);
  v.number("Ts_s", c.Ts_s, above(0.0, 1.0, "an ECU period"));
  v.choice("controller", c.controller, kControllers);
  v.choice("engine_mode", c.engine_mode, kEngineModes);
  v.choice("limit_reference", c.limit_reference, kLimitReferences);
  v.object("vehicle", [&](V& w) { visit_vehicle(w, c.vehicle); });
  v.object("supervisor", [&](V& w) { visit_supervisor(w, c.supervisor); });
  v.object("monitor", [&](V& w) { visit_monitor(w, c.monitor); });
  v.object("estimator", [&](V& w) { visit_estimator(w, c.estimator); });
  switch (c.controller) {
    case ControllerKind::none:
      break;
    case ControllerKind::lqr:
      v.object("lqr", [&](V& w) { visit_lqr(w, c.lqr); });
      break;
    case ControllerKind::mpc:
      v.object("mpc", [&](V& w) { visit_mpc(w, c.mpc); });
      break;
    case ControllerKind::smc:
      v.object("smc", [&](V& w) { visit_smc(w, c.smc); });
      break;
    case ControllerKind::mpc_act:
      v.object("mpc_act", [&](V& w) { visit_mpc_act(w, c.mpc_act); });
      break;
    case ControllerKind::smc_exp:
      v.object("smc_exp", [&](V& w) { visit_smc_exp(w, c.smc_exp); });
      break;
    case ControllerKind::alloc:
      v.object("alloc", [&](V& w) { visit_alloc(w, c.alloc); });
      break;
  }
}

// ---- cross-checks ----------------------------------------------------------------------

template <int N>
bool spd(const Eigen::Matrix<double, N, N>& H) {
  if ((H - H.transpose()).cwiseAbs().maxCoeff() > 1e-12 * H.cwiseAbs().maxCoeff()) return false;
  return Eigen::LLT<Eigen::Matrix<double, N, N>>(H).info() == Eigen::Success;
}

template <int N>
double spectral_radius(const Eigen::Matrix<double, N, N>& A) {
  return Eigen::EigenSolver<Eigen::Matrix<double, N, N>>(A, false)
      .eigenvalues()
      .cwiseAbs()
      .maxCoeff();
}

void cross_check(const Calibration& c, const Reader& r) {
  const SupervisorConfig& s = c.supervisor;
  if (!(s.omega_ub_radps > s.omega_lb_radps))
    r.fail("supervisor.omega_ub_radps", "must be greater than omega_lb_radps");
  if (!(s.omega_lb_radps <= s.omega_ref_radps && s.omega_ref_radps <= s.omega_ub_radps))
    r.fail("supervisor.omega_ref_radps", "must lie in [omega_lb_radps, omega_ub_radps]");
  if (!(s.omega_controller_radps > s.omega_ub_radps))
    r.fail("supervisor.omega_controller_radps", "must be greater than omega_ub_radps");

  using Monitor = ActuatorMonitor;
  const ActuatorMonitorConfig& m = c.monitor.config;
  const int window = Monitor::brake_window_ticks(m.brake_window_s, c.Ts_s);
  if (window < Monitor::kMinWindow || window > Monitor::kMaxWindow) {
    r.fail("monitor.brake_window_s", "must span " + std::to_string(Monitor::kMinWindow) + ".." +
                                         std::to_string(Monitor::kMaxWindow) + " ECU ticks");
  }
  if (Monitor::ticks_of(m.engine_dead_time_s, c.Ts_s) > Monitor::kMaxDelay)
    r.fail("monitor.engine_dead_time_s", "longer than the monitor's 16 ECU ticks");
  if (Monitor::ticks_of(m.brake_dead_time_s, c.Ts_s) > Monitor::kMaxDelay)
    r.fail("monitor.brake_dead_time_s", "longer than the monitor's 16 ECU ticks");

  const auto& e = c.estimator;
  const char* unstable = "the discrete observer is not stable (spectral radius >= 1)";
  constexpr double kSym = estimation::kCovarianceSymmetryTolerance;
  if (e.force_model == estimation::ForceModel::integrated_random_walk) {
    using estimation::kLockedNsIrw;
    using estimation::kOpenNsIrw;
    if (!estimation::covariance_ok<kOpenNsIrw>(e.P_open_irw, kSym))
      r.fail("estimator.open.P", "not symmetric positive definite");
    if (!estimation::covariance_ok<kLockedNsIrw>(e.P_locked_irw, kSym))
      r.fail("estimator.locked.P", "not symmetric positive definite");
    if (!(spectral_radius<kOpenNsIrw>(e.open_irw.Phi) < 1.0))
      r.fail("estimator.open.Phi", unstable);
    if (!(spectral_radius<kLockedNsIrw>(e.locked_irw.Phi) < 1.0))
      r.fail("estimator.locked.Phi", unstable);
  } else {
    if (!estimation::covariance_ok<9>(e.P_open, kSym))
      r.fail("estimator.open.P", "not symmetric positive definite");
    if (!estimation::covariance_ok<7>(e.P_locked, kSym))
      r.fail("estimator.locked.P", "not symmetric positive definite");
    if (!(spectral_radius<9>(e.open.Phi) < 1.0)) r.fail("estimator.open.Phi", unstable);
    if (!(spectral_radius<7>(e.locked.Phi) < 1.0)) r.fail("estimator.locked.Phi", unstable);
  }

  const char* not_spd = "not symmetric positive definite (the QP must be strictly convex)";
  switch (c.controller) {
    case ControllerKind::none:
      break;
    case ControllerKind::lqr:
      if (!spd<5>(c.lqr.open.ff.H)) r.fail("lqr.open.ff_H", not_spd);
      if (!spd<5>(c.lqr.locked.ff.H)) r.fail("lqr.locked.ff_H", not_spd);
      break;
    case ControllerKind::mpc:
      if (!spd<5>(c.mpc.open.H)) r.fail("mpc.open.H", not_spd);
      if (!spd<5>(c.mpc.locked.H)) r.fail("mpc.locked.H", not_spd);
      break;
    case ControllerKind::smc:
      if (!spd<5>(c.smc.open.H)) r.fail("smc.open.H", not_spd);
      if (!spd<5>(c.smc.locked.H)) r.fail("smc.locked.H", not_spd);
      if ((c.smc.open.k.array() < 0.0).any() || (c.smc.locked.k.array() < 0.0).any())
        r.fail("smc.open.k", "reaching gains must be >= 0");
      break;
    case ControllerKind::smc_exp:
      if (!spd<5>(c.smc_exp.open.H)) r.fail("smc_exp.open.H", not_spd);
      if (!spd<5>(c.smc_exp.locked.H)) r.fail("smc_exp.locked.H", not_spd);
      if ((c.smc_exp.open.k.array() < 0.0).any() || (c.smc_exp.locked.k.array() < 0.0).any())
        r.fail("smc_exp.open.k", "reaching gains must be >= 0");
      break;
    case ControllerKind::alloc:
      if ((c.alloc.open.gain.array() < 0.0).any() || (c.alloc.locked.gain.array() < 0.0).any())
        r.fail("alloc.open.gain", "bandwidths must be >= 0");
      break;
    case ControllerKind::mpc_act: {
      const MpcActCalibration& ma = c.mpc_act;
      if (ma.Ts_s != c.Ts_s)
        r.fail("mpc_act.Ts_s", "must equal Ts_s (the QP was condensed for it)");
      if (!spd<kMpcActVars>(ma.open.H)) r.fail("mpc_act.open.H", not_spd);
      if (!spd<kMpcActVars>(ma.locked.H)) r.fail("mpc_act.locked.H", not_spd);
      if ((ma.lag_factor.array() < 0.0).any() || (ma.lag_factor.array() >= 1.0).any())
        r.fail("mpc_act.lag_factor", "each must lie in [0, 1) (exp(-Ts/lag))");
      if ((ma.rate_box_Nm.array() < 0.0).any())
        r.fail("mpc_act.rate_box_Nm", "must be >= 0 (0: no rate limit)");
      if ((ma.r_move.array() <= 0.0).any()) r.fail("mpc_act.r_move", "must be > 0");
      // The predicted errors beyond the horizon must not be weighed (the run time leaves them 0).
      if (ma.horizon < kMpcActMaxHorizon &&
          (ma.open.M.rightCols(4 * (kMpcActMaxHorizon - ma.horizon)).array() != 0.0).any())
        r.fail("mpc_act.open.M", "columns beyond the horizon must be 0");
      if (ma.horizon < kMpcActMaxHorizon &&
          (ma.locked.M.rightCols(3 * (kMpcActMaxHorizon - ma.horizon)).array() != 0.0).any())
        r.fail("mpc_act.locked.M", "columns beyond the horizon must be 0");
      break;
    }
  }
}

Calibration read(const Json& j, const std::string& source) {
  Reader r(j, source, "");
  if (!j.is_object()) r.fail("", "expected a JSON object (a difflock ECU calibration)");
  // The version first: a calibration of another version gets that message, not a key error.
  {
    const auto it = j.find("version");
    if (it != j.end() &&
        !(it->is_number_integer() && it->get<long long>() == kCalibrationVersion)) {
      r.fail("version", "unsupported calibration version " +
                            escaped_excerpt(it->dump(), 40, ExcerptBytes::ascii_only) +
                            " (this difflock reads version " + std::to_string(kCalibrationVersion) +
                            ")");
    }
  }
  Calibration c;
  std::string format;
  // The controller decides which section is read, so it is read first as well.
  {
    Reader pre(j, source, "");
    pre.choice("controller", c.controller, kControllers);
  }
  visit_calibration(r, c, format);
  if (format != kFormat)
    r.fail("format", "expected \"" + std::string(kFormat) + "\", got \"" + format + "\"");
  r.finish();
  cross_check(c, r);
  return c;
}

Json write(const Calibration& cal) {
  Json j = Json::object();
  Writer w(j);
  Calibration c = cal;
  std::string format = kFormat;
  visit_calibration(w, c, format);
  return j;
}

}  // namespace

std::string calibration_to_json(const Calibration& c) {
  return write(c).dump(1, '\t') + "\n";
}

Calibration calibration_from_json(std::string_view text, const std::string& source) {
  Json j;
  try {
    j = Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for 1e400
    throw InputError(InputLocation{source, 0, ""},
                     "not valid JSON: " + escaped_excerpt(e.what(), 200, ExcerptBytes::ascii_only));
  }
  return read(j, source);
}

void validate_calibration(const Calibration& c, const std::string& source) {
  (void)read(write(c), source);
}

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t basis) {
  std::uint64_t h = basis;
  for (unsigned char b : bytes) {
    h ^= b;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string calibration_guid(const Calibration& c) {
  const std::string text = calibration_to_json(c);
  const std::uint64_t a = fnv1a64(text);
  const std::uint64_t b = fnv1a64(text, a ^ 0x9e3779b97f4a7c15ULL);  // a second, chained basis
  char buf[48];
  std::snprintf(buf, sizeof buf, "{%08x-%04x-%04x-%04x-%04x%08x}", static_cast<unsigned>(a >> 32),
                static_cast<unsigned>((a >> 16) & 0xffff), static_cast<unsigned>(a & 0xffff),
                static_cast<unsigned>(b >> 48), static_cast<unsigned>((b >> 32) & 0xffff),
                static_cast<unsigned>(b & 0xffffffff));
  return buf;
}

}  // namespace difflock::control
