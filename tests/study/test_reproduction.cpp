// The reproduction profile of issue 14: its resolved configs carry the thesis's values,
// each departure differs from it by its option only, and the bandwidth rule's closed forms
// match the loops they describe.
#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "difflock/linalg/care.hpp"
#include "difflock/study/bandwidth.hpp"
#include "difflock/study/grid.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/study.hpp"

namespace ds = difflock::study;
namespace fs = std::filesystem;

namespace {

const ds::StudyPart& part(const ds::StudyPlan& plan, const std::string& dir) {
  for (const auto& p : plan.parts)
    if (p.dir == dir) return p;
  throw std::runtime_error("no part " + dir);
}

toml::table resolved(const ds::RunSpec& spec) {
  return toml::parse(ds::resolved_config_toml(spec));
}

double num(const toml::table& t, const char* table, const char* key) {
  return t[table][key].value<double>().value();
}

// Every run of a reproduction part resolves to the thesis's options.
void expect_thesis_options(const toml::table& t, const std::string& label) {
  EXPECT_EQ(t["lqr"]["feedforward"].value<std::string>(), "pinv_saturate") << label;
  EXPECT_EQ(t["lqr"]["integral_clamp"].value<bool>(), false) << label;
  EXPECT_EQ(t["engine"]["limit_reference"].value<std::string>(), "held") << label;
  EXPECT_EQ(num(t, "smc", "phi_radps"), 0.25) << label;  // Table 4.3
  // Driver supervision (issue 16 item 3) off: the thesis forces every lock.
  EXPECT_EQ(num(t, "supervisor", "spin_gone_time_s"), 0.0) << label;
  EXPECT_EQ(num(t, "supervisor", "driver_speed_bound_mps"), 0.0) << label;
  EXPECT_EQ(t["supervisor"]["window_entry_faults"].value<bool>(), false) << label;
  // The thesis's random-walk tire forces (issue 16 item 2's force model off).
  EXPECT_EQ(t["estimator"]["force_model"].value<std::string>(), "random_walk") << label;
  EXPECT_EQ(num(t, "smc", "q1"), 1.0) << label;
  EXPECT_EQ(num(t, "smc", "q2"), 1e3) << label;
  EXPECT_EQ(num(t, "smc", "q3"), 1.0) << label;
  for (std::size_t i = 0; i < 5; ++i) {  // R = I (Table 4.2 (c), §4.4.3)
    EXPECT_EQ(t["lqr"]["r"][i].value<double>(), 1.0) << label;
    EXPECT_EQ(t["mpc"]["r"][i].value<double>(), 1.0) << label;
  }
}

}  // namespace

TEST(Reproduction, PrintedGridsAreTables42And43) {
  const std::set<double> q{1e4, 1e5, 1e6, 1e7, 1e8};        // 5 log-spaced over 1e4..1e8
  const std::set<double> k{5.0, 16.25, 27.5, 38.75, 50.0};  // 5 linear over 5..50
  const auto plan = ds::make_study_plan("/tmp/difflock_repro_unused");
  for (const char* road : {"split_mu", "gravel"}) {
    for (const char* c : {"lqr", "mpc", "smc"}) {
      const auto& p = part(plan, std::string("reproduction/printed/sweeps/") + road + "/" + c);
      ASSERT_EQ(p.count, 125U);
      std::map<std::string, std::set<double>> seen;
      // Resolving runs the design (CARE, QP set-up): the corners and the centre of the grid
      // cover every axis value's extremes; the values of every run are checked below.
      for (std::size_t i : {std::size_t{0}, std::size_t{62}, std::size_t{124}}) {
        const auto& spec = plan.specs[p.first + i];
        const toml::table t = resolved(spec);
        expect_thesis_options(t, spec.label);
        if (std::string(c) == "lqr") {
          EXPECT_EQ(num(t, "lqr", "q4"), 1e4);
          EXPECT_EQ(num(t, "lqr", "q5"), 1e7);
          EXPECT_EQ(num(t, "lqr", "q6"), 1e4);
        }
      }
      for (std::size_t i = 0; i < p.count; ++i) {
        for (const auto& o : plan.specs[p.first + i].overrides)
          if (o.key.find(".q") != std::string::npos || o.key.find(".k") != std::string::npos)
            seen[o.key].insert(std::stod(o.value));
      }
      for (const char* a : {"1", "2", "3"}) {
        const std::string key = std::string(c) + (std::string(c) == "smc" ? ".k" : ".q") + a;
        EXPECT_EQ(seen[key], std::string(c) == "smc" ? k : q) << key;
      }
    }
  }
}

