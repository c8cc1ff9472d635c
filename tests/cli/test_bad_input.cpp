// Config validation audit, end to end (issue 7 item 1). Runs the `difflock` binary on bad
// scenario files, `--set` overrides, mu-map CSVs and layout files and asserts, for each:
//   - exit status 2,
//   - exactly one line on stderr, containing the expected "FILE:LINE: key 'KEY': ..." text
//     (a "did you mean" hint for misspelt keys and tables),
//   - no output directory and no staging leftovers; a previous output directory is kept
//     intact.
// Complements tests/sim/test_simulate_cli.cpp (which covers a first set of simulate
// errors): here every module's table and every reader is visited.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "difflock/test/cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

using Outcome = difflock::test::CliOutcome;
using difflock::test::read_file;
using difflock::test::write_file;

fs::path work_dir() {
  return difflock::test::fresh_dir("test_cli_bad_input",
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

Outcome run(const fs::path& dir, const std::string& args) {
  return difflock::test::run_difflock(dir, args);
}

/// Entries a failed command may have left in `dir`: the output directory itself or a
/// hidden staging directory (StagedOutputDir stages beside the target under a dot name).
std::vector<std::string> leftovers_in(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n == "out" || n.starts_with(".")) found.push_back(n);
  }
  return found;
}

/// `difflock simulate ARGS --out DIR/out` must fail with status 2, one line containing
/// `expected`, and write nothing.
void expect_rejected(const fs::path& dir, const std::string& args, const std::string& expected) {
  const Outcome o = run(dir, "simulate " + args + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 2) << args << "\n" << o.err;
  EXPECT_NE(o.err.find(expected), std::string::npos)
      << "args: " << args << "\nexpected: " << expected << "\nstderr: " << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line expected:\n" << o.err;
  EXPECT_EQ(o.out, "") << args;
  EXPECT_EQ(leftovers_in(dir), std::vector<std::string>{}) << args;
}

struct KeyCase {
  const char* table;
  const char* good;
  const char* typo;
  const char* value;
};

// One key of every table prepare() reads, misspelt.
const KeyCase kKeyCases[] = {
    {"scenario", "entry_speed_kmh", "entry_speed_kph", "40.0"},
    {"sim", "duration_s", "duraton_s", "5.0"},
    {"truck", "wheel_radius_m", "wheel_radus_m", "0.5"},
    {"road", "grade_percent", "grade_precent", "5.0"},
    {"driver", "kp_Nm_per_mps", "kp_Nm_per_mp", "1000.0"},
    {"sensors", "speed_noise_mps", "speed_noise_ms", "0.02"},
    {"clutch", "t_engage_s", "t_engage", "0.2"},
    {"monitor", "brake_extra_Nm", "brake_extra_N", "4000.0"},
};

}  // namespace

TEST(CliBadInput, MisspeltKeyInAFileNamesFileLineKeyAndTheClosestKey) {
  const fs::path d = work_dir();
  for (const KeyCase& c : kKeyCases) {
    const std::string name = std::string("typo_") + c.table + ".toml";
    write_file(d / name, std::string("base = \"split-mu\"\n\n[") + c.table + "]\n" + c.typo +
                             " = " + c.value + "\n");
    expect_rejected(d, "--scenario " + (d / name).string(),
                    (d / name).string() + ":4: key '" + c.table + "." + c.typo +
                        "': unknown key (did you mean '" + c.good + "'?)");
  }
}

TEST(CliBadInput, MisspeltKeyInSetNamesSetAndTheClosestKey) {
  const fs::path d = work_dir();
  for (const KeyCase& c : kKeyCases) {
    expect_rejected(d, std::string("--set ") + c.table + "." + c.typo + "=" + c.value,
                    std::string("--set:1: key '") + c.table + "." + c.typo +
                        "': unknown key (did you mean '" + c.good + "'?)");
  }
}

TEST(CliBadInput, MisspeltTableIsRejectedWithAHint) {
  const fs::path d = work_dir();
  write_file(d / "table.toml", "base = \"gravel\"\n[truk]\nmass_kg = 26000.0\n");
  expect_rejected(d, "--scenario " + (d / "table.toml").string(), "did you mean 'truck'");
  expect_rejected(d, "--set sensor.seed=3", "did you mean 'sensors'");
}

