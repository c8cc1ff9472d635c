// End to end through the executable: `difflock sweep` rows equal single `difflock simulate`
// runs bit for bit, --jobs 1 and --jobs 2 write identical files, and Ctrl-C never leaves a
// half-written runs.csv.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "difflock/study/robustness.hpp"
#include "difflock/study/study.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kExe = std::string(DIFFLOCK_BINARY_DIR) + "/difflock";
int run(const std::string& cmd);

// The controller the end-to-end tests drive: the SMC when this build's simulator has it,
// else no controller with the locks requested by hand (so the runs still produce lock
// times and window metrics). DIFFLOCK_TEST_SWEEP_CONTROLLER overrides the choice.
std::string test_controller() {
  static const std::string chosen = [] {
    if (const char* c = std::getenv("DIFFLOCK_TEST_SWEEP_CONTROLLER")) return std::string(c);
    const auto probe =
        std::filesystem::temp_directory_path() / ("difflock_probe_" + std::to_string(getpid()));
    const bool smc =
        run(kExe + " simulate --controller smc --no-trace --out " + probe.string()) == 0;
    std::filesystem::remove_all(probe);
    std::printf("end-to-end sweep tests use controller '%s'\n", smc ? "smc" : "none");
    return std::string(smc ? "smc" : "none");
  }();
  return chosen;
}

