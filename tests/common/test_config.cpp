#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "difflock/common/config.hpp"

using difflock::ConfigDocument;
using difflock::ConfigTable;
using difflock::InputError;
using difflock::NumberRule;

namespace {
ConfigDocument doc(const char* text) {
  return difflock::parse_config_string(text, "test.toml");
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(Config, ReadsTypedValuesAndDefaults) {
  const auto d =
      doc("[truck]\nmass_kg = 26000\nradius_m = 0.5\nname = \"6x4\"\nflag = true\n"
          "gears = [14.94, 11.73]\n");
  ConfigTable root(d);
  ConfigTable truck = root.table("truck");
  EXPECT_EQ(truck.number("mass_kg", 0.0, NumberRule::positive()), 26000.0);
  EXPECT_EQ(truck.number("radius_m", 0.0), 0.5);
  EXPECT_EQ(truck.number("absent", 7.0), 7.0);
  EXPECT_EQ(truck.string("name", ""), "6x4");
  EXPECT_TRUE(truck.boolean("flag", false));
  EXPECT_EQ(truck.numbers("gears", {}, 2), (std::vector<double>{14.94, 11.73}));
  EXPECT_NO_THROW(truck.finish());
  EXPECT_NO_THROW(root.finish());
}

TEST(Config, OutOfRangeNamesFileLineAndKey) {
  const auto d = doc("[truck]\n\nmass_kg = -5\n");
  ConfigTable truck = ConfigTable(d).table("truck");
  EXPECT_EQ(message_of([&] { truck.number("mass_kg", 1.0, NumberRule::positive()); }),
            "test.toml:3: key 'truck.mass_kg': expected a number > 0, got -5");
}

TEST(Config, NanAndWrongTypeAreRejected) {
  const auto d = doc("a = nan\nb = \"x\"\nc = [1, \"two\"]\n");
  ConfigTable root(d);
  EXPECT_NE(message_of([&] { root.number("a", 0.0); }).find("got nan"), std::string::npos);
  EXPECT_NE(message_of([&] { root.number("b", 0.0); }).find("got a string"), std::string::npos);
  EXPECT_NE(message_of([&] { root.numbers("c", {}); }).find("element 1"), std::string::npos);
}

TEST(Config, UnknownKeySuggestsClosestKnownKey) {
  const auto d = doc("[smc]\nk1 = 5\nphii = 0.3\n");
  ConfigTable smc = ConfigTable(d).table("smc");
  smc.number("k1", 1.0);
  smc.number("phi", 0.25);
  EXPECT_EQ(message_of([&] { smc.finish(); }),
            "test.toml:3: key 'smc.phii': unknown key (did you mean 'phi'?)");
}

TEST(Config, ChoicesAreEnforcedWithHint) {
  const auto d = doc("mode = \"fre\"\n");
  ConfigTable root(d);
  EXPECT_EQ(message_of([&] {
              root.string("mode", "free", {"zero", "driver-hold", "free"});
            }),
            "test.toml:1: key 'mode': expected one of zero|driver-hold|free, got 'fre' "
            "(did you mean 'free'?)");
}

TEST(Config, OverridesCreateTablesAndReportAsSet) {
  auto d = doc("[smc]\nk1 = 5\n");
  difflock::apply_override(d, "smc.k1=20");
  difflock::apply_override(d, "engine.mode=limit-only");
  difflock::apply_override(d, "sim.h_s=-1");
  ConfigTable root(d);
  EXPECT_EQ(root.table("smc").number("k1", 0.0), 20.0);
  EXPECT_EQ(root.table("engine").string("mode", ""), "limit-only");
  EXPECT_EQ(message_of([&] { root.table("sim").number("h_s", 1e-3, NumberRule::positive()); }),
            "--set:1: key 'sim.h_s': expected a number > 0, got -1");
  EXPECT_NE(message_of([&] { difflock::apply_override(d, "novalue"); }).find("KEY=VALUE"),
            std::string::npos);
  EXPECT_NE(message_of([&] { difflock::apply_override(d, "smc=3"); }).find("is a table"),
            std::string::npos);
}

TEST(Config, SyntaxErrorReportsLine) {
  EXPECT_NE(message_of([] { doc("a = 1\nb = = 2\n"); }).find("test.toml:2:"), std::string::npos);
}

TEST(Config, DoublesRoundTripThroughText) {
  toml::table t;
  const double x = 0.1 + 0.2;
  const double y = 1.0 / 3.0 * 1e-7;
  t.insert("x", x);
  t.insert("y", y);
  const auto back = difflock::parse_config_string(difflock::to_toml_string(t), "rt");
  EXPECT_EQ(ConfigTable(back).number("x", 0.0), x);
  EXPECT_EQ(ConfigTable(back).number("y", 0.0), y);
}

TEST(Config, StringArraysWithChoices) {
  const auto d = doc("a = [\"ia\", \"iw_front\"]\nb = [\"ia\", 3]\nc = [\"iw_fron\"]\n");
  ConfigTable root(d);
  const std::vector<std::string> choices{"ia", "iw_front", "iw_rear"};
  EXPECT_EQ(root.strings("a", {}, choices), (std::vector<std::string>{"ia", "iw_front"}));
  EXPECT_EQ(root.strings("absent", {"x"}), (std::vector<std::string>{"x"}));
  EXPECT_NE(
      message_of([&] { root.strings("b", {}, choices); }).find("test.toml:2: key 'b': element 1"),
      std::string::npos);
  EXPECT_NE(message_of([&] { root.strings("c", {}, choices); }).find("did you mean 'iw_front'"),
            std::string::npos);
}

TEST(Config, OverrideOfAnExistingKeyReportsTheSet) {
  auto d = doc("[road]\nleft = \"ice\"\n");
  difflock::apply_override(d, "road.left=slush");
  ConfigTable road = ConfigTable(d).table("road");
  EXPECT_EQ(message_of([&] {
              road.string("left", "", {"ice", "wet"});
            }),
            "--set:1: key 'road.left': expected one of ice|wet, got 'slush'");
}
