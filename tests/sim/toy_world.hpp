#pragma once
// A kinematic stand-in world and a scripted ECU for runner tests: every signal is a closed
// form of the step count, so the expected metrics and end times are exact.

#include <cmath>

#include "difflock/sim/ecu_controller.hpp"
#include "difflock/sim/plant_model.hpp"

namespace difflock::sim::testing {

struct ToyParams {
  double h_s = 1e-3;
  double v0_mps = 11.0;
  double decel_mps2 = 0.0;        ///< constant deceleration
  double road_length_m = 1e9;     ///< road_end past this x
  double engage_after_s = 0.5;    ///< a held lock request engages after this long
  double stall_at_s = -1.0;       ///< health becomes `stalled` at this time (< 0: never)
  double non_finite_at_s = -1.0;  ///< health becomes `non_finite` at this time (< 0: never)
  std::array<bool, kDiffs> locked_at_start{};
  double driver_speed_mps = std::nan("");  ///< the driver's set speed (NaN: none)
};

class ToyWorld final : public PlantModel {
 public:
  explicit ToyWorld(const ToyParams& p) : p_(p) { reset(); }
  void reset() override {
    k_ = 0;
    held_ = {};
    tr_ = PlantTruth{};
    tr_.locked = p_.locked_at_start;
    update();
  }
  PlantHealth step(const PlantCommand& cmd) noexcept override {
    ++k_;
    for (int i = 0; i < kDiffs; ++i) {
      held_[i] = cmd.lock_request[i] ? held_[i] + 1 : 0;
      if (!cmd.lock_request[i]) tr_.locked[i] = false;
      if (static_cast<double>(held_[i]) * p_.h_s >= p_.engage_after_s - 1e-12) tr_.locked[i] = true;
    }
    tr_.T_e_Nm = cmd.engine_request_Nm;
    tr_.T_b_Nm = cmd.brake_request_Nm;
    update();
    if (p_.stall_at_s >= 0.0 && tr_.t_s >= p_.stall_at_s - 1e-12) return PlantHealth::stalled;
    if (p_.non_finite_at_s >= 0.0 && tr_.t_s >= p_.non_finite_at_s - 1e-12) {
      return PlantHealth::non_finite;
    }
    return PlantHealth::ok;
  }
  const PlantTruth& truth() const noexcept override { return tr_; }
  void sense(control::EcuInput& in) noexcept override {
    in.t_s = tr_.t_s;
    in.wheel_speed_radps = tr_.omega_radps;
    in.speed_mps = tr_.v_mps;
    in.lock_engaged = tr_.locked;
    in.engine_max_torque_Nm = 2000.0;
    in.engine_torque_Nm = tr_.T_e_Nm;
  }
  double driver_request(double) noexcept override { return 1000.0; }
  double driver_speed_mps() const noexcept override { return p_.driver_speed_mps; }

 private:
  void update() noexcept {
    const double t = static_cast<double>(k_) * p_.h_s;
    tr_.t_s = t;
    tr_.v_mps = p_.v0_mps - p_.decel_mps2 * t;
    tr_.a_mps2 = -p_.decel_mps2;
    tr_.x_m = p_.v0_mps * t - 0.5 * p_.decel_mps2 * t * t;
    for (int i = 0; i < kWheels; ++i)
      tr_.omega_radps[i] = tr_.v_mps / 0.5 + (i == 0 ? 5.0 : 0.0);
    tr_.road_end = tr_.x_m > p_.road_length_m;
  }
  ToyParams p_;
  long long k_ = 0;
  std::array<long long, kDiffs> held_{};
  PlantTruth tr_;
};

/// Activates at t_activate_s, requests every lock and 100 N m on every brake, reports
/// `done` once all lock switches are on; aborts with `timeout` at t_abort_s when >= 0.
class ScriptedEcu final : public EcuController {
 public:
  ScriptedEcu(double t_activate_s, double t_abort_s = -1.0)
      : t_act_(t_activate_s), t_abort_(t_abort_s) {}
  void reset(const control::EcuInput&) noexcept override { last_t_ = 0.0; }
  void tick(const control::EcuInput& in, control::EcuOutput& out) noexcept override {
    last_t_ = in.t_s;
    out = control::EcuOutput{};
    if (in.t_s < t_act_ - 1e-12) return;
    const bool all = in.lock_engaged[0] && in.lock_engaged[1] && in.lock_engaged[2];
    out.phase = all ? control::Phase::done : control::Phase::sync_ia;
    out.lock_request = {true, true, true};
    if (!all) out.brake_request_Nm = {100.0, 100.0, 100.0, 100.0};
    out.engine_override = true;
    out.engine_request_Nm = 0.5 * in.driver_engine_request_Nm;
    if (t_abort_ >= 0.0 && in.t_s >= t_abort_ - 1e-12) {
      out = control::EcuOutput{};
      out.phase = control::Phase::aborted;
      out.abort_reason = control::AbortReason::timeout;
    }
  }
  std::vector<std::string> diagnostic_names() const override { return {"est_t", "ref_2t"}; }
  void diagnostics(std::span<double> out) const noexcept override {
    out[0] = last_t_;
    out[1] = 2.0 * last_t_;
  }

 private:
  double t_act_, t_abort_;
  double last_t_ = 0.0;
};

}  // namespace difflock::sim::testing
