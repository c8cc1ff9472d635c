// difflock_pil_record: the host side of the processor-in-the-loop replay (scripts/embedded.sh).
//
//   difflock_pil_record SCENARIO CONTROLLER OUT_DIR
//
// Runs one closed loop of `difflock simulate` (SCENARIO: a built-in scenario or a TOML file,
// CONTROLLER: lqr, mpc, smc, ...) with the simulator's ECU wrapped so that every tick's
// input and output are logged, and writes into OUT_DIR (which must exist):
//   inputs.bin         the ECU's inputs, one record per tick (embedded/pil_record.hpp)
//   outputs_loop.bin   the ECU's outputs and diagnostics in the loop, one record per tick
//   calibration.json   the calibration the loop's ECU was built from (`difflock calibrate`)
//   calibration.cpp    the same calibration as C++ constant data for the target image
//                      (embedded_calibration.hpp): the ECU gets its calibration in flash and
//                      never parses JSON. Every double is written as a C++ hex-float literal
//                      (%a), which is exact, so the image's calibration is bit for bit this one.
// Exit status 0, or 2 with one message line on bad input.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
#include "difflock/control/calibration_json.hpp"
#include "difflock/sim/core_ecu.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#include "pil_record.hpp"

namespace {

namespace dc = difflock::control;
namespace ds = difflock::sim;
namespace pil = difflock::pil;

struct Log {
  std::vector<unsigned char> inputs, outputs;
};

/// The simulator's ECU with every tick logged (bookkeeping outside the ECU itself).
class LoggingEcu final : public ds::EcuController {
 public:
  LoggingEcu(std::unique_ptr<ds::EcuController> inner, Log* log)
      : inner_(std::move(inner)), core_(dynamic_cast<ds::CoreEcu*>(inner_.get())), log_(log) {
    if (core_ == nullptr) throw std::invalid_argument("the controller has no ECU core");
  }
  void reset(const dc::EcuInput& first) noexcept override { inner_->reset(first); }
  void tick(const dc::EcuInput& in, dc::EcuOutput& out) noexcept override {
    inner_->tick(in, out);
    unsigned char irec[pil::kInputBytes];
    unsigned char orec[pil::kOutputBytes];
    pil::encode_input(in, irec);
    pil::encode_output(out, core_->ecu().diagnostics(), orec);
    log_->inputs.insert(log_->inputs.end(), irec, irec + sizeof irec);
    log_->outputs.insert(log_->outputs.end(), orec, orec + sizeof orec);
  }
  std::vector<std::string> diagnostic_names() const override { return inner_->diagnostic_names(); }
  void diagnostics(std::span<double> out) const noexcept override { inner_->diagnostics(out); }

 private:
  std::unique_ptr<ds::EcuController> inner_;
  const ds::CoreEcu* core_;
  Log* log_;
};

class LoggingFactory final : public ds::ControllerFactory {
 public:
  LoggingFactory(std::shared_ptr<const ds::ControllerFactory> inner, Log* log)
      : inner_(std::move(inner)), log_(log) {}
  std::unique_ptr<ds::EcuController> create() const override {
    return std::make_unique<LoggingEcu>(inner_->create(), log_);
  }
  void to_config(toml::table& root) const override { inner_->to_config(root); }

