// `difflock analyze` end to end: exit statuses, JSON schemas of DESIGN.md section 6, and
// the numbers against the library (and, for coupling, the closed forms).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "difflock/test/cli_runner.hpp"

namespace {

using CliRun = difflock::test::CliOutcome;

const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    // One directory per process: CTest runs the tests of this file in parallel processes,
    // which would otherwise overwrite each other's stderr.txt.
    auto d = std::filesystem::path(DIFFLOCK_BINARY_DIR) / "test_scratch" /
             ("analyze_cli-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

CliRun run(const std::string& args) {
  return difflock::test::run_difflock(scratch(), args);
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

int count_lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

}  // namespace

TEST(AnalyzeCli, ModelJsonSchemaAndValues) {
  const CliRun r = run("analyze model --format json --locks ia --set model.J_w=40");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"J_e", "J_w", "N_IA", "N_IW", "r"})
    EXPECT_TRUE(j["params"].contains(key));
  EXPECT_DOUBLE_EQ(j["params"]["J_w"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["params"]["N_IW"].get<double>(), 3.42);
  EXPECT_NEAR(j["params"]["J_e"].get<double>(), 5.2 * 2.08 * 2.08, 1e-12);
  ASSERT_EQ(j["B"].size(), 4u);
  EXPECT_EQ(j["B"][0].size(), 5u);
  EXPECT_EQ(j["G"].size(), 4u);
  EXPECT_EQ(j["T"].size(), 3u);
  EXPECT_EQ(j["B_tilde"].size(), 3u);
  EXPECT_EQ(j["G_tilde"][0].size(), 4u);
  EXPECT_EQ(j["state_names"], (nlohmann::json{"avg", "iw_front", "iw_rear"}));
  // delta of (2.12e) = -1/(J_e^eqv + 4 J_w).
  const double je = 5.2 * 2.08 * 2.08 * 3.42 * 3.42;
  EXPECT_NEAR(j["B"][0][3].get<double>(), -1.0 / (je + 160.0), 1e-15);
}

TEST(AnalyzeCli, ModelTableHasUnitsAndOtherLayouts) {
  const CliRun r = run("analyze model");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("kg m^2"), std::string::npos);
  EXPECT_NE(r.out.find("k = J_e^eqv/J_w = 5.26"), std::string::npos) << r.out;
  for (const char* layout : {"4x2", "6x6", "8x8"}) {
    const CliRun l = run(std::string("analyze model --format json --locks all --layout ") + layout);
    ASSERT_EQ(l.status, 0) << layout << l.err;
    EXPECT_EQ(nlohmann::json::parse(l.out)["T"].size(), 1u) << layout;
  }
}

TEST(AnalyzeCli, LayoutFile) {
  const auto file = scratch() / "layout.toml";
  write(file,
        "[driveline]\nroot = \"iw\"\n[driveline.differentials.iw]\nratio = 4.1\n"
        "out_a = \"wheel1\"\nout_b = \"wheel2\"\n");
  const CliRun r = run("analyze model --format json --layout " + file.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(r.out)["ratios"]["iw"].get<double>(), 4.1);
}

TEST(AnalyzeCli, BadInputExitsWithStatus2AndOneMessage) {
  const auto bad_ratio = scratch() / "bad_ratio.toml";
  write(bad_ratio,
        "[driveline]\nroot = \"iw\"\n[driveline.differentials.iw]\nratio = -2\n"
        "out_a = \"wheel1\"\nout_b = \"wheel2\"\n");
  const auto bad_inertia = scratch() / "bad_inertia.toml";
  write(bad_inertia,
        "[driveline]\nroot = \"iw\"\n[driveline.differentials.iw]\nratio = 2\n"
        "input_inertia_kgm2 = 0\nout_a = \"wheel1\"\nout_b = \"wheel2\"\n");
  const auto bad_layout = scratch() / "bad_layout.toml";
  write(bad_layout, "[driveline]\nlayout = \"10x10\"\n");
  struct Bad {
    std::string args, expect;
  };
  const std::vector<Bad> cases{
      {"analyze model --layout 6x5", "unknown driveline layout '6x5'"},
      {"analyze model --layout " + bad_layout.string(), "bad_layout.toml:2"},
      {"analyze model --layout " + bad_ratio.string(), "bad_ratio.toml:4"},
      {"analyze model --layout " + bad_inertia.string(), "input_inertia_kgm2"},
      {"analyze model --locks ia,iw_middle", "no differential 'iw_middle'"},
      {"analyze model --layout 4x2 --locks ia", "no differential 'ia'"},
      {"analyze model --set model.J_w=0", "model.J_w"},
      {"analyze model --set model.J_e=-5", "model.J_e"},
      {"analyze model --set model.Jw=5", "did you mean"},
      {"analyze model --format xml", "--format"},
      {"analyze coupling --points 1", "--points"},
      {"analyze observability --bogus", "bogus"},
  };
  for (const auto& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << c.args << "\n" << r.err;  // parse errors too
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

TEST(AnalyzeCli, ObservabilityJson) {
  const CliRun r = run("analyze observability --format json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rank_open"].get<int>(), 8);
  EXPECT_EQ(j["rank_ia_locked"].get<int>(), 7);
  const std::vector<double> expect{0, 0, 0, 0, 0.5, 0.5, -0.5, -0.5};  // (3.17)
  const auto v = j["null_vector"].get<std::vector<double>>();
  ASSERT_EQ(v.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_NEAR(v[i], expect[i], 1e-12);
}

TEST(AnalyzeCli, CouplingCsvAndJsonFiles) {
  const auto csv = scratch() / "coupling.csv";
  std::filesystem::remove(csv);
  CliRun r = run("analyze coupling --points 11 --out " + csv.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string text = difflock::test::read_file(csv);
  EXPECT_EQ(text.rfind("k,open_ratio,locked_beta_ratio,locked_delta_ratio\n", 0), 0u);
  EXPECT_EQ(count_lines(text), 12);

  r = run("analyze coupling --format json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto k = j["k"].get<std::vector<double>>();
  ASSERT_EQ(k.size(), 61u);
  EXPECT_NEAR(k.front(), 1e-2, 1e-15);
  EXPECT_NEAR(k.back(), 1e3, 1e-9);
  for (std::size_t i = 0; i < k.size(); ++i) {
    EXPECT_NEAR(j["open_ratio"][i].get<double>(), -k[i] / (3 * k[i] + 16), 1e-12);
    EXPECT_NEAR(j["locked_beta_ratio"][i].get<double>(), -(k[i] + 2) / (k[i] + 6), 1e-12);
    EXPECT_NEAR(j["locked_delta_ratio"][i].get<double>(), 2 / (k[i] + 6), 1e-12);
  }
}

TEST(AnalyzeCli, HelpMentionsEverySubcommand) {
  const CliRun r = run("analyze --help");
  EXPECT_EQ(r.status, 0);
  for (const char* s : {"model", "coupling", "observability"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  }
}
