// Sweep runner: thread-count independence, cancellation prefix, failure handling, and the
// runs.csv / pareto.csv formats. The RunFunction here is a test fixture (a closed-form
// function of the overrides), standing in for the simulator; the real closed loop is
// checked against `difflock simulate` in test_sweep_cli.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "difflock/common/error.hpp"
#include "difflock/study/grid.hpp"
#include "difflock/study/pareto.hpp"
#include "difflock/study/sweep.hpp"
#include "difflock/study/thread_pool.hpp"

namespace ds = difflock::study;

namespace {

double param(const ds::RunSpec& s, const std::string& key) {
  for (const auto& o : s.overrides) {
    if (o.key == key) return std::strtod(o.value.c_str(), nullptr);
  }
  return 0.0;
}

// Fixture: deterministic metrics from the SMC gains; k1 == 50 && k2 == 5 "fails"; the
// sleep varies with the gains so completion order differs from index order.
nlohmann::json fixture_run(const ds::RunSpec& s) {
  const double k1 = param(s, "smc.k1");
  const double k2 = param(s, "smc.k2");
  const double k3 = param(s, "smc.k3");
  std::this_thread::sleep_for(
      std::chrono::microseconds(static_cast<int>(std::fmod(k1 * 7 + k2 * 3 + k3, 13.0) * 40)));
  if (k1 == 50 && k2 == 5)
    return {{"synchronized", false}, {"failure", "timeout, no lock"}, {"t_start_s", 1.0}};
  const double t_sync = 1.0 + 10.0 / (k1 + k2) + 0.01 * k3;
  return {{"synchronized", true},
          {"failure", nullptr},
          {"t_start_s", 1.0 / 3.0},
          {"t_end_s", 1.0 / 3.0 + t_sync},
          {"t_sync_s", t_sync},
          {"v_loss_mps", std::sin(k1 * k3) + 2.0},
          {"jerk_rms_mps3", k2 / 7.0},
          {"brake_impulse_Nms", 1000.0 * k2 / (k3 + 1.0)},
          {"engine_impulse_Nms", 5000.0 + k1},
          {"lock_times_s", {{"ia", 0.5}, {"iw_front", 1.25}, {"iw_rear", nullptr}}},
          {"shock_energy_J", 0.1},
          {"peak_yaw_moment_Nm", -3.0e3},
          {"peak_brake_torque_Nm", 1.0e4},
          {"controller_step_us", 1.5}};
}

std::vector<ds::RunSpec> smc_specs() {
  std::vector<ds::RunSpec> specs;
  const auto tunings = ds::expand_grid(ds::builtin_grid("thesis_smc"));
  for (std::size_t i = 0; i < tunings.size(); ++i) {
    specs.push_back({"split_mu/smc/" + std::to_string(i), "split_mu", "smc", tunings[i], {}});
  }
  return specs;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    out.push_back(l);
  return out;
}

ds::ParallelOptions jobs_opt(unsigned jobs) {
  ds::ParallelOptions o;
  o.jobs = jobs;
  return o;
}

ds::SweepOptions sweep_opt(unsigned jobs) {
  ds::SweepOptions o;
  o.jobs = jobs;
  return o;
}

}  // namespace

TEST(ThreadPool, EveryIndexOnceAndPrefixOnCancel) {
  for (unsigned jobs : {1U, 2U, 5U}) {
    std::vector<std::atomic<int>> hits(1000);
    EXPECT_EQ(ds::parallel_for_indexed(
                  hits.size(), [&](std::size_t i) { ++hits[i]; }, jobs_opt(jobs)),
              1000U);
    for (auto& h : hits)
      EXPECT_EQ(h.load(), 1);
  }
  std::atomic<bool> cancel{false};
  std::vector<std::atomic<int>> hits(500);
  ds::ParallelOptions opt;
  opt.jobs = 3;
  opt.cancel = &cancel;
  const auto done = ds::parallel_for_indexed(
      hits.size(),
      [&](std::size_t i) {
        if (i == 100) cancel = true;
        std::this_thread::sleep_for(std::chrono::microseconds(50));
        ++hits[i];
      },
      opt);
  EXPECT_GE(done, 101U);
  EXPECT_LT(done, 500U);
  for (std::size_t i = 0; i < hits.size(); ++i)
    EXPECT_EQ(hits[i].load(), i < done ? 1 : 0) << i;
}

