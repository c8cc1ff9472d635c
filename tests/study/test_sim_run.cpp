// The product RunFunction: same metrics with and without a trace, the trace directory's
// three files, bad overrides as InputError.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "difflock/common/error.hpp"
#include "difflock/study/sim_run.hpp"

namespace ds = difflock::study;
namespace fs = std::filesystem;

namespace {

// No controller in the loop, locks requested by hand: a full closed loop through sim/ that
// needs nothing from the controller core.
ds::RunSpec hand_locked(const std::string& scenario) {
  return {
      "test", scenario, "none", {{"sim.lock_request", "[\"ia\", \"iw_front\", \"iw_rear\"]"}}, {}};
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(SimRun, TraceDoesNotChangeMetricsAndWritesThreeFiles) {
  const auto run = ds::simulator_run_function();
  const auto dir = fs::temp_directory_path() / "difflock_test_sim_run";
  fs::remove_all(dir);
  for (const char* scenario : {"split-mu", "gravel"}) {
    auto spec = hand_locked(scenario);
    const auto plain = run(spec);
    spec.trace_dir = dir / scenario;
    const auto traced = run(spec);
    EXPECT_EQ(plain, traced) << scenario;    // bit-identical numbers, same nulls
    EXPECT_FALSE(plain.contains("timing"));  // wall-clock data never enters runs.csv
    for (const char* key :
         {"synchronized", "failure", "t_start_s", "t_sync_s", "v_loss_mps", "lock_times_s"}) {
      EXPECT_TRUE(plain.contains(key)) << key;
    }
    EXPECT_EQ(nlohmann::json::parse(read(spec.trace_dir / "metrics.json")), plain);
    const auto trace = read(spec.trace_dir / "trace.csv");
    EXPECT_EQ(trace.rfind("t,x,v,", 0), 0U);
    EXPECT_GT(std::count(trace.begin(), trace.end(), '\n'), 100);
    EXPECT_NE(read(spec.trace_dir / "config.toml").find("[truck]"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(SimRun, BadOverrideIsInputError) {
  const auto run = ds::simulator_run_function();
  auto spec = hand_locked("split-mu");
  spec.overrides.push_back({"truck.brake_lag_ss", "0.02"});
  EXPECT_THROW(run(spec), difflock::InputError);
  spec.overrides.back() = {"truck.brake_lag_s", "-1"};
  EXPECT_THROW(run(spec), difflock::InputError);
}
