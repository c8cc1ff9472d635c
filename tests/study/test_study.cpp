// The study plan: what runs, where its outputs go, and the study directory it writes.
// Metrics come from a closed-form test fixture (the simulator is tested elsewhere).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "difflock/study/grid.hpp"
#include "difflock/study/study.hpp"

namespace ds = difflock::study;
namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool has(const ds::Overrides& o, const std::string& key, const std::string& value) {
  for (const auto& x : o) {
    if (x.key == key && x.value == value) return true;
  }
  return false;
}

}  // namespace

TEST(StudyPlan, EveryPartOfIssue6) {
  const fs::path out = "/tmp/difflock_study_plan_unused";
  const auto plan = ds::make_study_plan(out);
  // 3 controllers x 125 x 2 roads + 4 modes x 125 x 2 roads + 3 x 2 representative
  // + 1 estimator + 10 x 6 brake settings x 2 roads; the same sweeps and modes for each of
  // the two reproductions (printed and bandwidth grids); the departures: 2 roads x 125 x
  // (LQR feedforward, LQR clamp, SMC phi, limit-only reference, the three driver-supervision
  // options on the three controllers, rescaled LQR and MPC grids).
  EXPECT_EQ(plan.specs.size(), 750U + 1000U + 6U + 1U + 120U + 2U * (750U + 1000U) +
                                   2U * 125U * (1U + 1U + 1U + 1U + 9U + 2U));
  std::set<std::string> labels;
  std::size_t next = 0;
  for (const auto& p : plan.parts) {
    EXPECT_EQ(p.first, next) << p.dir;  // parts tile the spec list in order
    next += p.count;
  }
  EXPECT_EQ(next, plan.specs.size());
  for (const auto& s : plan.specs)
    labels.insert(s.label);
  EXPECT_EQ(labels.size(), plan.specs.size());

  auto part = [&](const std::string& dir) -> const ds::StudyPart& {
    for (const auto& p : plan.parts) {
      if (p.dir == dir) return p;
    }
    throw std::runtime_error("no part " + dir);
  };
  EXPECT_EQ(part("sweeps/split_mu/lqr").count, 125U);
  EXPECT_EQ(part("sweeps/gravel/smc").count, 125U);
  for (const auto& [m, value] :
       {std::pair{"zero", "zero"}, std::pair{"driver_hold", "driver_hold"},
        std::pair{"free", "free"}, std::pair{"limit_only", "limit_only"}}) {
    const auto& p = part(std::string("engine_modes/gravel/") + m);
    EXPECT_EQ(p.count, 125U);
    EXPECT_TRUE(has(plan.specs[p.first].overrides, "engine.mode", value));
    EXPECT_EQ(plan.specs[p.first].controller, "smc");
  }
  const auto smc = ds::expand_grid(ds::builtin_grid("thesis_smc"));
  const auto& rep = plan.specs[part("representative/split_mu/smc").first];
  EXPECT_EQ(rep.overrides, smc[62]);
  EXPECT_TRUE(has(rep.overrides, "smc.k1", "27.5"));  // the centre of the grid
  EXPECT_EQ(rep.trace_dir, out / "representative/split_mu/smc");
  EXPECT_EQ(plan.specs[part("estimator").first].trace_dir, out / "estimator");
  EXPECT_EQ(plan.specs[part("estimator").first].scenario, "split-mu");
  const auto& brake = part("brake_actuator/gravel");
  EXPECT_EQ(brake.count, 60U);
  const auto& b0 = plan.specs[brake.first].overrides;
  EXPECT_TRUE(has(b0, "truck.brake_lag_s", "0.01"));
  EXPECT_TRUE(has(b0, "truck.brake_dead_time_s", "0"));
  EXPECT_TRUE(has(b0, "smc.k2", "27.5"));
  EXPECT_TRUE(has(plan.specs[brake.first + brake.count - 1].overrides, "truck.brake_lag_s", "0.1"));
  for (const auto& s : plan.specs) {
    if (s.label.find("representative") == std::string::npos &&
        s.label.find("estimator") == std::string::npos) {
      EXPECT_TRUE(s.trace_dir.empty()) << s.label;  // traces only where asked
    }
  }
}

