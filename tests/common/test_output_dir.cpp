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
    difflock::StagedOutputDir dir(target);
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
    difflock::StagedOutputDir dir(target);
    std::ofstream(dir.file("a.txt")) << "first";
    dir.commit();
  }
  {
    difflock::StagedOutputDir dir(target);
    std::ofstream(dir.file("a.txt")) << "second, never committed";
  }
  EXPECT_EQ(slurp(target / "a.txt"), "first");
  EXPECT_EQ(std::distance(fs::directory_iterator(target.parent_path()), fs::directory_iterator{}),
            1);
}

TEST(StagedOutputDir, CommitReplacesPreviousOutput) {
  const fs::path target = fresh_dir("replace") / "out";
  for (const char* text : {"one", "two"}) {
    difflock::StagedOutputDir dir(target);
    std::ofstream(dir.file("a.txt")) << text;
    dir.commit();
  }
  EXPECT_EQ(slurp(target / "a.txt"), "two");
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
