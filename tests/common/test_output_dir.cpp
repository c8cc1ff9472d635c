#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "difflock/common/error.hpp"
#include "difflock/common/output_dir.hpp"

namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("difflock-test-" + name);
  fs::remove_all(p);
  return p;
}
const difflock::OutputRequest kRequest{"test", "0", false};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(StagedOutputDir, CommitMovesCompleteDirectoryIntoPlace) {
  const fs::path target = fresh_dir("commit") / "out";
  {
    difflock::StagedOutputDir dir(target, kRequest);
    std::ofstream(dir.file("a.txt")) << "hello";
    EXPECT_FALSE(fs::exists(target));
    dir.commit();
  }
  EXPECT_EQ(slurp(target / "a.txt"), "hello");
  EXPECT_EQ(std::distance(fs::directory_iterator(target.parent_path()), fs::directory_iterator{}),
            1);
}

TEST(StagedOutputDir, AbandonedRunLeavesPreviousOutputUntouched) {
  const fs::path target = fresh_dir("abandon") / "out";
  {
    difflock::StagedOutputDir dir(target, kRequest);
    std::ofstream(dir.file("a.txt")) << "first";
    dir.commit();
  }
  {
    difflock::StagedOutputDir dir(target, kRequest);
    std::ofstream(dir.file("a.txt")) << "second, never committed";
  }
  EXPECT_EQ(slurp(target / "a.txt"), "first");
  EXPECT_EQ(std::distance(fs::directory_iterator(target.parent_path()), fs::directory_iterator{}),
            1);
}

TEST(StagedOutputDir, CommitReplacesPreviousOutput) {
  const fs::path target = fresh_dir("replace") / "out";
  for (const char* text : {"one", "two"}) {
    difflock::StagedOutputDir dir(target, kRequest);
    std::ofstream(dir.file("a.txt")) << text;
    dir.commit();
  }
  EXPECT_EQ(slurp(target / "a.txt"), "two");
}

TEST(StagedOutputDir, AbandonedRunRemovesTheParentsItCreated) {
  const fs::path root = fresh_dir("parents");
  fs::create_directories(root);
  { difflock::StagedOutputDir dir(root / "a" / "b" / "out", kRequest); }
  EXPECT_FALSE(fs::exists(root / "a"));
  EXPECT_TRUE(fs::is_empty(root));
}

TEST(StagedOutputDir, OutputCarriesTheMarker) {
  const fs::path target = fresh_dir("marker") / "out";
  {
    difflock::StagedOutputDir dir(target, {"simulate", "1.2.3", false});
    dir.commit();
  }
  EXPECT_TRUE(difflock::is_difflock_output(target));
  EXPECT_EQ(slurp(target / difflock::kOutputMarker),
            "{\n  \"difflock_output\": 1,\n  \"command\": \"simulate\",\n  "
            "\"difflock_version\": \"1.2.3\"\n}\n");
}

TEST(StagedOutputDir, RefusesAForeignDirectoryBeforeStaging) {
  const fs::path parent = fresh_dir("foreign");
  fs::create_directories(parent / "out");
  std::ofstream(parent / "out" / "mine.txt") << "mine";
  EXPECT_THROW(difflock::StagedOutputDir(parent / "out", kRequest), difflock::InputError);
  EXPECT_EQ(slurp(parent / "out" / "mine.txt"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(parent), fs::directory_iterator{}), 1);
}

TEST(StagedOutputDir, CommitChecksTheTargetAgain) {
  // A long run gives the user time to put something at the target: it must survive.
  const fs::path parent = fresh_dir("race");
  {
    difflock::StagedOutputDir dir(parent / "out", kRequest);
    fs::create_directories(parent / "out");
    std::ofstream(parent / "out" / "mine.txt") << "mine";
    EXPECT_THROW(dir.commit(), difflock::InputError);
  }
  EXPECT_EQ(slurp(parent / "out" / "mine.txt"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(parent), fs::directory_iterator{}), 1);
}

TEST(StagedOutputDir, WriteIntoTargetMakesAMissingTargetADifflockDirectory) {
  const fs::path target = fresh_dir("partial") / "out";
  difflock::StagedOutputDir dir(target, kRequest);
  const fs::path written = dir.write_into_target("runs.partial.csv", "run\n");
  EXPECT_EQ(written, target / "runs.partial.csv");
  EXPECT_EQ(slurp(written), "run\n");
  EXPECT_TRUE(difflock::is_difflock_output(target));
}

TEST(CheckOutputFile, RefusesAnExistingFileUnlessForced) {
  const fs::path parent = fresh_dir("file");
  fs::create_directories(parent);
  std::ofstream(parent / "c.csv") << "mine";
  EXPECT_THROW((void)difflock::check_output_file(parent / "c.csv", false), difflock::InputError);
  EXPECT_EQ(difflock::check_output_file(parent / "c.csv", true), parent / "c.csv");
  EXPECT_THROW((void)difflock::check_output_file(parent, true), difflock::InputError);
  EXPECT_EQ(slurp(parent / "c.csv"), "mine");
}

TEST(WriteFileAtomically, WritesWholeContents) {
  const fs::path dir = fresh_dir("atomic");
  fs::create_directories(dir);
  difflock::write_file_atomically(dir / "f.csv", "a,b\n1,2\n");
  EXPECT_EQ(slurp(dir / "f.csv"), "a,b\n1,2\n");
}

TEST(InputError, MessageNamesFileLineAndKey) {
  const difflock::InputError e({"truck.toml", 12, "truck.mass_kg"}, "expected a positive number");
  EXPECT_STREQ(e.what(), "truck.toml:12: key 'truck.mass_kg': expected a positive number");
  EXPECT_EQ(e.where().line, 12);
}
