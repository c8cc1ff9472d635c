// The whole study's stages (study/whole_study.hpp), which the CLI, difflock.study and
// difflock.dask.study all drive: stage 1 is the study plan plus the robustness campaign,
// stage 2 the authority map of the campaign's best variant, planned from stage 1's results
// exactly as the explicit calls of robustness.hpp plan it; protocol errors throw; the
// directory gets robustness/ and study.json with the stage wall times. Metrics come from a
// closed-form fixture (the simulator is tested elsewhere), so this runs in milliseconds.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "difflock/study/robustness.hpp"
#include "difflock/study/study.hpp"
#include "difflock/study/whole_study.hpp"

namespace ds = difflock::study;
namespace fs = std::filesystem;

namespace {

// A campaign small enough for a unit test; the stages do not depend on its size.
ds::RobustnessDefinition small_campaign() {
  ds::RobustnessDefinition rob;
  rob.classes = {{"default", 3, 0.01, 0.03, false}, {"slow", 2, 0.03, 0.06, false}};
  return rob;
}

// Run i synchronizes unless i % 5 == 3 (timeout) or 4 (never activated); t_sync and v_loss
// depend on i so that the campaign has a unique best variant.
std::vector<nlohmann::json> fixture_metrics(std::size_t first, std::size_t n) {
  std::vector<nlohmann::json> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = first + k;
    const std::size_t j = i % 5;
    auto& m = out[k];
    const double t = 0.5 + static_cast<double>(i % 13) * 0.1;
    m["synchronized"] = j < 3;
    m["t_start_s"] = j == 4 ? nlohmann::json(nullptr) : nlohmann::json(1.0);
    m["t_sync_s"] = j < 3 ? nlohmann::json(t) : nlohmann::json(nullptr);
    m["v_loss_mps"] = j < 3 ? nlohmann::json(0.2 * t) : nlohmann::json(nullptr);
    m["failure"] = j < 3 ? nlohmann::json(nullptr)
                         : nlohmann::json(j == 3 ? "aborted:timeout" : "never_activated");
  }
  return out;
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class WholeStudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "difflock_test_whole_study";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

TEST_F(WholeStudyTest, StagesPlanWhatTheExplicitCallsPlan) {
  const ds::RobustnessDefinition rob = small_campaign();
  ds::WholeStudy whole(dir_, {}, rob);

  // The same plan by the explicit calls (what cli/study.cpp did before the stages).
  ds::StudyPlan plan = ds::make_study_plan(dir_);
  ds::append_robustness_campaign(plan, dir_, rob);
  ASSERT_EQ(whole.stage(), 0U);
  ASSERT_EQ(whole.pending().size(), plan.specs.size());
  for (std::size_t i = 0; i < plan.specs.size(); ++i)
    ASSERT_EQ(whole.pending()[i].label, plan.specs[i].label) << i;

  const auto m1 = fixture_metrics(0, plan.specs.size());
  whole.submit(m1, 2.0);
  const auto best = ds::best_variant(plan, m1, rob);
  EXPECT_EQ(whole.best().name, best.name);
  const std::size_t first = plan.specs.size();
  ds::append_authority_map(plan, dir_, rob, best);
  const ds::GoalVariants goals = ds::goal_variants(plan, m1, rob);
  ds::append_goal_check(plan, dir_, rob, goals);
  ASSERT_EQ(whole.stage(), 1U);
  ASSERT_GT(whole.pending().size(), 0U);
  ASSERT_EQ(whole.pending().size(), plan.specs.size() - first);
  for (std::size_t i = 0; i < whole.pending().size(); ++i) {
    EXPECT_EQ(whole.pending()[i].label, plan.specs[first + i].label) << i;
    const std::string& label = whole.pending()[i].label;
    EXPECT_TRUE(label.starts_with("robustness/authority/") ||
                label.starts_with("robustness/goals/"))
        << label;
  }
  whole.submit(fixture_metrics(first, whole.pending().size()), 0.5);
  EXPECT_TRUE(whole.done());
  EXPECT_TRUE(whole.pending().empty());
  EXPECT_EQ(whole.metrics().size(), plan.specs.size());
  EXPECT_DOUBLE_EQ(whole.wall_s(), 2.5);
}

TEST_F(WholeStudyTest, WritesRobustnessAndTheStageWallTimes) {
  ds::WholeStudy whole(dir_, {}, small_campaign());
  whole.submit(fixture_metrics(0, whole.pending().size()), 3.0);
  whole.submit(
      fixture_metrics(whole.plan().specs.size() - whole.pending().size(), whole.pending().size()),
      1.0);
  whole.write_outputs({{"jobs", 2}});
  for (const char* f :
       {"study.json", "robustness/summary.csv", "robustness/authority.csv", "robustness/goals.csv",
        "robustness/report.md", "sweeps/gravel/mpc/runs.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / f)) << f;
  }
  // The campaign's road maps live in the (staging) directory; runs.csv names them relative
  // to it, so the study's files do not depend on where it was written.
  std::size_t relative_maps = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_)) {
    if (e.path().filename() != "runs.csv") continue;
    const std::string csv = read(e.path());
    EXPECT_EQ(csv.find(dir_.string()), std::string::npos) << e.path();
    relative_maps += csv.find(",robustness/roads/") != std::string::npos ? 1U : 0U;
  }
  EXPECT_GT(relative_maps, 0U);
  const auto study = nlohmann::json::parse(read(dir_ / "study.json"));
  EXPECT_EQ(study["jobs"], 2);
  EXPECT_EQ(study["runs"], whole.plan().specs.size());
  EXPECT_DOUBLE_EQ(study["simulation_wall_s"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(study["runs_per_s"].get<double>(),
                   static_cast<double>(whole.plan().specs.size()) / 4.0);
  EXPECT_DOUBLE_EQ(study["robustness"]["authority_wall_s"].get<double>(), 1.0);
}

TEST_F(WholeStudyTest, ProtocolErrorsThrow) {
  ds::WholeStudy whole(dir_, {}, small_campaign());
  EXPECT_THROW(whole.write_outputs({}), std::invalid_argument);                   // no results yet
  EXPECT_THROW(whole.submit(fixture_metrics(0, 3), 1.0), std::invalid_argument);  // wrong count
  EXPECT_EQ(whole.stage(), 0U);  // a rejected submit changes nothing
  whole.submit(fixture_metrics(0, whole.pending().size()), 1.0);
  EXPECT_THROW(whole.write_outputs({}), std::invalid_argument);  // stage 2 pending
  whole.submit(fixture_metrics(0, whole.pending().size()), 1.0);
  EXPECT_THROW(whole.submit({}, 1.0), std::invalid_argument);  // after the last stage
}

// The goal check: the best variant beyond the thesis and the best thesis variant, on the same
// gravel-only samples, goal_runs per fixed-brake class with a goal; goals.csv has one row
// per class and variant with the goal rate and its verdict.
TEST_F(WholeStudyTest, GoalCheckRunsBothBestVariantsOnTheSameGravelSamples) {
  ds::RobustnessDefinition rob = small_campaign();
  rob.goal_runs = 7;
  ds::StudyPlan plan;
  ds::append_robustness_campaign(plan, dir_, rob);
  const auto metrics = fixture_metrics(0, plan.specs.size());
  const ds::GoalVariants g = ds::goal_variants(plan, metrics, rob);
  const auto& thesis = plan.definition.controllers;
  EXPECT_EQ(std::count(thesis.begin(), thesis.end(), g.best_new.controller), 0) << g.best_new.name;
  EXPECT_EQ(std::count(thesis.begin(), thesis.end(), g.best_thesis.controller), 1)
      << g.best_thesis.name;
  const std::size_t first = plan.specs.size();
  ds::append_goal_check(plan, dir_, rob, g);
  ASSERT_EQ(plan.specs.size() - first, rob.goal_rates.size() * 2U * rob.goal_runs);
  for (std::size_t c = 0; c < rob.goal_rates.size(); ++c) {
    for (std::size_t i = 0; i < rob.goal_runs; ++i) {
      const auto& a = plan.specs[first + (2 * c) * rob.goal_runs + i];
      const auto& b = plan.specs[first + (2 * c + 1) * rob.goal_runs + i];
      EXPECT_EQ(a.scenario, "gravel");
      EXPECT_EQ(a.controller, g.best_new.controller);
      EXPECT_EQ(b.controller, g.best_thesis.controller);
      for (const char* key : {"road.gravel_seed_left", "scenario.entry_speed_kmh", "truck.mass_kg",
                              "truck.brake_lag_s"}) {
        std::string va, vb;
        for (const auto& o : a.overrides)
          if (o.key == key) va = o.value;
        for (const auto& o : b.overrides)
          if (o.key == key) vb = o.value;
        EXPECT_FALSE(va.empty()) << key;
        EXPECT_EQ(va, vb) << key;  // paired samples
      }
    }
  }
  auto all = fixture_metrics(0, plan.specs.size());
  ds::write_robustness_outputs(dir_, plan, all, rob, g.best_new);
  const std::string csv = read(dir_ / "robustness/goals.csv");
  // A header, then one row per goal class and variant (best new, best thesis).
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')),
            1 + rob.goal_rates.size() * 2);
  EXPECT_NE(csv.find("default," + g.best_new.name + "," + g.best_new.controller + ",best_new,7,"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find(",0.99,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("slow," + g.best_thesis.name), std::string::npos) << csv;
}