TEST(ThreadPool, LowestIndexExceptionRethrown) {
  EXPECT_THROW(ds::parallel_for_indexed(
                   50,
                   [](std::size_t i) {
                     if (i % 10 == 7) throw std::out_of_range("x");
                   },
                   jobs_opt(2)),
               std::out_of_range);
  EXPECT_EQ(ds::resolve_jobs(3), 3U);
  EXPECT_GE(ds::resolve_jobs(0), 1U);
}

TEST(Sweep, IdenticalFilesForAnyThreadCount) {
  const auto specs = smc_specs();
  std::string reference;
  for (unsigned jobs : {1U, 2U, 3U, 8U}) {
    ds::SweepOptions opt;
    opt.jobs = jobs;
    std::size_t calls = 0;
    std::size_t last_done = 0;
    opt.progress = [&](const ds::SweepProgress& p) {
      ++calls;
      EXPECT_EQ(p.total, specs.size());
      EXPECT_GE(p.done, last_done);
      last_done = p.done;
    };
    const auto r = ds::run_sweep(specs, fixture_run, opt);
    EXPECT_FALSE(r.cancelled);
    EXPECT_EQ(r.completed, specs.size());
    EXPECT_GE(calls, 1U);
    EXPECT_EQ(last_done, specs.size());
    const std::string csv =
        ds::format_runs_csv(specs, r.metrics) + ds::format_pareto_csv(specs, r.metrics);
    if (reference.empty()) {
      reference = csv;
    } else {
      EXPECT_EQ(csv, reference) << "jobs=" << jobs;
    }
  }
}

TEST(Sweep, RunsCsvColumnsAndValues) {
  const auto specs = smc_specs();
  const auto r = ds::run_sweep(specs, fixture_run, sweep_opt(2));
  const auto l = lines(ds::format_runs_csv(specs, r.metrics));
  ASSERT_EQ(l.size(), 126U);
  EXPECT_EQ(l[0],
            "run,label,scenario,controller,smc.phi_radps,smc.q1,smc.q2,smc.q3,smc.k1,smc.k2,smc.k3,"
            "synchronized,failure,t_start_s,t_end_s,t_sync_s,v_loss_mps,jerk_rms_mps3,"
            "brake_impulse_Nms,engine_impulse_Nms,lock_times_s.ia,lock_times_s.iw_front,"
            "lock_times_s.iw_rear,shock_energy_J,peak_yaw_moment_Nm,peak_brake_torque_Nm,"
            "peak_brake_request_Nm,overspeed_max_mps,abort_reason,controller_step_us");
  // Row 0: k = (5, 5, 5). t_start = 1/3 printed so it parses back to the same double.
  std::vector<std::string> cells;
  std::stringstream row(l[1]);
  for (std::string c; std::getline(row, c, ',');)
    cells.push_back(c);
  ASSERT_EQ(cells.size(), 30U);
  EXPECT_EQ(cells[0], "0");
  EXPECT_EQ(cells[1], "split_mu/smc/0");
  EXPECT_EQ(cells[8], "5");
  EXPECT_EQ(cells[11], "true");
  EXPECT_EQ(cells[12], "");
  EXPECT_EQ(std::strtod(cells[13].c_str(), nullptr), 1.0 / 3.0);
  EXPECT_EQ(std::strtod(cells[14].c_str(), nullptr), r.metrics[0]["t_end_s"].get<double>());
  EXPECT_EQ(cells[20], "0.5");
  EXPECT_EQ(cells[22], "");  // null lock time
  // The failing tunings: k1 = 50, k2 = 5 -> indices 100..104, with a reason and no numbers.
  EXPECT_NE(l[101].find(",false,\"timeout, no lock\",1,,"), std::string::npos) << l[101];
}

