#include <gtest/gtest.h>

#include <cmath>
#include <functional>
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

namespace {
std::string dotted(std::size_t components) {
  std::string k = "a";
  for (std::size_t i = 1; i < components; ++i)
    k += ".a";
  return k;
}
std::string prescan_message(const std::string& text) {
  return message_of([&] { difflock::prescan_toml(text, "p.toml"); });
}
}  // namespace

// The pre-parse limits (issue 12): exactly at the limit is accepted, one beyond is not.
TEST(ConfigPrescan, KeyComponentsNestingAndTokenLengthAtTheirLimits) {
  EXPECT_EQ(prescan_message(dotted(difflock::kMaxKeyComponents) + " = 1\n"), "(no error)");
  EXPECT_EQ(prescan_message(dotted(difflock::kMaxKeyComponents + 1) + " = 1\n"),
            "p.toml:1: dotted key of more than 16 components");
  const int n = difflock::kMaxNesting;
  EXPECT_EQ(prescan_message("x = " + std::string(n, '[') + std::string(n, ']') + "\n"),
            "(no error)");
  EXPECT_EQ(prescan_message("x = " + std::string(n + 1, '[') + std::string(n + 1, ']') + "\n"),
            "p.toml:1: nested deeper than 16 arrays or tables");
  EXPECT_EQ(prescan_message(std::string(difflock::kMaxTokenLength, 'k') + " = 1\n"), "(no error)");
  EXPECT_EQ(prescan_message(std::string(difflock::kMaxTokenLength + 1, 'k') + " = 1\n"),
            "p.toml:1: key or value longer than 256 characters");
  EXPECT_EQ(prescan_message(std::string(difflock::kMaxConfigBytes + 1, ' ')),
            "p.toml: file is 1048577 bytes; a configuration is at most 1048576 bytes (1 MiB)");
}

// What is not a key does not count: dots and brackets in strings and comments, the decimal
// points of a long array of floats, dates; lines are counted through multi-line strings.
TEST(ConfigPrescan, StringsCommentsAndNumbersAreNotKeys) {
  std::string floats = "x = [";
  for (int i = 0; i < 200; ++i)
    floats += "1.5, ";
  floats += "2.5]\n";
  const std::string ok = "name = \"" + dotted(100) + std::string(40, '[') + "\"\n" + "lit = '" +
                         dotted(100) + "'\n" + "# " + dotted(100) + std::string(40, '{') + "\n" +
                         floats + "t = 1979-05-27T07:32:00.999\n" + "m = \"\"\"\n" + dotted(50) +
                         "\n\"\"\"\n" + "e = \"a\\\"[[[[[[[[[[[[[[[[[[[[\"\n";
  EXPECT_EQ(prescan_message(ok), "(no error)");
  EXPECT_NO_THROW(difflock::parse_config_string(ok, "p.toml"));
  EXPECT_EQ(prescan_message("m = '''\n\n\n'''\n" + dotted(20) + " = 1\n"),
            "p.toml:5: dotted key of more than 16 components");
  // Quotes right before a multi-line delimiter, a line-ending backslash and an unterminated
  // string do not end the scan early.
  EXPECT_EQ(prescan_message("m = \"\"\"a\"\"\"\"\"\n" + dotted(20) + " = 1\n"),
            "p.toml:2: dotted key of more than 16 components");
  EXPECT_EQ(prescan_message("m = \"\"\"a\\\nb\"\"\"\n" + dotted(20) + " = 1\n"),
            "p.toml:3: dotted key of more than 16 components");
  EXPECT_EQ(prescan_message("m = \"open\n" + dotted(20) + " = 1\n"),
            "p.toml:2: dotted key of more than 16 components");
  EXPECT_NO_THROW(difflock::parse_config_string("m = \"\"\"a\"\"\"\"\"\n", "p.toml"));
}

TEST(ConfigPrescan, OverridesAreCheckedToo) {
  ConfigDocument d = doc("[sim]\nh_s = 0.001\n");
  EXPECT_EQ(message_of([&] { difflock::apply_override(d, "sim.x=" + std::string(40, '[')); }),
            "--set: key 'sim.x': value: nested deeper than 16 arrays or tables");
  EXPECT_NE(message_of([&] {
              difflock::apply_override(d, dotted(20) + "=1");
            }).find("dotted key of more than 16 components"),
            std::string::npos);
  EXPECT_EQ(message_of([&] { difflock::apply_override(d, "sim.a b=1"); }),
            "--set: key 'sim.a b': expected a dotted key of letters, digits, '_' and '-', got "
            "'sim.a b'");
  // A table the override creates is located at --set, like the value.
  difflock::apply_override(d, "nosuch.key=1");
  ConfigTable root(d);
  (void)root.table("sim");
  EXPECT_EQ(message_of([&] { root.finish(); }),
            "--set:1: key 'nosuch': unknown key (known keys here: sim)");
}

TEST(ConfigRanges, MessagesGiveTheRangeAndItsReasonInPlainNumbers) {
  const auto d = doc("[road]\nmu = 5\nx = 1e-7\n");
  ConfigTable road = ConfigTable(d).table("road");
  EXPECT_EQ(message_of([&] { road.number("mu", 0.5, NumberRule::closed(0.0, 2.0, "rubber")); }),
            "test.toml:2: key 'road.mu': expected a number in [0, 2] (rubber), got 5");
  EXPECT_EQ(message_of([&] { road.number("x", 1.0, NumberRule::above(0.3, 100000.0)); }),
            "test.toml:3: key 'road.x': expected a number in (0.3, 100000], got 1e-07");
}

// Messages are one line whatever a quoted key holds.
TEST(ConfigRanges, ControlCharactersInKeysAreEscaped) {
  const auto d = doc("[t]\n\"a\\nb\\u001b\" = 1\n");
  ConfigTable t = ConfigTable(d).table("t");
  EXPECT_EQ(message_of([&] { t.finish(); }), "test.toml:2: key 't.a\\x0ab\\x1b': unknown key");
}