 private:
  std::shared_ptr<const ds::ControllerFactory> inner_;
  Log* log_;
};

// ---- the calibration as C++ ------------------------------------------------------------

/// Writes assignments to the members of a Calibration `c`; matrices as row-major constant
/// arrays (they stay in flash) loaded by embedded_calibration.hpp's load().
class CppWriter {
 public:
  void number(const std::string& member, double x) {
    if (!std::isfinite(x)) throw std::invalid_argument("non-finite calibration value " + member);
    body_ << "  c." << member << " = " << hex(x) << ";\n";
  }
  void integer(const std::string& member, long long x) {
    body_ << "  c." << member << " = " << x << ";\n";
  }
  void flag(const std::string& member, bool b) {
    body_ << "  c." << member << " = " << (b ? "true" : "false") << ";\n";
  }
  template <class E>
  void choice(const std::string& member, const char* type, E e) {
    body_ << "  c." << member << " = static_cast<" << type << ">(" << static_cast<int>(e) << ");\n";
  }
  template <int R, int C>
  void matrix(const std::string& member, const Eigen::Matrix<double, R, C>& m) {
    const std::string name = "k" + std::to_string(arrays_++);
    data_ << "constexpr double " << name << "[" << R * C << "] = {";
    for (int i = 0; i < R; ++i) {
      for (int k = 0; k < C; ++k) {
        if (!std::isfinite(m(i, k)))
          throw std::invalid_argument("non-finite calibration value " + member);
        data_ << (i + k == 0 ? "" : ",") << ((i * C + k) % 4 == 0 ? "\n    " : " ") << hex(m(i, k));
      }
    }
    data_ << "};  // " << member << "\n";
    body_ << "  load(c." << member << ", " << name << ");\n";
  }
  std::string source(const std::string& origin) const {
    return "// Generated by difflock_pil_record from " + origin +
           " (embedded/host/pil_record.cpp): do not edit.\n"
           "// Hex-float literals are exact: this is the calibration bit for bit.\n"
           "#include \"embedded_calibration.hpp\"\n\n"
           "namespace {\n" +
           data_.str() +
           "}  // namespace\n\n"
           "const char* difflock_embedded::calibration_name() noexcept { return \"" +
           origin +
           "\"; }\n\n"
           "void difflock_embedded::load_calibration(difflock::control::Calibration& c) "
           "noexcept {\n"
           "  using namespace difflock::control;\n" +
           body_.str() + "}\n";
  }

