// The calibration (issue 15 section 1): the JSON form round-trips every double bit for bit,
// the validation names the key of every kind of bad data, an ECU built from a calibration
// read back from JSON runs the same closed loop bit for bit as `difflock simulate`, and
// `difflock calibrate` follows the CLI's --out rules.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "difflock/common/error.hpp"
#include "difflock/control/calibration_json.hpp"
#include "difflock/control/ecu.hpp"
#include "difflock/sim/core_ecu.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/test/cli_runner.hpp"

namespace fs = std::filesystem;
namespace dc = difflock::control;
namespace ds = difflock::sim;

namespace {

ds::PreparedScenario prepared(const std::string& scenario, const std::string& controller) {
  difflock::ConfigDocument doc = ds::load_scenario(scenario);
  difflock::apply_override(doc, "sim.controller=\"" + controller + "\"");
  return ds::prepare(doc);
}

dc::Calibration calibration_of(const ds::PreparedScenario& prep) {
  const auto* f = dynamic_cast<const ds::CoreEcuFactory*>(prep.controller.get());
  if (f == nullptr) throw std::runtime_error("no controller core in this build");
  return f->calibration();
}

/// ECUs constructed from a fixed calibration (here: one read back from its JSON text).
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

template <class M>
bool same_bits(const M& a, const M& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

std::string error_of(const std::string& text) {
  try {
    (void)dc::calibration_from_json(text, "cal.json");
  } catch (const difflock::InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

nlohmann::ordered_json json_of(const dc::Calibration& c) {
  return nlohmann::ordered_json::parse(dc::calibration_to_json(c));
}

}  // namespace

// The number format: the serializer writes doubles with nlohmann-json's shortest
// round-trip form; check it on 200 000 random bit patterns (every finite double is a
// candidate: subnormals, -0, the extremes) and the edge values explicitly.
TEST(CalibrationJson, EveryFiniteDoubleRoundTripsBitForBit) {
  std::mt19937_64 rng(15);
  std::vector<double> xs = {0.0,
                            -0.0,
                            std::numeric_limits<double>::min(),
                            std::numeric_limits<double>::denorm_min(),
                            -std::numeric_limits<double>::denorm_min(),
                            std::numeric_limits<double>::max(),
                            -std::numeric_limits<double>::max(),
                            0.1,
                            1.0 / 3.0,
                            std::nextafter(1.0, 2.0)};
  while (xs.size() < 200000) {
    const double x = std::bit_cast<double>(rng());
    if (std::isfinite(x)) xs.push_back(x);
  }
  for (double x : xs) {
    const std::string text = nlohmann::ordered_json(x).dump();
    const double back = nlohmann::ordered_json::parse(text).get<double>();
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(x)) << text;
  }
}

TEST(CalibrationJson, RoundTripIsExactForEveryController) {
  for (const char* controller : {"lqr", "mpc", "smc"}) {
    SCOPED_TRACE(controller);
    const dc::Calibration c = calibration_of(prepared("split-mu", controller));
    const std::string text = dc::calibration_to_json(c);
    const dc::Calibration back = dc::calibration_from_json(text, "cal.json");
    // Same canonical bytes: the shortest round-trip form is unique per double, so equal
    // text means every double came back unchanged.
    EXPECT_EQ(dc::calibration_to_json(back), text);
    EXPECT_EQ(dc::calibration_guid(back), dc::calibration_guid(c));
    EXPECT_TRUE(same_bits(back.estimator.open.Phi, c.estimator.open.Phi));
    EXPECT_TRUE(same_bits(back.estimator.locked.Gamma_y1, c.estimator.locked.Gamma_y1));
    EXPECT_TRUE(same_bits(back.estimator.P_open, c.estimator.P_open));
    EXPECT_TRUE(same_bits(back.lqr.open.K_fb, c.lqr.open.K_fb));
    EXPECT_TRUE(same_bits(back.mpc.locked.H, c.mpc.locked.H));
    EXPECT_TRUE(same_bits(back.smc.open.M, c.smc.open.M));
    EXPECT_EQ(back.supervisor.omega_ref_radps, c.supervisor.omega_ref_radps);
    EXPECT_EQ(back.monitor.open.b_brake, c.monitor.open.b_brake);
  }
}

TEST(CalibrationJson, GuidDependsOnTheData) {
  const dc::Calibration a = calibration_of(prepared("split-mu", "smc"));
  dc::Calibration b = a;
  b.supervisor.timeout_s = std::nextafter(b.supervisor.timeout_s, 100.0);
  EXPECT_NE(dc::calibration_guid(a), dc::calibration_guid(b));
  EXPECT_EQ(dc::calibration_guid(a), dc::calibration_guid(a));
  EXPECT_EQ(dc::calibration_guid(a).size(), 38u);  // {8-4-4-4-12}
}

TEST(CalibrationJson, ValidationNamesTheKey) {
  const dc::Calibration c = calibration_of(prepared("split-mu", "smc"));
  const auto bad = [&](auto edit) {
    nlohmann::ordered_json j = json_of(c);
    edit(j);
    return error_of(j.dump());
  };
  EXPECT_EQ(error_of("{"), error_of("{")) << "deterministic";
  EXPECT_NE(error_of("{").find("cal.json: not valid JSON"), std::string::npos) << error_of("{");
  EXPECT_NE(bad([](auto& j) { j["version"] = 1; })
                .find("key 'version': unsupported calibration version 1 (this difflock reads "
                      "version 2)"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) { j["format"] = "x"; }).find("key 'format': expected"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["supervisor"].erase("timeout_s");
            }).find("cal.json: key 'supervisor.timeout_s': missing"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["monitor"]["brake_windw_s"] = 0.4;
            }).find("key 'monitor.brake_windw_s': unknown key"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["supervisor"]["omega_lb_radps"] = -1;
            }).find("key 'supervisor.omega_lb_radps': expected a number in [0, 100]"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["supervisor"]["omega_ref_radps"] = 1.6;
            }).find("key 'supervisor.omega_ref_radps': must lie in"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["vehicle"]["mass_kg"] = "heavy";
            }).find("key 'vehicle.mass_kg': expected a number, got \"heavy\""),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) { j["controller"] = "pid"; })
                .find("key 'controller': expected one of none|lqr|mpc|smc|mpc_act|smc_exp|alloc, "
                      "got \"pid\""),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["estimator"]["open"]["Phi"].erase(0);
            }).find("key 'estimator.open.Phi': expected a 9x9 matrix"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["smc"]["open"]["k"][1] = nullptr;
            }).find("key 'smc.open.k': expected a number, got null"),
            std::string::npos);
  // 1e400 is beyond the double range: refused while parsing (no key is known yet).
  {
    std::string text = json_of(c).dump();
    const std::string key = "\"timeout_s\":15.0";
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), "\"timeout_s\":1e400");
    EXPECT_NE(error_of(text).find("cal.json: not valid JSON"), std::string::npos) << error_of(text);
    EXPECT_NE(error_of(text).find("number overflow"), std::string::npos) << error_of(text);
  }
  EXPECT_NE(bad([](auto& j) {
              j["smc"]["open"]["H"][0][0] = -1.0;
            }).find("key 'smc.open.H': not symmetric positive definite"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              for (auto& row : j["estimator"]["open"]["Phi"])
                for (auto& x : row)
                  x = 2.0 * x.template get<double>();
            }).find("key 'estimator.open.Phi': the discrete observer is not stable"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["Ts_s"] = 0.001;
            }).find("key 'monitor.brake_window_s': must span 4..128 ECU ticks"),
            std::string::npos);
  EXPECT_NE(bad([](auto& j) { j.erase("smc"); }).find("key 'smc': missing"), std::string::npos);
  EXPECT_NE(bad([](auto& j) {
              j["lqr"] = nlohmann::ordered_json::object();
            }).find("key 'lqr': unknown key"),
            std::string::npos);
}