TEST(Reproduction, EngineModesAndBandwidthRunsCarryTheThesisOptions) {
  const auto plan = ds::make_study_plan("/tmp/difflock_repro_unused");
  for (const char* grid : {"printed", "bandwidth"}) {
    for (const char* mode : {"zero", "driver_hold", "free", "limit_only"}) {
      const auto& p =
          part(plan, std::string("reproduction/") + grid + "/engine_modes/gravel/" + mode);
      const toml::table t = resolved(plan.specs[p.first]);
      expect_thesis_options(t, plan.specs[p.first].label);
      EXPECT_EQ(t["engine"]["mode"].value<std::string>(), mode);
    }
    for (const char* c : {"lqr", "mpc", "smc"}) {
      const auto& p = part(plan, std::string("reproduction/") + grid + "/sweeps/split_mu/" + c);
      expect_thesis_options(resolved(plan.specs[p.first + 124]), plan.specs[p.first].label);
    }
  }
}

TEST(Reproduction, EachDepartureDiffersFromTheReproductionByItsOptionOnly) {
  const ds::StudyDefinition def;
  const auto plan = ds::make_study_plan("/tmp/difflock_repro_unused", def);
  for (const auto& d : def.departures) {
    for (const auto& road : def.roads) {
      std::vector<std::pair<std::string, std::string>> pairs;  // (with, without)
      for (const auto& c : d.controllers)
        pairs.push_back({"departures/" + d.name + "/" + road.name + "/" + c,
                         "reproduction/printed/sweeps/" + road.name + "/" + c});
      if (d.controllers.empty()) {
        pairs.push_back({"departures/" + d.name + "/" + road.name + "/" + d.engine_mode,
                         "reproduction/printed/engine_modes/" + road.name + "/" + d.engine_mode});
      }
      for (const auto& [with, without] : pairs) {
        const auto& pw = part(plan, with);
        const auto& po = part(plan, without);
        ASSERT_EQ(pw.count, po.count) << with;
        for (std::size_t i = 0; i < pw.count; ++i) {
          const auto& a = plan.specs[pw.first + i];
          const auto& b = plan.specs[po.first + i];
          EXPECT_EQ(a.scenario, b.scenario);
          EXPECT_EQ(a.controller, b.controller);
          std::map<std::string, std::string> ma, mb;
          for (const auto& o : a.overrides)
            ma[o.key] = o.value;
          for (const auto& o : b.overrides)
            mb[o.key] = o.value;
          std::set<std::string> differ;
          for (const auto& [key, v] : ma)
            if (!mb.count(key) || mb[key] != v) differ.insert(key);
          for (const auto& [key, v] : mb)
            if (!ma.count(key)) differ.insert(key);
          if (d.grid == ds::GridKind::rescaled) {
            // The grid departure changes the grid's weights and nothing else.
            for (const auto& key : differ)
              EXPECT_NE(key.find(a.controller + ".q"), std::string::npos) << with << " " << key;
          } else {
            EXPECT_EQ(differ, std::set<std::string>{d.option}) << with << " run " << i;
          }
        }
      }
    }
  }
  // The departures switch on what the library does by default (the extension values).
  const auto& ff = part(plan, "departures/lqr_allocated_feedforward/gravel/lqr");
  EXPECT_EQ(resolved(plan.specs[ff.first])["lqr"]["feedforward"].value<std::string>(), "allocated");
  const auto& phi = part(plan, "departures/smc_boundary_layer/gravel/smc");
  EXPECT_EQ(num(resolved(plan.specs[phi.first]), "smc", "phi_radps"), 2.5);
}

