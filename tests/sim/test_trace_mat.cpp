// trace.mat (sim/trace_mat.hpp): the MATLAB name rule, and a written file read back through
// libmatio itself. The round trip of a real run through scipy.io.loadmat, against trace.csv
// and metrics.json, is python/tests/test_trace_mat.py (CTest trace_mat_scipy).

#include "difflock/sim/trace_mat.hpp"

#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "difflock/control/ecu_io.hpp"

namespace difflock::sim {
namespace {

namespace fs = std::filesystem;

bool valid_matlab_name(const std::string& s) {
  static const std::regex re("[A-Za-z][A-Za-z0-9_]{0,62}");
  return std::regex_match(s, re);
}

TEST(MatlabNames, ValidNamesAreKept) {
  const std::vector<std::string> in{"t", "omega_1", "req_T_b1", "lock_dw_iw_front", "T_e"};
  EXPECT_EQ(matlab_names(in), in);
}

TEST(MatlabNames, EachRuleOfTheHeader) {
  const std::string long_name(70, 'a');
  const std::vector<std::string> in{"a.b",   "1st",     "_x",       "",        "end",
                                    "while", "x-y z",   "µ",        long_name, long_name,
                                    "a_b",   "metrics", "metrics_2"};
  const std::vector<std::string> out = matlab_names(in, {"metrics", "trace_columns"});
  ASSERT_EQ(out.size(), in.size());
  EXPECT_EQ(out[0], "a_b");                        // 1: '.' -> '_'
  EXPECT_EQ(out[1], "x1st");                       // 2: not a letter first
  EXPECT_EQ(out[2], "x_x");                        // 2
  EXPECT_EQ(out[3], "x");                          // 2: empty
  EXPECT_EQ(out[4], "xend");                       // 2: keyword
  EXPECT_EQ(out[5], "xwhile");                     // 2: keyword
  EXPECT_EQ(out[6], "x_y_z");                      // 1
  EXPECT_EQ(out[7], "x__");                        // 1 (two UTF-8 bytes), 2
  EXPECT_EQ(out[8], std::string(63, 'a'));         // 3: cut
  EXPECT_EQ(out[9], std::string(61, 'a') + "_2");  // 4: within 63 with the suffix
  EXPECT_EQ(out[10], "a_b_2");                     // 4: "a_b" was taken by "a.b"
  EXPECT_EQ(out[11], "metrics_2");                 // 4: reserved
  EXPECT_EQ(out[12], "metrics_2_2");               // 4: "metrics_2" was taken by the line above
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_TRUE(valid_matlab_name(out[i])) << out[i];
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_NE(out[i], out[j]);
  }
}

struct MatCloser {
  void operator()(mat_t* m) const noexcept { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

std::string char_text(const matvar_t* v) {
  EXPECT_EQ(v->class_type, MAT_C_CHAR);
  return std::string(static_cast<const char*>(v->data), v->dims[1]);
}

class TraceMatFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("difflock_trace_mat_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(TraceMatFile, RoundTripThroughLibmatio) {
  Trace tr;
  tr.add_column("t");
  tr.add_column("lock ia", ColumnKind::flag);  // not a MATLAB name: "lock_ia"
  tr.add_column("phase", ColumnKind::phase);
  tr.reserve_rows(3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double rows[3][3] = {{0.0, 0.0, static_cast<double>(control::Phase::inactive)},
                             {0.1, 2.0, static_cast<double>(control::Phase::sync_ia)},
                             {nan, 1.0, static_cast<double>(control::Phase::done)}};
  for (const auto& r : rows) {
    const auto row = tr.append_row();
    for (std::size_t c = 0; c < 3; ++c)
      row[c] = r[c];
  }
  const nlohmann::json metrics = {
      {"synchronized", true},      {"failure", nullptr},
      {"t_sync_s", 1.25},          {"lock_times_s", {{"ia", 3.5}, {"iw_front", nullptr}}},
      {"abort_reason", "timeout"}, {"list", {1, nullptr, 3}}};
  const fs::path path = dir_ / "trace.mat";
  write_trace_mat(path, tr, metrics);
  // Only the file itself: the temporary went by rename.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);

  std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  ASSERT_TRUE(mat);
  EXPECT_EQ(Mat_GetVersion(mat.get()), MAT_FT_MAT5);

  MatVar t(Mat_VarRead(mat.get(), "t"));
  ASSERT_TRUE(t);
  ASSERT_EQ(t->class_type, MAT_C_DOUBLE);
  ASSERT_EQ(t->dims[0], 3u);
  ASSERT_EQ(t->dims[1], 1u);
  const auto* td = static_cast<const double*>(t->data);
  EXPECT_EQ(td[0], 0.0);
  EXPECT_EQ(td[1], 0.1);  // bit for bit
  EXPECT_TRUE(std::isnan(td[2]));

  MatVar lock(Mat_VarRead(mat.get(), "lock_ia"));
  ASSERT_TRUE(lock);
  const auto* ld = static_cast<const double*>(lock->data);
  EXPECT_EQ(ld[0], 0.0);
  EXPECT_EQ(ld[1], 1.0);  // a flag is 0/1 as in trace.csv
  EXPECT_EQ(ld[2], 1.0);

  MatVar phase(Mat_VarRead(mat.get(), "phase"));
  ASSERT_TRUE(phase);
  ASSERT_EQ(phase->class_type, MAT_C_CELL);
  ASSERT_EQ(phase->dims[0], 3u);
  EXPECT_EQ(char_text(Mat_VarGetCell(phase.get(), 0)), "inactive");
  EXPECT_EQ(char_text(Mat_VarGetCell(phase.get(), 1)), "sync_ia");
  EXPECT_EQ(char_text(Mat_VarGetCell(phase.get(), 2)), "done");

  MatVar cols(Mat_VarRead(mat.get(), "trace_columns"));
  ASSERT_TRUE(cols);
  ASSERT_EQ(cols->dims[0], 3u);
  ASSERT_EQ(cols->dims[1], 2u);
  EXPECT_EQ(char_text(Mat_VarGetCell(cols.get(), 1)), "lock ia");      // (2, 1): CSV name
  EXPECT_EQ(char_text(Mat_VarGetCell(cols.get(), 3 + 1)), "lock_ia");  // (2, 2): variable

  MatVar m(Mat_VarRead(mat.get(), "metrics"));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->class_type, MAT_C_STRUCT);
  const matvar_t* sync = Mat_VarGetStructFieldByName(m.get(), "synchronized", 0);
  ASSERT_NE(sync, nullptr);
  EXPECT_EQ(sync->class_type, MAT_C_UINT8);
  EXPECT_TRUE(sync->isLogical);
  EXPECT_EQ(*static_cast<const std::uint8_t*>(sync->data), 1);
  const matvar_t* failure = Mat_VarGetStructFieldByName(m.get(), "failure", 0);
  ASSERT_NE(failure, nullptr);
  EXPECT_EQ(failure->class_type, MAT_C_DOUBLE);  // null: []
  EXPECT_EQ(failure->dims[0] * failure->dims[1], 0u);
  const matvar_t* ts = Mat_VarGetStructFieldByName(m.get(), "t_sync_s", 0);
  ASSERT_NE(ts, nullptr);
  EXPECT_EQ(*static_cast<const double*>(ts->data), 1.25);
  matvar_t* lt = Mat_VarGetStructFieldByName(m.get(), "lock_times_s", 0);
  ASSERT_NE(lt, nullptr);
  ASSERT_EQ(lt->class_type, MAT_C_STRUCT);
  EXPECT_EQ(*static_cast<const double*>(Mat_VarGetStructFieldByName(lt, "ia", 0)->data), 3.5);
  EXPECT_EQ(char_text(Mat_VarGetStructFieldByName(m.get(), "abort_reason", 0)), "timeout");
  const matvar_t* list = Mat_VarGetStructFieldByName(m.get(), "list", 0);
  ASSERT_NE(list, nullptr);
  ASSERT_EQ(list->dims[0], 3u);  // n x 1, null -> NaN, as jsondecode
  const auto* lv = static_cast<const double*>(list->data);
  EXPECT_EQ(lv[0], 1.0);
  EXPECT_TRUE(std::isnan(lv[1]));
  EXPECT_EQ(lv[2], 3.0);
}

TEST_F(TraceMatFile, SameInputSameBytes) {
  Trace tr;
  tr.add_column("t");
  tr.reserve_rows(2);
  tr.append_row()[0] = 0.0;
  tr.append_row()[0] = 0.5;
  write_trace_mat(dir_ / "a.mat", tr, nlohmann::json::object());
  write_trace_mat(dir_ / "b.mat", tr, nlohmann::json::object());
  std::ifstream a(dir_ / "a.mat", std::ios::binary), b(dir_ / "b.mat", std::ios::binary);
  const std::string sa((std::istreambuf_iterator<char>(a)), {});
  const std::string sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_GT(sa.size(), 128u);
  EXPECT_EQ(sa, sb);  // no date in the header
}

TEST_F(TraceMatFile, UnwritableDirectoryThrowsAndLeavesNothing) {
  Trace tr;
  tr.add_column("t");
  tr.reserve_rows(1);
  tr.append_row()[0] = 0.0;
  EXPECT_THROW(write_trace_mat(dir_ / "missing" / "trace.mat", tr, nlohmann::json::object()),
               std::runtime_error);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 0);
}

}  // namespace
}  // namespace difflock::sim