 private:
  static std::string hex(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%a", x);
    return buf;
  }
  std::ostringstream data_, body_;
  int arrays_ = 0;
};

template <int N>
void write_observer(CppWriter& w, const std::string& p,
                    const difflock::estimation::DiscreteObserver<N>& o) {
  w.matrix(p + ".Phi", o.Phi);
  w.matrix(p + ".Gamma_u", o.Gamma_u);
  w.matrix(p + ".Gamma_y0", o.Gamma_y0);
  w.matrix(p + ".Gamma_y1", o.Gamma_y1);
}

void write_monitor_row(CppWriter& w, const std::string& p, const dc::MonitorModelRow& r) {
  w.number(p + ".b_engine", r.b_engine);
  w.number(p + ".b_brake", r.b_brake);
  w.number(p + ".g_avg", r.g_avg);
  w.matrix(p + ".t_avg", r.t_avg);
  w.number(p + ".k_avg", r.k_avg);
  w.number(p + ".k_out", r.k_out);
}

template <int N>
void write_lqr_gains(CppWriter& w, const std::string& p, const dc::LqrGains<N>& g) {
  w.matrix(p + ".K_fb", g.K_fb);
  w.matrix(p + ".K_i", g.K_i);
  w.matrix(p + ".K_ff", g.K_ff);
  w.matrix(p + ".ff.S", g.ff.S);
  w.matrix(p + ".ff.Bs", g.ff.Bs);
  w.matrix(p + ".ff.G", g.ff.G);
  w.matrix(p + ".ff.H", g.ff.H);
}

template <int N>
void write_mpc(CppWriter& w, const std::string& p, const dc::MpcMatrices<N>& m) {
  w.matrix(p + ".H", m.H);
  w.matrix(p + ".M", m.M);
  w.matrix(p + ".G_d", m.G_d);
}

template <int N>
void write_smc(CppWriter& w, const std::string& p, const dc::SmcMatrices<N>& m) {
  w.matrix(p + ".H", m.H);
  w.matrix(p + ".M", m.M);
  w.matrix(p + ".G", m.G);
  w.matrix(p + ".k", m.k);
}

/// Every member of Calibration (calibration.hpp), in the order of calibration_json.cpp's
/// field lists. scripts/embedded.sh checks the result: the host build of the generated
/// source must give back calibration.json's canonical text (embedded/app/cal_check.cpp).
std::string calibration_cpp(const dc::Calibration& c, const std::string& origin) {
  CppWriter w;
  w.integer("version", c.version);
  w.number("Ts_s", c.Ts_s);
  w.choice("controller", "ControllerKind", c.controller);
  w.choice("engine_mode", "EngineMode", c.engine_mode);
  w.choice("limit_reference", "LimitReference", c.limit_reference);
  w.number("vehicle.mass_kg", c.vehicle.mass_kg);
  w.number("vehicle.gravity_mps2", c.vehicle.gravity_mps2);
  w.number("vehicle.wheel_radius_m", c.vehicle.wheel_radius_m);
  w.number("vehicle.brake_capacity_Nm", c.vehicle.brake_capacity_Nm);
  const dc::SupervisorConfig& s = c.supervisor;
  w.number("supervisor.omega_controller_radps", s.omega_controller_radps);
  w.number("supervisor.omega_lb_radps", s.omega_lb_radps);
  w.number("supervisor.omega_ub_radps", s.omega_ub_radps);
  w.number("supervisor.omega_ref_radps", s.omega_ref_radps);
  w.number("supervisor.kappa_ref", s.kappa_ref);
  w.number("supervisor.timeout_s", s.timeout_s);
  w.choice("supervisor.policy", "RefSidePolicy", s.policy);
  w.number("supervisor.max_wheel_speed_radps", s.max_wheel_speed_radps);
  w.number("supervisor.max_speed_mps", s.max_speed_mps);
  w.number("supervisor.plausibility_time_s", s.plausibility_time_s);
  w.number("supervisor.plausibility_margin_mps", s.plausibility_margin_mps);
  w.number("supervisor.wheel_stuck_time_s", s.wheel_stuck_time_s);
  w.number("supervisor.lock_switch_timeout_s", s.lock_switch_timeout_s);
  w.number("supervisor.lock_engage_time_s", s.lock_engage_time_s);
  const dc::ActuatorMonitorConfig& m = c.monitor.config;
  const std::string mc = "monitor.config.";
  w.flag(mc + "enabled", m.enabled);
  w.number(mc + "engine_dead_time_s", m.engine_dead_time_s);
  w.number(mc + "engine_lag_s", m.engine_lag_s);
  w.number(mc + "brake_dead_time_s", m.brake_dead_time_s);
  w.number(mc + "brake_lag_s", m.brake_lag_s);
  w.number(mc + "engine_abs_tol_Nm", m.engine_abs_tol_Nm);
  w.number(mc + "engine_rel_tol", m.engine_rel_tol);
  w.number(mc + "engine_persist_s", m.engine_persist_s);
  w.number(mc + "brake_window_s", m.brake_window_s);
  w.number(mc + "brake_extra_Nm", m.brake_extra_Nm);
  w.number(mc + "brake_missing_Nm", m.brake_missing_Nm);
  w.number(mc + "brake_persist_s", m.brake_persist_s);
  w.number(mc + "baseline_tau_s", m.baseline_tau_s);
  w.number(mc + "baseline_max_Nm", m.baseline_max_Nm);
  w.number(mc + "brake_active_Nm", m.brake_active_Nm);
  w.number(mc + "standstill_radps", m.standstill_radps);
  w.number(mc + "max_wheel_step_radps", m.max_wheel_step_radps);
  w.number(mc + "max_speed_step_mps", m.max_speed_step_mps);
  w.number(mc + "gear_ratio", m.gear_ratio);
  w.number(mc + "gearbox_efficiency", m.gearbox_efficiency);
  w.number(mc + "idle_rpm", m.idle_rpm);
  w.number(mc + "governor_kp_Nm_per_radps", m.governor_kp_Nm_per_radps);
  w.number(mc + "governor_ki_Nm_per_rad", m.governor_ki_Nm_per_rad);
  w.number(mc + "clutch_release_rpm", m.clutch_release_rpm);
  write_monitor_row(w, "monitor.open", c.monitor.open);
  write_monitor_row(w, "monitor.locked", c.monitor.locked);
  const auto& e = c.estimator;
  w.matrix("estimator.T", e.T);
  if (e.force_model == difflock::estimation::ForceModel::integrated_random_walk) {
    // The option of issue 16 item 2: only its observers are meaningful.
    w.choice("estimator.force_model", "difflock::estimation::ForceModel", e.force_model);
    write_observer(w, "estimator.open_irw", e.open_irw);
    w.matrix("estimator.P_open_irw", e.P_open_irw);
    write_observer(w, "estimator.locked_irw", e.locked_irw);
    w.matrix("estimator.P_locked_irw", e.P_locked_irw);
  } else {
    write_observer(w, "estimator.open", e.open);
    w.matrix("estimator.P_open", e.P_open);
    write_observer(w, "estimator.locked", e.locked);
    w.matrix("estimator.P_locked", e.P_locked);
  }
  if (e.brake_input == difflock::estimation::BrakeInput::actuator_model) {
    w.choice("estimator.brake_input", "difflock::estimation::BrakeInput", e.brake_input);
    w.integer("estimator.brake_delay_substeps", e.brake_delay_substeps);
    w.number("estimator.brake_alpha", e.brake_alpha);
    w.number("estimator.brake_max_change_Nm", e.brake_max_change_Nm);
  }
  switch (c.controller) {
    case dc::ControllerKind::none:
      break;
    case dc::ControllerKind::lqr:
      w.choice("lqr.feedforward", "LqrFeedforward", c.lqr.feedforward);
      w.flag("lqr.integral_clamp", c.lqr.integral_clamp);
      w.number("lqr.integral_limit_rads", c.lqr.integral_limit_rads);
      write_lqr_gains(w, "lqr.open", c.lqr.open);
      write_lqr_gains(w, "lqr.locked", c.lqr.locked);
      break;
    case dc::ControllerKind::mpc:
      write_mpc(w, "mpc.open", c.mpc.open);
      write_mpc(w, "mpc.locked", c.mpc.locked);
      break;
    case dc::ControllerKind::smc:
      w.number("smc.phi_radps", c.smc.phi_radps);
      write_smc(w, "smc.open", c.smc.open);
      write_smc(w, "smc.locked", c.smc.locked);
      break;
    default:  // a controller added later: its section must be written here as well
      throw std::invalid_argument("controller kind " +
                                  std::to_string(static_cast<int>(c.controller)) +
                                  " has no C++ calibration writer (embedded/host/pil_record.cpp)");
  }
  return w.source(origin);
}

void write_file(const std::string& path, const void* data, std::size_t bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!f) throw std::runtime_error("cannot write " + path);
}

