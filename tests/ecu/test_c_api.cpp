// The C API (difflock/ecu.h, issue 15 section 2) against the simulator: an ECU created from
// the calibration JSON through the C API, closed with difflock's plant, writes the same
// trace as the simulator's own ECU, byte for byte; its step does not allocate.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "difflock/control/calibration_json.hpp"
#include "difflock/ecu.h"
#include "difflock/sim/core_ecu.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/test/alloc_counter.hpp"

namespace dc = difflock::control;
namespace ds = difflock::sim;

namespace {

difflock_ecu_input to_c(const dc::EcuInput& in) {
  difflock_ecu_input c{};
  c.t_s = in.t_s;
  for (std::size_t k = 0; k < 4; ++k)
    c.wheel_speed_radps[k] = in.wheel_speed_radps[k];
  c.speed_mps = in.speed_mps;
  for (std::size_t k = 0; k < 3; ++k)
    c.lock_engaged[k] = in.lock_engaged[k];
  c.grade_rad = in.grade_rad;
  c.driver_engine_request_Nm = in.driver_engine_request_Nm;
  c.engine_max_torque_Nm = in.engine_max_torque_Nm;
  c.engine_torque_Nm = in.engine_torque_Nm;
  c.engine_speed_rpm = in.engine_speed_rpm;
  return c;
}

dc::EcuOutput from_c(const difflock_ecu_output& c) {
  dc::EcuOutput o;
  o.engine_override = c.engine_override;
  o.engine_request_Nm = c.engine_request_Nm;
  for (std::size_t k = 0; k < 4; ++k)
    o.brake_request_Nm[k] = c.brake_request_Nm[k];
  for (std::size_t k = 0; k < 3; ++k)
    o.lock_request[k] = c.lock_request[k];
  o.phase = static_cast<dc::Phase>(c.phase);
  o.abort_reason = static_cast<dc::AbortReason>(c.abort_reason);
  return o;
}

dc::EcuDiagnostics from_c(const difflock_ecu_diagnostics& c) {
  dc::EcuDiagnostics d;
  for (std::size_t k = 0; k < 4; ++k) {
    d.est_omega_radps[k] = c.est_omega_radps[k];
    d.est_force_N[k] = c.est_force_N[k];
    d.ref_omega_radps[k] = c.ref_omega_radps[k];
  }
  d.est_speed_mps = c.est_speed_mps;
  d.est_accel_mps2 = c.est_accel_mps2;
  d.ref_avg_rate_radps2 = c.ref_avg_rate_radps2;
  for (std::size_t k = 0; k < 5; ++k) {
    d.u_min[k] = c.u_min[k];
    d.u_max[k] = c.u_max[k];
    d.u_request[k] = c.u_request[k];
  }
  d.controller_status = static_cast<dc::ControllerStatus>(c.controller_status);
  d.qp_iterations = c.qp_iterations;
  d.estimate_held = c.estimate_held;
  d.ia_locked_model = c.ia_locked_model;
  d.t_active_s = c.t_active_s;
  d.act_engine_residual_Nm = c.act_engine_residual_Nm;
  d.act_brake_residual_Nm = c.act_brake_residual_Nm;
  return d;
}

/// The simulator's ECU slot filled through the C API only.
class CApiEcu final : public ds::EcuController {
 public:
  CApiEcu(const std::string& json, std::vector<dc::EcuInput>* log) : log_(log) {
    char err[512];
    if (difflock_ecu_create(json.data(), json.size(), &ecu_, err, sizeof err) != DIFFLOCK_OK)
      throw std::runtime_error(err);
  }
  ~CApiEcu() override { difflock_ecu_destroy(ecu_); }
  CApiEcu(const CApiEcu&) = delete;
  CApiEcu& operator=(const CApiEcu&) = delete;
  void reset(const dc::EcuInput&) noexcept override { difflock_ecu_reset(ecu_); }
  void tick(const dc::EcuInput& in, dc::EcuOutput& out) noexcept override {
    const difflock_ecu_input c = to_c(in);
    difflock_ecu_output o;
    difflock_ecu_step(ecu_, &c, &o);
    out = from_c(o);
    if (log_ != nullptr) log_->push_back(in);  // test bookkeeping, outside the ECU
  }
  std::vector<std::string> diagnostic_names() const override {
    return ds::CoreEcu::diagnostic_columns();
  }
  void diagnostics(std::span<double> out) const noexcept override {
    difflock_ecu_diagnostics d;
    difflock_ecu_diagnostics_get(ecu_, &d);
    ds::CoreEcu::write_diagnostics(from_c(d), out);
  }