TEST(Bandwidth, ClosedFormsMatchTheLoopsTheyDescribe) {
  const ds::NominalLoop n = ds::builtin_nominal_loop();
  // Built-in truck: the IA difference row of B̃ is 1/J_w per N m (J_w = 50 kg m²).
  EXPECT_NEAR(n.b_per_Nm_s2, 1.0 / 50.0, 1e-12);
  for (double q : {1e2, 1e4, 1e6}) {
    for (double r : {1.0, 3.0}) {
      // LQR: the CARE of ė = b u with cost q e² + r u² (linalg::lqr, LAPACK) gives the pole.
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(1, 1), B(1, 1), Q(1, 1), R(1, 1);
      B(0, 0) = n.b_per_Nm_s2;
      Q(0, 0) = q;
      R(0, 0) = r;
      const Eigen::MatrixXd K = difflock::linalg::lqr(A, B, Q, R);
      EXPECT_NEAR(ds::lqr_bandwidth_radps(q, r, n), n.b_per_Nm_s2 * K(0, 0),
                  1e-9 * n.b_per_Nm_s2 * K(0, 0));
      // One-step MPC: minimize q e1² + r u² with e1 = e + Ts b u by a dense scan of u;
      // the contraction e1/e gives ω = −ln(e1/e)/Ts.
      const double e = 1.0;
      double best_u = 0.0, best = std::numeric_limits<double>::infinity();
      const double u_star =
          -q * n.Ts_s * n.b_per_Nm_s2 / (r + q * std::pow(n.Ts_s * n.b_per_Nm_s2, 2));
      for (int i = -20000; i <= 20000; ++i) {
        const double u = u_star * (1.0 + 1e-4 * i);
        const double e1 = e + n.Ts_s * n.b_per_Nm_s2 * u;
        const double cost = q * e1 * e1 + r * u * u;
        if (cost < best) best = cost, best_u = u;
      }
      const double e1 = e + n.Ts_s * n.b_per_Nm_s2 * best_u;
      EXPECT_NEAR(ds::mpc_bandwidth_radps(q, r, n), -std::log(e1) / n.Ts_s,
                  1e-3 * ds::mpc_bandwidth_radps(q, r, n));
    }
  }
  EXPECT_DOUBLE_EQ(ds::smc_bandwidth_radps(27.5, 2.5), 11.0);
}

TEST(Bandwidth, RuleGridsShareOneSpanAndKeepTheThesisRatios) {
  const ds::NominalLoop n = ds::builtin_nominal_loop();
  const ds::BandwidthSpan rule = ds::rule_span(n);
  EXPECT_NEAR(rule.hi_radps * n.delay_s, 1.0, 1e-12);
  EXPECT_NEAR(rule.hi_radps / rule.lo_radps, 10.0, 1e-12);
  for (const char* c : {"lqr", "mpc", "smc"}) {
    const ds::Grid g = ds::bandwidth_grid(c, n);
    EXPECT_EQ(g.size(), 125U);
    const ds::BandwidthSpan s = ds::grid_bandwidth_span(g, c, n);
    EXPECT_NEAR(s.lo_radps, rule.lo_radps, 1e-9 * rule.lo_radps) << c;
    EXPECT_NEAR(s.hi_radps, rule.hi_radps, 1e-9 * rule.hi_radps) << c;
    ASSERT_EQ(g.axes.size(), 3U);
    EXPECT_EQ(g.axes[0].values, g.axes[1].values);  // one range for all three weights
    EXPECT_EQ(g.axes[1].values, g.axes[2].values);
  }
  const ds::Grid lqr = ds::bandwidth_grid("lqr", n);
  std::map<std::string, double> f(lqr.fixed.begin(), lqr.fixed.end());
  const double centre = lqr.axes[1].values[2];     // log grid: the middle value is the centre
  EXPECT_NEAR(f["lqr.q4"] / centre, 1e-2, 1e-12);  // Table 4.2: 1e4 / 1e6
  EXPECT_NEAR(f["lqr.q5"] / centre, 10.0, 1e-12);  // 1e7 / 1e6
  EXPECT_NEAR(f["lqr.q6"] / centre, 1e-2, 1e-12);
  const ds::Grid smc = ds::bandwidth_grid("smc", n);
  std::map<std::string, double> fs_(smc.fixed.begin(), smc.fixed.end());
  EXPECT_EQ(fs_["smc.phi_radps"], 0.25);
  // The printed grids' spans are what the closed forms give for Tables 4.2/4.3.
  const ds::BandwidthSpan printed_smc =
      ds::grid_bandwidth_span(ds::builtin_grid("printed_smc"), "smc", n);
  EXPECT_DOUBLE_EQ(printed_smc.lo_radps, 5.0 / 0.25);
  EXPECT_DOUBLE_EQ(printed_smc.hi_radps, 50.0 / 0.25);
  const ds::BandwidthSpan printed_lqr =
      ds::grid_bandwidth_span(ds::builtin_grid("printed_lqr"), "lqr", n);
  EXPECT_NEAR(printed_lqr.lo_radps, n.b_per_Nm_s2 * 1e2, 1e-9);
  EXPECT_NEAR(printed_lqr.hi_radps, n.b_per_Nm_s2 * 1e4, 1e-9);
}