// The simulator's path (calibrate, then construct) through the JSON text: the trace of an
// ECU built from the calibration read back equals the simulator's own, byte for byte.
TEST(CalibrationSim, EcuFromJsonRunsTheSameClosedLoop) {
  for (const char* scenario : {"split-mu", "gravel"}) {
    for (const char* controller : {"lqr", "mpc", "smc"}) {
      SCOPED_TRACE(std::string(scenario) + " " + controller);
      const ds::PreparedScenario prep = prepared(scenario, controller);
      const dc::Calibration back =
          dc::calibration_from_json(dc::calibration_to_json(calibration_of(prep)), "cal.json");
      const ds::PreparedScenario from_json =
          ds::with_controller(prep, std::make_shared<CalibrationFactory>(back), controller);
      EXPECT_EQ(trace_csv(from_json), trace_csv(prep));
    }
  }
}

TEST(CalibrateCli, WritesValidatedJsonAndFollowsTheOutRules) {
  const fs::path d = difflock::test::fresh_dir(
      "test_calibration", ::testing::UnitTest::GetInstance()->current_test_info()->name());
  const fs::path cal = d / "cal.json";
  auto o = difflock::test::run_difflock(
      d, "calibrate --scenario gravel --controller mpc --out " + cal.string());
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string text = difflock::test::read_file(cal);
  const dc::Calibration c = dc::calibration_from_json(text, cal.string());
  EXPECT_EQ(c.controller, dc::ControllerKind::mpc);
  EXPECT_EQ(text, dc::calibration_to_json(calibration_of(prepared("gravel", "mpc"))));
  EXPECT_NE(o.out.find(dc::calibration_guid(c)), std::string::npos) << o.out;

  // A user's file is not overwritten without --force; with it, it is.
  difflock::test::write_file(d / "mine.json", "my data");
  o = difflock::test::run_difflock(
      d, "calibrate --scenario gravel --controller mpc --out " + (d / "mine.json").string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("refusing to overwrite"), std::string::npos) << o.err;
  EXPECT_EQ(difflock::test::read_file(d / "mine.json"), "my data");
  o = difflock::test::run_difflock(d,
                                   "calibrate --scenario gravel --controller smc --set "
                                   "smc.k1=10 --force --out " +
                                       (d / "mine.json").string());
  EXPECT_EQ(o.status, 0) << o.err;
  const dc::Calibration s =
      dc::calibration_from_json(difflock::test::read_file(d / "mine.json"), "mine.json");
  EXPECT_EQ(s.smc.open.k(0), 10.0);
  // A directory is never replaced.
  fs::create_directory(d / "dir");
  o = difflock::test::run_difflock(
      d, "calibrate --controller smc --force --out " + (d / "dir").string());
  EXPECT_EQ(o.status, 2);
  EXPECT_TRUE(fs::is_directory(d / "dir"));

  // Bad input: status 2, one line naming the key, nothing written.
  o = difflock::test::run_difflock(
      d, "calibrate --controller lqr --set lqr.q1=-1 --out " + (d / "bad.json").string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("key 'lqr.q1'"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(d / "bad.json"));
  o = difflock::test::run_difflock(
      d, "calibrate --controller none --out " + (d / "none.json").string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--controller"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(d / "none.json"));
}
