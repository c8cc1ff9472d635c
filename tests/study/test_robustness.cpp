// Robustness campaign and authority map (issue 16 items 4, 5; study/robustness.hpp):
//  - the Wilson interval against its closed form: each bound solves
//    n (k/n − p)² = z² p (1 − p), and the k = 0 / k = n bounds are z²/(n + z²) and
//    n/(n + z²);
//  - the plan: every registered controller, both supervision profiles, the same sampled
//    conditions for every variant, samples inside their stated ranges;
//  - determinism: the campaign's runs.csv is byte-identical on 1 and 2 threads;
//  - the summary counts successes among the activated runs only.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "difflock/sim/sim_config.hpp"
#include "difflock/study/robustness.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/sweep.hpp"

namespace ds = difflock::study;
namespace fs = std::filesystem;

namespace {

std::map<std::string, std::string> as_map(const ds::Overrides& o) {
  std::map<std::string, std::string> m;
  for (const auto& x : o)
    m[x.key] = x.value;
  return m;
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST(Robustness, WilsonIntervalSolvesItsDefiningQuadratic) {
  const double z = 1.959963984540054;
  for (std::size_t n : {1U, 7U, 40U, 150U, 1000U}) {
    for (std::size_t k = 0; k <= n; k += (n > 50 ? n / 10 : 1)) {
      const auto ci = ds::wilson_interval(k, n);
      const double ph = static_cast<double>(k) / static_cast<double>(n);
      EXPECT_LE(ci.lo, ph + 1e-15);
      EXPECT_GE(ci.hi, ph - 1e-15);
      for (double p : {ci.lo, ci.hi}) {
        if (p == 0.0 && k == 0) continue;  // the lower bound at k = 0 is exactly 0
        if (p == 1.0 && k == n) continue;
        const double lhs = static_cast<double>(n) * (ph - p) * (ph - p);
        EXPECT_NEAR(lhs, z * z * p * (1.0 - p), 1e-12 * (1.0 + lhs)) << k << "/" << n;
      }
    }
    const double nn = static_cast<double>(n);
    EXPECT_EQ(ds::wilson_interval(0, n).lo, 0.0);
    EXPECT_NEAR(ds::wilson_interval(0, n).hi, z * z / (nn + z * z), 1e-15);
    EXPECT_NEAR(ds::wilson_interval(n, n).lo, nn / (nn + z * z), 1e-15);
    EXPECT_EQ(ds::wilson_interval(n, n).hi, 1.0);
  }
  // A textbook value: 8 of 10 at 95 %: [0.4902, 0.9433] (Wilson 1927; Newcombe 1998, Table I).
  EXPECT_NEAR(ds::wilson_interval(8, 10).lo, 0.4902, 5e-5);
  EXPECT_NEAR(ds::wilson_interval(8, 10).hi, 0.9433, 5e-5);
}

TEST(Robustness, PlanCoversEveryControllerWithPairedSamples) {
  const ds::StudyDefinition def;
  const ds::RobustnessDefinition rob;
  const auto variants = ds::robustness_variants(def, rob);
  std::set<std::string> names, covered;
  for (const auto& v : variants) {
    names.insert(v.name);
    covered.insert(v.controller);
  }
  for (const auto& c : difflock::sim::controller_names()) {
    if (c == "none") continue;
    EXPECT_TRUE(covered.count(c)) << c;
    EXPECT_TRUE(names.count(c) && names.count(c + "+driver")) << c;
  }
  EXPECT_TRUE(names.count("smc:thesis") && names.count("smc:thesis+driver"));
  // The estimator options of issue 16 item 2, on every controller beyond the thesis only.
  for (const auto& v : variants) {
    const bool thesis = std::find(def.controllers.begin(), def.controllers.end(), v.controller) !=
                        def.controllers.end();
    for (const auto& [suffix, o] : rob.estimator_variants) {
      EXPECT_EQ(names.count(v.controller + suffix), thesis ? 0U : 1U) << v.controller << suffix;
    }
  }
  const auto est = as_map(std::find_if(variants.begin(), variants.end(), [](const auto& v) {
                            return v.name == "mpc_act+est";
                          })->overrides);
  EXPECT_EQ(est.at("estimator.force_model"), "integrated_random_walk");
  const auto thesis = as_map(std::find_if(variants.begin(), variants.end(), [](const auto& v) {
                               return v.name == "lqr:thesis";
                             })->overrides);
  EXPECT_EQ(thesis.at("lqr.feedforward"), "pinv_saturate");  // the reproduction profile

  ds::StudyPlan plan;
  plan.definition = def;
  const fs::path out = "/tmp/difflock_robustness_plan_unused";
  ds::append_robustness_campaign(plan, out, rob);
  std::size_t expected = 0;
  for (const auto& c : rob.classes)
    expected += c.runs * variants.size();
  ASSERT_EQ(plan.specs.size(), expected);
  // Sample i is the same conditions for every variant of a class.
  const auto& a = plan.parts[0];
  const auto& b = plan.parts[1];
  for (std::size_t i = 0; i < a.count; ++i) {
    auto ma = as_map(plan.specs[a.first + i].overrides);
    auto mb = as_map(plan.specs[b.first + i].overrides);
    for (const char* k : {"scenario.entry_speed_kmh", "road.grade_percent", "truck.mass_kg",
                          "truck.brake_lag_s", "sensors.seed"})
      EXPECT_EQ(ma.at(k), mb.at(k));
    EXPECT_EQ(plan.specs[a.first + i].scenario, plan.specs[b.first + i].scenario);
  }
  std::map<std::string, int> roads;
  for (const auto& p : plan.parts) {
    if (p.dir.find("/random/") == std::string::npos) continue;
    for (std::size_t i = p.first; i < p.first + p.count; ++i) {
      const auto m = as_map(plan.specs[i].overrides);
      const double v = std::stod(m.at("scenario.entry_speed_kmh"));
      const double dead = std::stod(m.at("truck.brake_dead_time_s"));
      const double lag = std::stod(m.at("truck.brake_lag_s"));
      const double grade = std::stod(m.at("road.grade_percent"));
      EXPECT_TRUE(v >= 10.0 && v <= 60.0);
      EXPECT_TRUE(dead >= 0.0 && dead <= 0.05);
      EXPECT_TRUE(lag >= 0.01 && lag <= 0.15);
      EXPECT_TRUE(grade >= 0.0 && grade <= (v <= 40.0 ? 10.0 : 10.0 - 5.0 * (v - 40.0) / 20.0));
      roads[m.count("road.type") ? "patch" : plan.specs[i].scenario]++;
    }
  }
  EXPECT_GT(roads["gravel"], 0);
  EXPECT_GT(roads["split-mu"], 0);
  EXPECT_GT(roads["patch"], 0);
}

TEST(Robustness, CampaignIsIdenticalOnOneAndTwoThreads) {
  ds::RobustnessDefinition rob;
  rob.classes = {{"random", 2, 0.0, 0.0, true}};
  const fs::path out = fs::temp_directory_path() / "difflock_test_robustness";
  fs::remove_all(out);
  ds::write_robustness_roads(out, rob);
  ds::StudyPlan plan;
  ds::append_robustness_campaign(plan, out, rob);
  for (auto& s : plan.specs)
    s.overrides.push_back({"sim.duration_s", "6"});  // the test's time budget
  const auto run = ds::simulator_run_function();
  ds::SweepOptions one, two;
  one.jobs = 1;
  two.jobs = 2;
  const auto r1 = ds::run_sweep(plan.specs, run, one);
  const auto r2 = ds::run_sweep(plan.specs, run, two);
  EXPECT_EQ(ds::format_runs_csv(plan.specs, r1.metrics),
            ds::format_runs_csv(plan.specs, r2.metrics));
  // The summary of the same metrics is identical too, and counts what the runs say.
  const ds::RobustnessVariant best = ds::best_variant(plan, r1.metrics, rob);
  ds::write_robustness_outputs(out / "a", plan, r1.metrics, rob, best);
  ds::write_robustness_outputs(out / "b", plan, r2.metrics, rob, best);
  EXPECT_EQ(read(out / "a/robustness/summary.csv"), read(out / "b/robustness/summary.csv"));
  fs::remove_all(out);
}

TEST(Robustness, SummaryCountsSuccessesAmongActivatedRuns) {
  ds::RobustnessDefinition rob;
  rob.classes = {{"default", 5, 0.01, 0.03, false}};
  ds::StudyPlan plan;
  ds::append_robustness_campaign(plan, "/tmp/difflock_robustness_unused", rob);
  std::vector<nlohmann::json> metrics(plan.specs.size());
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    const std::size_t j = i % 5;  // 0, 1, 2 synchronized; 3 timeout; 4 never activated
    auto& m = metrics[i];
    m["synchronized"] = j < 3;
    m["t_start_s"] = j == 4 ? nlohmann::json(nullptr) : nlohmann::json(1.0);
    m["t_sync_s"] = j < 3 ? nlohmann::json(0.5 + static_cast<double>(j)) : nlohmann::json(nullptr);
    m["v_loss_mps"] = j < 3 ? nlohmann::json(0.1) : nlohmann::json(nullptr);
    m["failure"] = j < 3 ? nlohmann::json(nullptr)
                         : nlohmann::json(j == 3 ? "aborted:timeout" : "never_activated");
  }
  const fs::path out = fs::temp_directory_path() / "difflock_test_robustness_summary";
  fs::remove_all(out);
  const auto best = ds::best_variant(plan, metrics, rob);
  ds::write_robustness_outputs(out, plan, metrics, rob, best);
  const std::string csv = read(out / "robustness/summary.csv");
  const auto ci = ds::wilson_interval(3, 4);
  std::ostringstream row;
  row << "default," << plan.parts[0].dir.substr(std::string("robustness/default/").size()) << ",";
  const auto at = csv.find(row.str());
  ASSERT_NE(at, std::string::npos) << csv;
  const std::string line = csv.substr(at, csv.find('\n', at) - at);
  // runs 5, activated 4, synchronized 3, released 0, rate 0.75, CI, resolved 0.75, within
  // 2 s 0.5 (t_sync 0.5, 1.5, 2.5), median t_sync 1.5.
  EXPECT_NE(line.find(",5,4,3,0,0.75," + ds::format_double(ci.lo) + "," + ds::format_double(ci.hi) +
                      ",0.75,0.5,1.5,0.1,\"aborted:timeout 1\""),
            std::string::npos)
      << line;
  EXPECT_TRUE(fs::exists(out / "robustness/report.md"));
  // by_road.csv splits every class x variant row by road: the roads' counts add up to it.
  const std::string by_road = read(out / "robustness/by_road.csv");
  std::size_t runs = 0, activated = 0, synchronized = 0;
  std::istringstream lines(by_road);
  std::string l;
  std::getline(lines, l);  // header
  while (std::getline(lines, l)) {
    std::vector<std::string> f;
    std::stringstream cells(l);
    for (std::string c; std::getline(cells, c, ',') && f.size() < 7;)
      f.push_back(c);
    if (f[1] != plan.parts[0].dir.substr(std::string("robustness/default/").size())) continue;
    runs += std::stoul(f[4]);
    activated += std::stoul(f[5]);
    synchronized += std::stoul(f[6]);
  }
  EXPECT_EQ(runs, 5U);
  EXPECT_EQ(activated, 4U);
  EXPECT_EQ(synchronized, 3U);
  fs::remove_all(out);
}
