// `difflock simulate` through the real binary: bad input -> exit 2, one message naming
// file, line and key, no output directory (nor staging leftovers); a good run writes the
// three files and its config.toml reproduces trace.csv byte for byte.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "difflock/test/cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

using Outcome = difflock::test::CliOutcome;
using difflock::test::read_file;
using difflock::test::write_file;

fs::path work_dir() {
  return difflock::test::fresh_dir("test_simulate_cli",
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

Outcome simulate(const fs::path& dir, const std::string& args) {
  return difflock::test::run_difflock(dir, "simulate " + args);
}

/// Asserts exit 2, a single-line message containing `expected`, and that `dir` holds no
/// output directory and no hidden staging directory.
void expect_bad_input(const fs::path& dir, const std::string& args, const std::string& expected) {
  const Outcome o = simulate(dir, args + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 2) << args << "\n" << o.err;
  EXPECT_NE(o.err.find(expected), std::string::npos) << "args: " << args << "\nstderr: " << o.err;
  EXPECT_LE(std::count(o.err.begin(), o.err.end(), '\n'), 2) << o.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << args;
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_NE(e.path().filename().string().rfind(".out", 0), 0u) << e.path();
}

}  // namespace

TEST(SimulateCli, BadInputExitsTwoWithFileLineKeyAndWritesNothing) {
  const fs::path d = work_dir();
  write_file(d / "unknown.toml", "base = \"split-mu\"\n[truck]\nmas_kg = 26000\n");
  expect_bad_input(d, "--scenario " + (d / "unknown.toml").string(),
                   (d / "unknown.toml").string() +
                       ":3: key 'truck.mas_kg': unknown key (did you mean 'mass_kg'?)");
  write_file(d / "negative.toml", "base = \"gravel\"\n\n[truck]\nmass_kg = -5\n");
  expect_bad_input(
      d, "--scenario " + (d / "negative.toml").string(),
      (d / "negative.toml").string() +
          ":4: key 'truck.mass_kg': expected a number in [3500, 100000] (N2/N3 trucks are over "
          "3.5 t; heavy haul combinations under 100 t), got -5");
  expect_bad_input(d, "--set truck.mass_kg='\"heavy\"'",
                   "--set:1: key 'truck.mass_kg': expected a number in [3500, 100000]");
  expect_bad_input(d, "--set road.grade_percent=nan", "--set:1: key 'road.grade_percent'");
  expect_bad_input(d, "--set sim.h_s=0.003", "--set:1: key 'sim.h_s': the plant step");
  expect_bad_input(
      d, "--set road.left_surface=slush",
      "--set:1: key 'road.left_surface': expected one of dry|wet|snow|ice|gravel, got 'slush'");
  expect_bad_input(d, "--set scenario.gear=13",
                   "--set:1: key 'scenario.gear': expected a gear in [1, 12]");
  write_file(d / "map.csv", "distance_m,mu_left,mu_right\n0,0.5,0.5\n10,0.4,0.4\n10,0.3,0.3\n");
  write_file(d / "map.toml",
             "base = \"split-mu\"\n[road]\ntype = \"map\"\nmap_file = \"map.csv\"\n");
  expect_bad_input(
      d, "--scenario " + (d / "map.toml").string(),
      (d / "map.csv").string() + ":4: key 'distance_m': distance must be strictly increasing");
  write_file(d / "syntax.toml", "[sim]\nh_s = = 1\n");
  expect_bad_input(d, "--scenario " + (d / "syntax.toml").string(),
                   (d / "syntax.toml").string() + ":2:");
  expect_bad_input(d, "--scenario split-nu", "did you mean 'split-mu'");
  expect_bad_input(d, "--controller fuzzy", "--controller");
  expect_bad_input(d, "--bogus 1", "bogus");
  expect_bad_input(d, "--set nokey", "--set: key 'nokey': expected KEY=VALUE");
  expect_bad_input(d, "--engine-mode free", "--engine-mode");
}

TEST(SimulateCli, WritesTraceMetricsConfigAndConfigReproducesTheTrace) {
  const fs::path d = work_dir();
  for (const char* scenario : {"split-mu", "gravel"}) {
    const fs::path a = d / (std::string(scenario) + "_a");
    const fs::path b = d / (std::string(scenario) + "_b");
    Outcome o = simulate(d, std::string("--scenario ") + scenario +
                                " --set sim.duration_s=6 --set sensors.seed=3 --out " + a.string());
    ASSERT_EQ(o.status, 0) << o.err;
    for (const char* f : {"trace.csv", "metrics.json", "config.toml"})
      EXPECT_TRUE(fs::is_regular_file(a / f)) << f;
    const std::string trace = read_file(a / "trace.csv");
    EXPECT_EQ(trace.rfind("t,x,v,a,omega_1,omega_2,omega_3,omega_4,F_1,F_2,F_3,F_4,Fz_1,", 0), 0u);
    EXPECT_NE(read_file(a / "metrics.json").find("\"synchronized\": false"), std::string::npos);
    o = simulate(d, "--scenario " + (a / "config.toml").string() + " --out " + b.string());
    ASSERT_EQ(o.status, 0) << o.err;
    EXPECT_EQ(read_file(b / "trace.csv"), trace) << scenario;
    EXPECT_EQ(read_file(b / "config.toml"), read_file(a / "config.toml")) << scenario;
  }
}