// Extra --set for every run: without a controller the locks are requested by hand.
std::string extra_sets(const std::string& controller) {
  return controller == "none" ? " --set 'sim.lock_request=[\"ia\",\"iw_front\",\"iw_rear\"]'" : "";
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run(const std::string& cmd) {
  const int rc = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// Minimal CSV reader for runs.csv (quoted cells may hold commas, quotes, newlines).
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(cell);
      cell.clear();
    } else if (c == '\n') {
      rows.back().push_back(cell);
      cell.clear();
      rows.emplace_back();
    } else {
      cell += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

fs::path fresh_dir(const std::string& name) {
  const auto d =
      fs::temp_directory_path() / ("difflock_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string small_grid(const fs::path& dir, const std::string& controller, int n) {
  const auto p = dir / "grid.toml";
  std::ofstream g(p);
  if (controller == "smc") {
    g << "[[axis]]\nkey = \"smc.k1\"\nmin = 5\nmax = 50\nn = " << n << "\nspacing = \"linear\"\n"
      << "[[axis]]\nkey = \"smc.k2\"\nvalues = [16.25, 38.75]\n";
  } else {
    // No controller: sweep the entry speed (a plant-side what-if).
    g << "[[axis]]\nkey = \"scenario.entry_speed_kmh\"\nmin = 35\nmax = 45\nn = " << n
      << "\nspacing = \"linear\"\n[[axis]]\nkey = \"driver.kp_Nm_per_mps\"\nvalues = [1000, "
         "3000]\n";
  }
  return p.string();
}

}  // namespace

TEST(SweepCli, RowsEqualSingleSimulateRunsAndThreadCountsAgree) {
  const auto dir = fresh_dir("sweep_cli");
  const std::string c = test_controller();
  const auto grid = small_grid(dir, c, 3);
  const std::string base =
      kExe + " sweep --scenario split-mu --controller " + c + " --grid " + grid + extra_sets(c);
  ASSERT_EQ(run(base + " --jobs 1 --out " + (dir / "j1").string()), 0);
  ASSERT_EQ(run(base + " --jobs 2 --out " + (dir / "j2").string()), 0);
  for (const char* f : {"runs.csv", "pareto.csv"}) {
    EXPECT_EQ(read(dir / "j1" / f), read(dir / "j2" / f)) << f;
  }
  const auto rows = parse_csv(read(dir / "j1" / "runs.csv"));
  ASSERT_EQ(rows.size(), 7U);  // header + 3 x 2 tunings
  const auto& h = rows[0];
  auto col = [&](const std::string& name) {
    const auto it = std::find(h.begin(), h.end(), name);
    return it == h.end() ? -1 : static_cast<int>(it - h.begin());
  };
  const int first_metric = col("synchronized");
  ASSERT_GT(first_metric, 4);
  for (std::size_t r = 1; r < rows.size(); ++r) {
    std::string sets;
    for (int k = 4; k < first_metric; ++k)
      sets += " --set '" + h[k] + "=" + rows[r][k] + "'";
    const auto out = dir / ("sim" + std::to_string(r));
    ASSERT_EQ(run(kExe + " simulate --scenario split-mu --controller " + c + sets +
                  " --no-trace --out " + out.string()),
              0);
    const auto m = nlohmann::json::parse(read(out / "metrics.json"));
    std::size_t compared = 0;
    for (int k = first_metric; k < static_cast<int>(h.size()); ++k) {
      // Dotted columns are nested objects in metrics.json (lock_times_s.ia).
      const nlohmann::json* v = &m;
      std::stringstream path(h[k]);
      for (std::string part; std::getline(path, part, '.');) {
        if (!v->is_object() || !v->contains(part)) {
          v = nullptr;
          break;
        }
        v = &(*v)[part];
      }
      ASSERT_NE(v, nullptr) << h[k] << " is in runs.csv but not in metrics.json";
      const std::string& cell = rows[r][k];
      if (v->is_null()) {
        EXPECT_EQ(cell, "") << h[k];
      } else if (v->is_boolean()) {
        EXPECT_EQ(cell, v->get<bool>() ? "true" : "false") << h[k];
      } else if (v->is_number()) {
        // Bit for bit: the printed double parses back to exactly the simulate value.
        EXPECT_EQ(std::strtod(cell.c_str(), nullptr), v->get<double>()) << h[k] << " row " << r;
      } else if (v->is_string()) {
        EXPECT_EQ(cell, v->get<std::string>()) << h[k];
      }
      ++compared;
    }
    EXPECT_GE(compared, 15U);
  }
  fs::remove_all(dir);
}

TEST(SweepCli, InterruptLeavesPreviousRunsCsvAndANamedPartialFile) {
  const auto dir = fresh_dir("sweep_sigint");
  const std::string c = test_controller();
  const auto out = dir / "out";
  // A previous complete sweep.
  ASSERT_EQ(run(kExe + " sweep --scenario split-mu --controller " + c + " --grid " +
                small_grid(dir, c, 2) + extra_sets(c) + " --jobs 2 --out " + out.string()),
            0);
  const std::string previous = read(out / "runs.csv");
  ASSERT_FALSE(previous.empty());
  // A long one, interrupted once it has started. 8 000 runs: the whole sweep must take far
  // longer than the 1.5 s before the interrupt (800 runs once finished within it, Release,
  // 2 cores), while a sanitizer build still completes a few runs by then.
  const auto grid = small_grid(dir, c, 4000);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    dup2(devnull, STDERR_FILENO);
    const std::string set =
        c == "none" ? "sim.lock_request=[\"ia\",\"iw_front\",\"iw_rear\"]" : "sim.h_s=0.001";
    execl(kExe.c_str(), kExe.c_str(), "sweep", "--scenario", "split-mu", "--controller", c.c_str(),
          "--grid", grid.c_str(), "--set", set.c_str(), "--jobs", "2", "--out", out.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(read(out / "runs.csv"), previous);  // untouched
  const auto partial = read(out / "runs.partial.csv");
  const auto rows = parse_csv(partial);
  ASSERT_GE(rows.size(), 2U) << "no run finished in 1.5 s?";
  EXPECT_LT(rows.size(), 8001U);
  for (const auto& r : rows)
    EXPECT_EQ(r.size(), rows[0].size());  // every row complete
  EXPECT_EQ(partial.back(), '\n');
  // No staging directory left behind beside the output.
  for (const auto& e : fs::directory_iterator(dir)) {
    const auto name = e.path().filename().string();
    EXPECT_FALSE(name.front() == '.' && name.find(".partial-") != std::string::npos) << e.path();
  }
  fs::remove_all(dir);
}

// The main job end to end (needs the controllers in the simulator; skipped before they are).
TEST(StudyCli, WholeStudyWritesEveryPartAndTheReport) {
  if (test_controller() == "none") GTEST_SKIP() << "this build's simulator has no controllers yet";
  const auto dir = fresh_dir("study_cli");
  const auto out = dir / "study";
  ASSERT_EQ(run(kExe + " study --jobs 2 --out " + out.string()), 0);
  const auto manifest = nlohmann::json::parse(read(out / "study.json"));
  // The study grids (1877 runs, issue 6), the reproduction profile with two grids (2 x
  // (750 sweeps + 1000 engine modes)), the five departures of issue 14 (1500 runs) and the
  // three supervision departures of issue 16 (3 x 750), then the robustness campaign (every
  // variant on every brake class's samples) and the authority map (cells x samples).
  const difflock::study::StudyDefinition def;
  const difflock::study::RobustnessDefinition rob;
  std::size_t samples = 0;
  for (const auto& c : rob.classes)
    samples += c.runs;
  const std::size_t campaign = difflock::study::robustness_variants(def, rob).size() * samples;
  const std::size_t authority = rob.dead_time_s.size() * rob.lag_s.size() *
                                rob.rate_limit_Nm_per_s.size() * rob.authority_runs;
  // The goal check: the best new and the best thesis variant on goal_runs gravel samples of
  // each fixed-brake class with a goal.
  const std::size_t goals = rob.goal_rates.size() * 2U * rob.goal_runs;
  EXPECT_EQ(manifest["runs"], 1877 + 3500 + 1500 + 2250 + campaign + authority + goals);
  std::printf("study: %s s simulation wall, %s runs/s\n",
              manifest["simulation_wall_s"].dump().c_str(), manifest["runs_per_s"].dump().c_str());
  for (const char* road : {"split_mu", "gravel"}) {
    for (const char* c : {"lqr", "mpc", "smc"}) {
      const auto runs = read(out / "sweeps" / road / c / "runs.csv");
      EXPECT_EQ(std::count(runs.begin(), runs.end(), '\n'), 126) << road << c;
      EXPECT_TRUE(fs::is_regular_file(out / "sweeps" / road / c / "pareto.csv"));
      EXPECT_TRUE(fs::is_regular_file(out / "representative" / road / c / "trace.csv"));
    }
    for (const char* m : {"zero", "driver_hold", "free", "limit_only"}) {
      EXPECT_TRUE(fs::is_regular_file(out / "engine_modes" / road / m / "runs.csv")) << m;
    }
    EXPECT_TRUE(fs::is_regular_file(out / "brake_actuator" / road / "runs.csv"));
  }
  EXPECT_TRUE(fs::is_regular_file(out / "estimator" / "trace.csv"));
  EXPECT_TRUE(fs::is_regular_file(out / "coupling.json"));
  EXPECT_TRUE(fs::is_regular_file(out / "report.html"));
  EXPECT_TRUE(fs::is_regular_file(out / "reproduction" / "printed" / "sweeps" / "gravel" / "smc" /
                                  "runs.csv"));
  EXPECT_TRUE(fs::is_regular_file(out / "departures" / "smc_boundary_layer" / "gravel" / "smc" /
                                  "runs.csv"));
  EXPECT_NE(read(out / "report.html").find("Departures from the thesis"), std::string::npos);
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "figures")) {
    if (e.path().extension() == ".png") {
      ++pngs;
      EXPECT_GT(fs::file_size(e.path()), 1000U) << e.path();
    }
  }
  EXPECT_GE(pngs, 1U);
  fs::remove_all(dir);
}