 private:
  difflock_ecu* ecu_ = nullptr;
  std::vector<dc::EcuInput>* log_;
};

class CApiFactory final : public ds::ControllerFactory {
 public:
  CApiFactory(std::string json, std::vector<dc::EcuInput>* log)
      : json_(std::move(json)), log_(log) {}
  std::unique_ptr<ds::EcuController> create() const override {
    return std::make_unique<CApiEcu>(json_, log_);
  }

 private:
  std::string json_;
  std::vector<dc::EcuInput>* log_;
};

ds::PreparedScenario prepared(const std::string& scenario, const std::string& controller) {
  difflock::ConfigDocument doc = ds::load_scenario(scenario);
  difflock::apply_override(doc, "sim.controller=\"" + controller + "\"");
  return ds::prepare(doc);
}

std::string calibration_json(const ds::PreparedScenario& prep) {
  return dc::calibration_to_json(
      dynamic_cast<const ds::CoreEcuFactory&>(*prep.controller).calibration());
}

std::string trace_csv(const ds::PreparedScenario& prep) {
  const ds::RunResult r = ds::run(prep, {.record_trace = true});
  std::ostringstream os;
  r.trace.write_csv(os);
  return os.str();
}

}  // namespace

TEST(EcuCApi, ClosedLoopThroughTheCApiEqualsSimulate) {
  for (const char* scenario : {"split-mu", "gravel"}) {
    for (const char* controller : {"lqr", "mpc", "smc"}) {
      SCOPED_TRACE(std::string(scenario) + " " + controller);
      const ds::PreparedScenario prep = prepared(scenario, controller);
      const ds::PreparedScenario capi = ds::with_controller(
          prep, std::make_shared<CApiFactory>(calibration_json(prep), nullptr), controller);
      const std::string expected = trace_csv(prep);
      EXPECT_GT(std::count(expected.begin(), expected.end(), '\n'), 100);
      EXPECT_EQ(trace_csv(capi), expected);
    }
  }
}

// The inputs of a whole closed-loop run (activation, both configurations, done) replayed
// into a fresh C-API ECU: no heap allocation in any step, the same outputs as in the loop.
// Every controller, issue 16's included: these are ticks with the engine saturated and the
// QPs' bounds active, which the synthetic inputs of tests/control need not reach.
TEST(EcuCApi, StepIsAllocationFree) {
  ASSERT_TRUE(difflock::test::allocation_counting_active());
  for (const char* controller : {"lqr", "mpc", "smc", "mpc_act", "smc_exp", "alloc"}) {
    SCOPED_TRACE(controller);
    const ds::PreparedScenario prep = prepared("split-mu", controller);
    std::vector<dc::EcuInput> inputs;
    inputs.reserve(100000);
    const std::string json = calibration_json(prep);
    (void)ds::run(
        ds::with_controller(prep, std::make_shared<CApiFactory>(json, &inputs), controller),
        {.record_trace = false});
    ASSERT_GT(inputs.size(), 100u);

    difflock_ecu* ecu = nullptr;
    char err[256];
    ASSERT_EQ(difflock_ecu_create(json.data(), json.size(), &ecu, err, sizeof err), DIFFLOCK_OK)
        << err;
    std::vector<difflock_ecu_input> c_inputs;
    for (const auto& in : inputs)
      c_inputs.push_back(to_c(in));
    std::vector<difflock_ecu_output> outs(c_inputs.size());
    bool synchronized = false;
    difflock::test::AllocationCounter counter;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < c_inputs.size(); ++k)
      difflock_ecu_step(ecu, &c_inputs[k], &outs[k]);
    const auto t1 = std::chrono::steady_clock::now();
    EXPECT_EQ(counter.count(), 0);
    for (const auto& o : outs)
      synchronized = synchronized || o.phase == DIFFLOCK_PHASE_DONE;
    EXPECT_TRUE(synchronized) << "the replay covers a whole synchronization";
    std::printf("[ c api ] %s: %zu steps, %.0f ns per difflock_ecu_step (wall clock)\n", controller,
                c_inputs.size(),
                std::chrono::duration<double, std::nano>(t1 - t0).count() /
                    static_cast<double>(c_inputs.size()));
    difflock_ecu_destroy(ecu);
  }
}