TEST(CliBadInput, WrongTypesAndRangesAreLocated) {
  const fs::path d = work_dir();
  write_file(d / "types.toml", "base = \"split-mu\"\n[sim]\nend_on_lock = \"yes\"\n");
  expect_rejected(d, "--scenario " + (d / "types.toml").string(),
                  (d / "types.toml").string() + ":3: key 'sim.end_on_lock'");
  write_file(d / "array.toml", "base = \"split-mu\"\n[truck]\ngear_ratios = [\"a\", 2.0]\n");
  expect_rejected(d, "--scenario " + (d / "array.toml").string(),
                  (d / "array.toml").string() + ":3: key 'truck.gear_ratios'");
  expect_rejected(d, "--set sensors.seed=-1", "--set:1: key 'sensors.seed'");
  expect_rejected(d, "--set sensors.seed=1.5", "--set:1: key 'sensors.seed'");
  expect_rejected(d, "--set road.gravel_window=0", "--set:1: key 'road.gravel_window'");
  expect_rejected(d, "--set sim.duration_s=inf", "--set:1: key 'sim.duration_s'");
  expect_rejected(d, "--set clutch.t_engage_s=-0.1", "--set:1: key 'clutch.t_engage_s'");
  expect_rejected(d, "--set truck=5", "--set");
  expect_rejected(d, "--set monitor.engine_persist_s=0", "--set:1: key 'monitor.engine_persist_s'");
  expect_rejected(d, "--set monitor.enabled=1", "--set:1: key 'monitor.enabled'");
  // The brake statistic's ring buffer holds 128 ECU ticks: a window of 2 s does not fit.
  expect_rejected(d, "--set monitor.brake_window_s=2.0",
                  "--set:1: key 'monitor.brake_window_s': must span 4..128 ECU ticks");
}

TEST(CliBadInput, UnknownBaseAndMissingFile) {
  const fs::path d = work_dir();
  write_file(d / "base.toml", "base = \"splitmu\"\n");
  expect_rejected(d, "--scenario " + (d / "base.toml").string(), "did you mean 'split-mu'");
  expect_rejected(d, "--scenario " + (d / "absent.toml").string(), "absent.toml");
}

TEST(CliBadInput, BadMuMapsNameTheCsvFileLineAndColumn) {
  const fs::path d = work_dir();
  struct MapCase {
    const char* name;
    const char* csv;
    const char* expected;  // after "FILE:"
  };
  const MapCase cases[] = {
      {"header.csv", "distance,mu_left,mu_right\n0,0.5,0.5\n", "1: expected the header"},
      {"text.csv", "distance_m,mu_left,mu_right\n0,0.5,0.5\n1,high,0.5\n",
       "3: key 'mu_left': expected a number, got 'high'"},
      {"negative.csv", "distance_m,mu_left,mu_right\n0,0.5,-0.1\n",
       "2: key 'mu_right': must be >= 0"},
      {"nan.csv", "distance_m,mu_left,mu_right\n0,nan,0.5\n", "2: key 'mu_left': must be finite"},
      {"short.csv", "distance_m,mu_left,mu_right\n0,0.5\n", "2: key 'mu_right': missing column"},
      {"wide.csv", "distance_m,mu_left,mu_right\n0,0.5,0.5,0.5\n", "2: more than 3 columns"},
      {"empty.csv", "", " empty friction map"},
      {"norows.csv", "distance_m,mu_left,mu_right\n", "1: friction map has no rows"},
      {"far.csv", "distance_m,mu_left,mu_right\n1e300,0.5,0.5\n",
       "2: key 'distance_m': must be within [-1e9, 1e9] m"},
      {"backwards.csv", "distance_m,mu_left,mu_right\n5,0.5,0.5\n4,0.5,0.5\n",
       "3: key 'distance_m': distance must be strictly increasing"},
  };
  for (const MapCase& c : cases) {
    const std::string toml = std::string(c.name) + ".toml";
    write_file(d / c.name, c.csv);
    write_file(d / toml, std::string("base = \"split-mu\"\n[road]\ntype = \"map\"\nmap_file = \"") +
                             c.name + "\"\n");
    expect_rejected(d, "--scenario " + (d / toml).string(),
                    (d / c.name).string() + ":" + c.expected);
  }
  write_file(d / "missing.toml",
             "base = \"split-mu\"\n[road]\ntype = \"map\"\nmap_file = \"gone.csv\"\n");
  expect_rejected(d, "--scenario " + (d / "missing.toml").string(), "gone.csv");
}

TEST(CliBadInput, APreviousOutputDirectoryIsKeptIntact) {
  const fs::path d = work_dir();
  fs::create_directories(d / "out");
  write_file(d / "out" / "metrics.json", "{\"previous\": true}\n");
  const Outcome o = run(d, "simulate --set truck.mass_kg=-1 --out " + (d / "out").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_EQ(read_file(d / "out" / "metrics.json"), "{\"previous\": true}\n");
  std::vector<std::string> entries;
  for (const auto& e : fs::directory_iterator(d / "out"))
    entries.push_back(e.path().filename().string());
  EXPECT_EQ(entries, std::vector<std::string>{"metrics.json"});
  for (const std::string& n : leftovers_in(d))
    EXPECT_EQ(n, "out");
}

TEST(CliBadInput, AnalyzeRejectsBadLayoutFilesAndOverrides) {
  const fs::path d = work_dir();
  write_file(d / "layout.toml", "[driveline]\nlayot = \"6x4\"\n");
  Outcome o = run(d, "analyze model --layout " + (d / "layout.toml").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find((d / "layout.toml").string() + ":2: key 'driveline.layot'"),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("did you mean 'layout'"), std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  o = run(d, "analyze observability --set model.J_w=-3");
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("--set:1: key 'model.J_w'"), std::string::npos) << o.err;
  o = run(d, "analyze coupling --points 0 --out " + (d / "c.csv").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_FALSE(fs::exists(d / "c.csv"));
}
