// The integrated-random-walk option through the calibration (control/calibration_json.cpp,
// version 2): a thesis calibration has no "force_model" key (unchanged file), the option's
// has it and 13/10-state observers; both round-trip bit for bit; the validation names the
// estimator keys of bad data (the brake_input option's too); and an ECU built from the JSON read
// back runs the simulator's closed loop byte for byte.
#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "difflock/common/error.hpp"
#include "difflock/control/calibration_json.hpp"
#include "difflock/control/ecu.hpp"
#include "difflock/sim/core_ecu.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

namespace dc = difflock::control;
namespace ds = difflock::sim;

namespace {

ds::PreparedScenario prepared(const std::string& scenario, const std::string& controller, bool irw,
                              bool actuator_model = false) {
  difflock::ConfigDocument doc = ds::load_scenario(scenario);
  difflock::apply_override(doc, "sim.controller=\"" + controller + "\"");
  if (irw) difflock::apply_override(doc, "estimator.force_model=\"integrated_random_walk\"");
  if (actuator_model) difflock::apply_override(doc, "estimator.brake_input=\"actuator_model\"");
  return ds::prepare(doc);
}

dc::Calibration calibration_of(const ds::PreparedScenario& prep) {
  const auto* f = dynamic_cast<const ds::CoreEcuFactory*>(prep.controller.get());
  if (f == nullptr) throw std::runtime_error("no controller core in this build");
  return f->calibration();
}

class CalibrationFactory final : public ds::ControllerFactory {
 public:
  explicit CalibrationFactory(dc::Calibration c) : c_(std::move(c)) {}
  std::unique_ptr<ds::EcuController> create() const override {
    return std::make_unique<ds::CoreEcu>(std::make_unique<dc::Ecu>(c_));
  }

 private:
  dc::Calibration c_;
};

std::string trace_csv(const ds::PreparedScenario& prep) {
  const ds::RunResult r = ds::run(prep, {.record_trace = true});
  std::ostringstream os;
  r.trace.write_csv(os);
  return os.str();
}

std::string error_of(const std::string& text) {
  try {
    (void)dc::calibration_from_json(text, "cal.json");
  } catch (const difflock::InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(EstimatorCalibration, ForceModelKeyOnlyWithTheOption) {
  const dc::Calibration rw = calibration_of(prepared("split-mu", "smc", false));
  const dc::Calibration irw = calibration_of(prepared("split-mu", "smc", true));
  const auto jrw = nlohmann::ordered_json::parse(dc::calibration_to_json(rw));
  const auto jirw = nlohmann::ordered_json::parse(dc::calibration_to_json(irw));
  EXPECT_FALSE(jrw["estimator"].contains("force_model"));
  EXPECT_EQ(jrw["estimator"]["open"]["Phi"].size(), 9U);
  EXPECT_EQ(jirw["estimator"]["force_model"], "integrated_random_walk");
  EXPECT_EQ(jirw["estimator"]["open"]["Phi"].size(), 13U);
  EXPECT_EQ(jirw["estimator"]["locked"]["P"].size(), 10U);
  EXPECT_FALSE(jirw["estimator"].contains("brake_input"));
  const dc::Calibration act = calibration_of(prepared("split-mu", "smc", true, true));
  const auto jact = nlohmann::ordered_json::parse(dc::calibration_to_json(act));
  EXPECT_EQ(jact["estimator"]["brake_input"], "actuator_model");
  EXPECT_EQ(jact["estimator"]["brake_delay_substeps"], 10);  // the truck's 10 ms at Ts/10
  for (const dc::Calibration* c : {&rw, &irw, &act}) {
    const std::string text = dc::calibration_to_json(*c);
    const dc::Calibration back = dc::calibration_from_json(text, "cal.json");
    EXPECT_EQ(dc::calibration_to_json(back), text);  // shortest round-trip form: same bits
    EXPECT_EQ(back.estimator.force_model, c->estimator.force_model);
  }
}

TEST(EstimatorCalibration, ValidationNamesTheEstimatorKeys) {
  const dc::Calibration irw = calibration_of(prepared("split-mu", "smc", true));
  const auto good = nlohmann::ordered_json::parse(dc::calibration_to_json(irw));
  auto j = good;
  j["estimator"]["force_model"] = "brownian";
  EXPECT_NE(error_of(j.dump()).find("key 'estimator.force_model': expected one of "
                                    "random_walk|integrated_random_walk"),
            std::string::npos)
      << error_of(j.dump());
  j = good;  // the 9-state thesis observer under the option: wrong shape
  j["estimator"].erase("force_model");
  EXPECT_NE(error_of(j.dump()).find("key 'estimator.open.Phi': expected a 9x9 matrix"),
            std::string::npos)
      << error_of(j.dump());
  j = good;
  j["estimator"]["brake_input"] = "actuator_model";  // without its three numbers
  EXPECT_NE(error_of(j.dump()).find("key 'estimator.brake_delay_substeps': missing"),
            std::string::npos)
      << error_of(j.dump());
  j["estimator"]["brake_delay_substeps"] = 161;
  EXPECT_NE(error_of(j.dump()).find("key 'estimator.brake_delay_substeps': expected an integer"),
            std::string::npos)
      << error_of(j.dump());
  j = good;
  j["estimator"]["open"]["P"][12][12] = -1.0;
  EXPECT_NE(error_of(j.dump()).find("key 'estimator.open.P': not symmetric positive definite"),
            std::string::npos)
      << error_of(j.dump());
  j = good;
  for (auto& row : j["estimator"]["locked"]["Phi"])
    for (auto& x : row)
      x = x.get<double>() * 3.0;
  EXPECT_NE(error_of(j.dump()).find("key 'estimator.locked.Phi': the discrete observer is not "
                                    "stable"),
            std::string::npos)
      << error_of(j.dump());
}

TEST(EstimatorCalibration, EcuFromJsonRunsTheSameClosedLoop) {
  for (const char* controller : {"smc", "mpc_act"}) {
    SCOPED_TRACE(controller);
    const ds::PreparedScenario prep = prepared("gravel", controller, true, true);
    const dc::Calibration back =
        dc::calibration_from_json(dc::calibration_to_json(calibration_of(prep)), "cal.json");
    const ds::PreparedScenario from_json =
        ds::with_controller(prep, std::make_shared<CalibrationFactory>(back), controller);
    EXPECT_EQ(trace_csv(from_json), trace_csv(prep));
  }
}