/// Leaves an unchanged file alone, so that the image builds do not recompile it.
void write_text(const std::string& path, const std::string& text) {
  std::ifstream old(path, std::ios::binary);
  const std::string before{std::istreambuf_iterator<char>(old), std::istreambuf_iterator<char>()};
  if (old && before == text) return;
  write_file(path, text.data(), text.size());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: difflock_pil_record SCENARIO CONTROLLER OUT_DIR\n";
    return 2;
  }
  const std::string scenario = argv[1], controller = argv[2], dir = argv[3];
  try {
    difflock::ConfigDocument doc = ds::load_scenario(scenario);
    difflock::apply_override(doc, "sim.controller=\"" + controller + "\"");
    const ds::PreparedScenario prep = ds::prepare(doc);
    const auto* core = dynamic_cast<const ds::CoreEcuFactory*>(prep.controller.get());
    if (core == nullptr)
      throw difflock::InputError("controller '" + controller + "' has no ECU core to replay");
    const dc::Calibration& cal = core->calibration();
    Log log;
    log.inputs.reserve(1 << 20);
    log.outputs.reserve(1 << 22);
    const ds::PreparedScenario logged = ds::with_controller(
        prep, std::make_shared<LoggingFactory>(prep.controller, &log), controller);
    (void)ds::run(logged, {.record_trace = false, .measure_controller_time = false});
    write_file(dir + "/inputs.bin", log.inputs.data(), log.inputs.size());
    write_file(dir + "/outputs_loop.bin", log.outputs.data(), log.outputs.size());
    write_text(dir + "/calibration.json", dc::calibration_to_json(cal));
    write_text(dir + "/calibration.cpp", calibration_cpp(cal, scenario + "/" + controller));
    std::printf("pil_record: %s/%s: %zu ticks\n", scenario.c_str(), controller.c_str(),
                log.inputs.size() / pil::kInputBytes);
  } catch (const difflock::InputError& e) {
    std::cerr << "difflock_pil_record: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "difflock_pil_record: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
