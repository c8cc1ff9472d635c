// Tuning grids: the thesis tables, spacing, product order and file validation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <tuple>

#include "difflock/common/error.hpp"
#include "difflock/study/grid.hpp"

namespace ds = difflock::study;

namespace {

std::string value_of(const ds::Overrides& o, const std::string& key) {
  for (const auto& ov : o) {
    if (ov.key == key) return ov.value;
  }
  return "<missing>";
}

// Parses `text` and returns the InputError it raises (fails the test if none).
difflock::InputError error_of(const std::string& text) {
  try {
    ds::parse_grid(text, "g.toml");
  } catch (const difflock::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return difflock::InputError("none");
}

}  // namespace

TEST(Grid, SpacedValuesExactEndsAndDecades) {
  EXPECT_EQ(ds::spaced_values(1e4, 1e8, 5, ds::Spacing::log),
            (std::vector<double>{1e4, 1e5, 1e6, 1e7, 1e8}));
  EXPECT_EQ(ds::spaced_values(5, 50, 5, ds::Spacing::linear),
            (std::vector<double>{5, 16.25, 27.5, 38.75, 50}));
  const auto v = ds::spaced_values(0.01, 0.1, 10, ds::Spacing::linear);
  EXPECT_EQ(v.front(), 0.01);
  EXPECT_EQ(v.back(), 0.1);
  for (std::size_t i = 1; i < v.size(); ++i)
    EXPECT_NEAR(v[i] - v[i - 1], 0.01, 1e-15);
  const auto l = ds::spaced_values(2, 32, 5, ds::Spacing::log);  // ratio 2 each step
  for (std::size_t i = 1; i < l.size(); ++i)
    EXPECT_NEAR(l[i] / l[i - 1], 2.0, 1e-14);
  EXPECT_EQ(ds::spaced_values(3, 3, 1, ds::Spacing::log), (std::vector<double>{3}));
  EXPECT_THROW(ds::spaced_values(0, 1, 3, ds::Spacing::log), std::invalid_argument);
  EXPECT_THROW(ds::spaced_values(2, 1, 3, ds::Spacing::linear), std::invalid_argument);
  EXPECT_THROW(ds::spaced_values(1, 2, 0, ds::Spacing::linear), std::invalid_argument);
}

// Regression (found while seeding fuzz_grid): a linear range wider than the double range
// gave inf values (max − min overflowed); log spacing up to DBL_MAX must not round to inf.
TEST(Grid, SpacedValuesFiniteAcrossTheWholeDoubleRange) {
  constexpr double big = std::numeric_limits<double>::max();
  for (const auto& [lo, hi, sp] :
       {std::tuple{-big, big, ds::Spacing::linear},
        std::tuple{-1.7e308, 1.7e308, ds::Spacing::linear},
        std::tuple{1e-300, big, ds::Spacing::log}, std::tuple{5e-324, big, ds::Spacing::log}}) {
    const auto v = ds::spaced_values(lo, hi, 7, sp);
    EXPECT_EQ(v.front(), lo);
    EXPECT_EQ(v.back(), hi);
    for (std::size_t i = 0; i < v.size(); ++i) {
      EXPECT_TRUE(std::isfinite(v[i])) << i;
      if (i > 0) {
        EXPECT_LE(v[i - 1], v[i]) << i;
      }
    }
  }
  EXPECT_EQ(ds::spaced_values(-big, big, 3, ds::Spacing::linear)[1], 0.0);
  const auto g = ds::parse_grid(
      "[[axis]]\nkey = \"lqr.q1\"\nmin = -1.7e308\nmax = 1.7e308\nn = 3\nspacing = \"linear\"\n",
      "<test>");
  for (double x : g.axes.at(0).values)
    EXPECT_TRUE(std::isfinite(x));
}

TEST(Grid, FormatDoubleRoundTrips) {
  for (double v : {1e4, 27.5, 0.1, 1.0 / 3.0, 16.25, 1e-300, -2.5e17}) {
    EXPECT_EQ(std::strtod(ds::format_double(v).c_str(), nullptr), v);
  }
  EXPECT_EQ(ds::format_double(10000), "10000");
  EXPECT_EQ(ds::format_double(0.25), "0.25");
}

TEST(Grid, ThesisLqrIsTable42) {
  const auto g = ds::resolve_grid("thesis", "lqr");
  EXPECT_EQ(g.controller, "lqr");
  ASSERT_EQ(g.axes.size(), 3U);
  EXPECT_EQ(g.size(), 125U);
  const auto tunings = ds::expand_grid(g);
  ASSERT_EQ(tunings.size(), 125U);
  std::set<std::string> distinct;
  for (const auto& t : tunings) {
    EXPECT_EQ(value_of(t, "lqr.q4"), "100");
    EXPECT_EQ(value_of(t, "lqr.q5"), "1e+05");
    EXPECT_EQ(value_of(t, "lqr.q6"), "100");
    std::string id;
    for (const char* k : {"lqr.q1", "lqr.q2", "lqr.q3"}) {
      const double v = std::strtod(value_of(t, k).c_str(), nullptr);
      const double e = std::log10(v);
      EXPECT_EQ(e, std::round(e)) << k << "=" << v;  // a decade 1e2..1e6 (rescaled grid)
      EXPECT_GE(v, 1e2);
      EXPECT_LE(v, 1e6);
      id += value_of(t, k) + ",";
    }
    distinct.insert(id);
  }
  EXPECT_EQ(distinct.size(), 125U);
  // Product order: first axis slowest, last fastest.
  EXPECT_EQ(value_of(tunings[0], "lqr.q1"), "100");
  EXPECT_EQ(value_of(tunings[1], "lqr.q3"), "1000");
  EXPECT_EQ(value_of(tunings[1], "lqr.q1"), "100");
  EXPECT_EQ(value_of(tunings[25], "lqr.q1"), "1000");
  EXPECT_EQ(value_of(tunings[124], "lqr.q2"), "1e+06");
}

TEST(Grid, ThesisMpcAndSmc) {
  const auto mpc = ds::expand_grid(ds::resolve_grid("thesis", "mpc"));
  ASSERT_EQ(mpc.size(), 125U);
  EXPECT_EQ(mpc[62].size(), 3U);  // no fixed entries beyond the controller defaults
  EXPECT_EQ(value_of(mpc[62], "mpc.q2"), "1e+09");  // the centre of the grid
  const auto smc = ds::expand_grid(ds::resolve_grid("thesis", "smc"));
  ASSERT_EQ(smc.size(), 125U);
  EXPECT_EQ(value_of(smc[0], "smc.q1"), "1");
  EXPECT_EQ(value_of(smc[0], "smc.q2"), "1000");
  EXPECT_EQ(value_of(smc[0], "smc.q3"), "1");
  EXPECT_EQ(value_of(smc[0], "smc.phi_radps"), "2.5");
  std::set<std::string> k2;
  for (const auto& t : smc)
    k2.insert(value_of(t, "smc.k2"));
  EXPECT_EQ(k2, (std::set<std::string>{"5", "16.25", "27.5", "38.75", "50"}));
}

TEST(Grid, ControllerMismatchAndUnknownBuiltin) {
  EXPECT_THROW(ds::resolve_grid("thesis_lqr", "smc"), difflock::InputError);
  EXPECT_THROW(ds::resolve_grid("thesis", "pid"), difflock::InputError);
  EXPECT_THROW(ds::resolve_grid("/nonexistent/grid.toml", "smc"), difflock::InputError);
}

TEST(Grid, ExplicitValuesAndFileRoundTrip) {
  const auto dir = std::filesystem::temp_directory_path() / "difflock_test_grid";
  std::filesystem::create_directories(dir);
  const auto path = dir / "g.toml";
  {
    std::ofstream out(path);
    out << "[[axis]]\nkey = \"smc.k1\"\nvalues = [1, 2.5]\n"
           "[[axis]]\nkey = \"truck.brake_lag_s\"\nmin = 0.01\nmax = 0.03\nn = 3\nspacing = "
           "\"linear\"\n"
           "[fixed]\nsmc.phi = 0.5\n";
  }
  const auto g = ds::resolve_grid(path.string(), "smc");  // no controller named: any is fine
  EXPECT_TRUE(g.controller.empty());
  const auto t = ds::expand_grid(g);
  ASSERT_EQ(t.size(), 6U);
  EXPECT_EQ(value_of(t[0], "smc.phi"), "0.5");  // dotted key in [fixed] flattened
  EXPECT_EQ(value_of(t[2], "truck.brake_lag_s"), "0.03");
  EXPECT_EQ(value_of(t[3], "smc.k1"), "2.5");
  std::filesystem::remove_all(dir);
}

TEST(Grid, ErrorsNameLineAndKey) {
  {
    const auto e = error_of(
        "controller = \"lqr\"\n[[axis]]\nkey = \"lqr.q1\"\nmin = 1\nmax = 10\nn = 3\nspacing = "
        "\"logarithmic\"\n");
    EXPECT_EQ(e.where().file, "g.toml");
    EXPECT_EQ(e.where().line, 7);
    EXPECT_EQ(e.where().key, "axis[0] (lqr.q1).spacing");
  }
  {
    const auto e =
        error_of("[[axis]]\nkey = \"lqr.q1\"\nmin = 0\nmax = 10\nn = 3\nspacing = \"log\"\n");
    EXPECT_EQ(e.where().line, 3);
    EXPECT_NE(e.problem().find("min > 0"), std::string::npos);
  }
  {
    const auto e = error_of("[[axis]]\nkey = \"lqr.q1\"\nvalue = [1, 2]\n");
    EXPECT_EQ(e.where().key, "axis[0].value");
    EXPECT_NE(e.problem().find("did you mean 'values'"), std::string::npos);
  }
  {
    const auto e = error_of("contoller = \"lqr\"\n");
    EXPECT_EQ(e.where().line, 1);
    EXPECT_NE(e.problem().find("did you mean 'controller'"), std::string::npos);
  }
  EXPECT_EQ(error_of("[[axis]]\nkey = \"lqr.q1\"\nvalues = []\n").where().line, 3);
  EXPECT_EQ(error_of("[[axis]]\nkey = \"lqr.q1\"\nvalues = [1, \"x\"]\n").where().line, 3);
  EXPECT_EQ(error_of("[[axis]]\nkey = \"Q1\"\nvalues = [1]\n").where().line, 2);
  EXPECT_EQ(error_of("[[axis]]\nkey = \"lqr.q1\"\nmin = 1\nmax = 10\nn = 2.5\nspacing = \"log\"\n")
                .where()
                .line,
            5);
  EXPECT_EQ(error_of("[[axis]]\nkey = \"lqr.q1\"\nmin = 10\nmax = 1\nn = 2\nspacing = \"log\"\n")
                .where()
                .line,
            3);
  EXPECT_EQ(
      error_of("[[axis]]\nkey = \"lqr.q1\"\nmin = 1\nn = 2\nspacing = \"log\"\n").where().line, 1);
  EXPECT_EQ(error_of("[[axis]]\nkey = \"lqr.q1\"\nvalues = [1]\nmin = 1\n").where().line, 1);
  EXPECT_EQ(
      error_of("[[axis]]\nkey = \"lqr.q1\"\nvalues = [1]\n[fixed]\n\"lqr.q1\" = 2\n").where().key,
      "lqr.q1");
  EXPECT_EQ(error_of("[fixed]\n\"lqr.q4\" = \"big\"\n").where().line, 2);
  EXPECT_EQ(error_of("controller = \"pid\"\n").where().key, "controller");
  EXPECT_EQ(error_of("[[axis]\n").where().line, 1);  // TOML syntax error
  // Too many tunings is refused rather than run for hours.
  std::string big;
  for (int i = 0; i < 4; ++i) {
    big += "[[axis]]\nkey = \"smc.k" + std::to_string(i) +
           "\"\nmin = 1\nmax = 2\nn = 100\nspacing = \"linear\"\n";
  }
  EXPECT_NE(error_of(big).problem().find("more than"), std::string::npos);
}