TEST(Sweep, ParetoCsvMatchesFrontsAndExcludesFailures) {
  const auto specs = smc_specs();
  const auto r = ds::run_sweep(specs, fixture_run, sweep_opt(2));
  const auto l = lines(ds::format_pareto_csv(specs, r.metrics));
  ASSERT_GE(l.size(), 2U);
  EXPECT_EQ(l[0], "x_metric,y_metric,rank,run,label,x,y");
  std::size_t rows_tv = 0;
  std::vector<double> x, y;
  std::vector<bool> ok;
  for (const auto& m : r.metrics) {
    ok.push_back(m["synchronized"].get<bool>());
    x.push_back(ok.back() ? m["t_sync_s"].get<double>() : 0.0);
    y.push_back(ok.back() ? m["v_loss_mps"].get<double>() : 0.0);
  }
  const auto front = ds::pareto_front_2d(x, y, ok);
  for (std::size_t i = 1; i < l.size(); ++i) {
    if (l[i].rfind("t_sync_s,v_loss_mps,", 0) != 0) continue;
    std::vector<std::string> c;
    std::stringstream row(l[i]);
    for (std::string s; std::getline(row, s, ',');)
      c.push_back(s);
    const auto run = std::stoul(c[3]);
    ASSERT_LT(rows_tv, front.size());
    EXPECT_EQ(run, front[rows_tv]);
    EXPECT_TRUE(r.metrics[run]["synchronized"].get<bool>());
    EXPECT_EQ(std::strtod(c[5].c_str(), nullptr), x[run]);
    ++rows_tv;
  }
  EXPECT_EQ(rows_tv, front.size());
}

TEST(Sweep, CancelGivesPrefixAndErrorsBecomeFailures) {
  const auto specs = smc_specs();
  std::atomic<bool> cancel{false};
  ds::SweepOptions opt;
  opt.jobs = 2;
  opt.cancel = &cancel;
  const auto r = ds::run_sweep(
      specs,
      [&](const ds::RunSpec& s) {
        if (s.label == "split_mu/smc/10") cancel = true;
        if (s.label == "split_mu/smc/3")
          throw std::runtime_error("CARE has no stabilizing solution");
        return fixture_run(s);
      },
      opt);
  EXPECT_TRUE(r.cancelled);
  EXPECT_GE(r.completed, 11U);
  EXPECT_LT(r.completed, specs.size());
  for (std::size_t i = 0; i < r.completed; ++i)
    EXPECT_TRUE(r.metrics[i].is_object()) << i;
  EXPECT_EQ(r.metrics[3]["failure"], "error: CARE has no stabilizing solution");
  EXPECT_EQ(r.metrics[3]["synchronized"], false);
  EXPECT_EQ(lines(ds::format_runs_csv(specs, r.metrics, r.completed)).size(), r.completed + 1);
}

TEST(Sweep, InputErrorStopsTheSweep) {
  const auto specs = smc_specs();
  EXPECT_THROW(ds::run_sweep(
                   specs,
                   [](const ds::RunSpec&) -> nlohmann::json {
                     throw difflock::InputError({"--set", 0, "smc.k9"}, "unknown key");
                   },
                   sweep_opt(2)),
               difflock::InputError);
}

TEST(Sweep, CsvQuoting) {
  std::vector<ds::RunSpec> specs{{"a,b", "file \"x\".toml", "smc", {{"smc.k1", "1"}}, {}}};
  std::vector<nlohmann::json> m{{{"synchronized", false}, {"failure", "line1\nline2"}}};
  const auto csv = ds::format_runs_csv(specs, m);
  EXPECT_NE(csv.find("0,\"a,b\",\"file \"\"x\"\".toml\",smc,1,false,\"line1\nline2\""),
            std::string::npos)
      << csv;
}