TEST(StudyPlan, WritesTheLayoutTheReportReads) {
  const fs::path out = fs::temp_directory_path() / "difflock_test_study_out";
  fs::remove_all(out);
  const auto plan = ds::make_study_plan(out);
  std::vector<nlohmann::json> metrics;
  for (std::size_t i = 0; i < plan.specs.size(); ++i) {
    const double t = 1.0 + static_cast<double>(i % 7) * 0.25;
    metrics.push_back({{"synchronized", i % 11 != 3},
                       {"failure", i % 11 != 3 ? nlohmann::json() : nlohmann::json("timeout")},
                       {"t_sync_s", t},
                       {"v_loss_mps", 2.0 / t}});
  }
  ds::write_study_outputs(out, plan, metrics, {{"k", {1, 2}}}, {{"jobs", 2}});
  for (const char* f :
       {"study.json", "coupling.json", "sweeps/gravel/mpc/runs.csv", "sweeps/gravel/mpc/pareto.csv",
        "engine_modes/split_mu/limit_only/runs.csv", "brake_actuator/split_mu/runs.csv",
        "representative/gravel/lqr/metrics.json", "estimator/metrics.json"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  }
  const auto study = nlohmann::json::parse(read(out / "study.json"));
  EXPECT_EQ(study["runs"], plan.specs.size());
  EXPECT_EQ(study["jobs"], 2);
  EXPECT_EQ(study["brake_actuator"]["lag_key"], "truck.brake_lag_s");
  // The report's departures table and grid spans come from here.
  ASSERT_EQ(study["departures"].size(), 8U);  // issue 14 five, issue 16 three
  EXPECT_EQ(study["departures"][0]["option"], "lqr.feedforward");
  EXPECT_EQ(study["departures"][0]["pairs"][0]["without"],
            "reproduction/printed/sweeps/split_mu/lqr");
  EXPECT_TRUE(
      fs::is_regular_file(out / "departures/lqr_allocated_feedforward/gravel/lqr/runs.csv"));
  EXPECT_TRUE(
      fs::is_regular_file(out / "reproduction/bandwidth/engine_modes/gravel/zero/runs.csv"));
  EXPECT_EQ(study["reproduction"]["grids"].size(), 9U);
  EXPECT_EQ(study["reproduction"]["overrides"]["lqr.feedforward"], "pinv_saturate");
  const auto csv = read(out / "sweeps/split_mu/lqr/runs.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 126);
  EXPECT_NE(csv.find("split_mu/lqr/000"), std::string::npos);
  fs::remove_all(out);
}

TEST(StudyPlan, CouplingDataMatchesTheClosedFormsAndMarksTheGears) {
  const auto j = ds::coupling_data();
  ASSERT_EQ(j["k"].size(), 201U);
  for (std::size_t i = 0; i < j["k"].size(); i += 25) {
    const double k = j["k"][i].get<double>();
    // (2.17), (2.19) with J_e^eqv = k J_w: independent closed forms as the oracle.
    EXPECT_NEAR(j["open_ratio"][i].get<double>(), -k / (3 * k + 16), 1e-12);
    EXPECT_NEAR(j["locked_beta_ratio"][i].get<double>(), -(k + 2) / (k + 6), 1e-12);
    EXPECT_NEAR(j["locked_delta_ratio"][i].get<double>(), 2 / (k + 6), 1e-12);
  }
  // DESIGN.md 3.1: gear 9 gives k ~ 5, gear 6 k ~ 23 (5.2 kg m^2, N_IW 3.42, J_w 50).
  EXPECT_NEAR(j["markers"]["split_mu (gear 9)"].get<double>(), 5.2 * 2.08 * 2.08 * 3.42 * 3.42 / 50,
              1e-9);
  EXPECT_NEAR(j["markers"]["gravel (gear 6)"].get<double>(), 5.2 * 4.35 * 4.35 * 3.42 * 3.42 / 50,
              1e-9);
}
