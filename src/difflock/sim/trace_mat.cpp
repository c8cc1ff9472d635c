#include "difflock/sim/trace_mat.hpp"

#include <matio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include "difflock/control/ecu_io.hpp"
#include "difflock/sim/metrics.hpp"

namespace difflock::sim {
namespace {

constexpr std::size_t kMaxName = 63;  // MATLAB's namelengthmax

// MATLAB's iskeyword() list (R2023b); none of them may name a variable or a field.
constexpr std::array<std::string_view, 20> kKeywords{
    "break",      "case",   "catch",    "classdef", "continue", "else",      "elseif",
    "end",        "for",    "function", "global",   "if",       "otherwise", "parfor",
    "persistent", "return", "spmd",     "switch",   "try",      "while"};

bool is_letter(char c) noexcept {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z');
}
bool is_name_char(char c) noexcept {
  return is_letter(c) || (c >= '0' && c <= '9') || c == '_';
}

std::string valid_name(const std::string& in) {
  std::string s = in;
  for (char& c : s)
    if (!is_name_char(c)) c = '_';
  const bool keyword = std::find(kKeywords.begin(), kKeywords.end(), s) != kKeywords.end();
  if (s.empty() || !is_letter(s.front()) || keyword) s.insert(s.begin(), 'x');
  if (s.size() > kMaxName) s.resize(kMaxName);
  return s;
}

// Every variable is created through this owner, so an exception on the way frees it.
struct VarDeleter {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarDeleter>;

Var checked(matvar_t* v, const char* what) {
  if (v == nullptr) throw std::runtime_error(std::string("libmatio cannot create ") + what);
  return Var(v);
}

// Copies the data (matio frees it with the variable).
Var double_var(const char* name, const double* data, std::size_t rows, std::size_t cols) {
  std::size_t dims[2] = {rows, cols};
  return checked(
      Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(data), 0),
      "a double array");
}

Var char_var(const char* name, const std::string& text) {
  std::size_t dims[2] = {1, text.size()};
  return checked(
      Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), 0),
      "a char array");
}

Var logical_var(const char* name, const std::vector<std::uint8_t>& v, std::size_t rows,
                std::size_t cols) {
  std::size_t dims[2] = {rows, cols};
  return checked(Mat_VarCreate(name, MAT_C_UINT8, MAT_T_UINT8, 2, dims,
                               const_cast<std::uint8_t*>(v.data()), MAT_F_LOGICAL),
                 "a logical array");
}

Var cell_var(const char* name, std::size_t rows, std::size_t cols) {
  std::size_t dims[2] = {rows, cols};
  return checked(Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0), "a cell array");
}

// The cell takes ownership; matio returns the element it replaced (none in a new cell).
void set_cell(matvar_t* cell, std::size_t index, Var element) {
  if (index >= cell->nbytes / sizeof(matvar_t*))
    throw std::logic_error("trace_mat: cell index out of range");
  Mat_VarFree(Mat_VarSetCell(cell, static_cast<int>(index), element.release()));
}

// jsondecode's conversion (trace_mat.hpp); `name` is null for a cell element or a field.
Var json_var(const char* name, const nlohmann::json& j) {
  using nlohmann::json;
  switch (j.type()) {
    case json::value_t::object: {
      std::vector<std::string> keys;
      for (auto it = j.begin(); it != j.end(); ++it)
        keys.push_back(it.key());
      const std::vector<std::string> fields = matlab_names(keys);
      std::vector<const char*> field_ptrs;
      for (const std::string& f : fields)
        field_ptrs.push_back(f.c_str());
      std::size_t dims[2] = {1, 1};
      Var s = checked(Mat_VarCreateStruct(name, 2, dims, field_ptrs.data(),
                                          static_cast<unsigned>(field_ptrs.size())),
                      "a struct");
      std::size_t k = 0;
      for (auto it = j.begin(); it != j.end(); ++it, ++k) {
        // The struct takes ownership (the field names are its own, so the call cannot miss);
        // matio returns the value it replaced, none in a new struct.
        Var field = json_var(nullptr, it.value());
        Mat_VarFree(Mat_VarSetStructFieldByName(s.get(), fields[k].c_str(), 0, field.release()));
      }
      return s;
    }
    case json::value_t::array: {
      const std::size_t n = j.size();
      const bool numbers =
          n > 0 &&
          std::all_of(j.begin(), j.end(),
                      [](const json& e) { return e.is_number() || e.is_null(); }) &&
          std::any_of(j.begin(), j.end(), [](const json& e) { return e.is_number(); });
      const bool booleans =
          n > 0 && std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_boolean(); });
      if (numbers) {
        std::vector<double> v;
        for (const json& e : j)
          v.push_back(e.is_null() ? std::numeric_limits<double>::quiet_NaN() : e.get<double>());
        return double_var(name, v.data(), n, 1);
      }
      if (booleans) {
        std::vector<std::uint8_t> v;
        for (const json& e : j)
          v.push_back(e.get<bool>() ? 1 : 0);
        return logical_var(name, v, n, 1);
      }
      Var c = cell_var(name, n, n == 0 ? 0 : 1);
      for (std::size_t i = 0; i < n; ++i)
        set_cell(c.get(), i, json_var(nullptr, j[i]));
      return c;
    }
    case json::value_t::string:
      return char_var(name, j.get<std::string>());
    case json::value_t::boolean: {
      const std::vector<std::uint8_t> v{static_cast<std::uint8_t>(j.get<bool>() ? 1 : 0)};
      return logical_var(name, v, 1, 1);
    }
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: {
      const double x = j.get<double>();
      return double_var(name, &x, 1, 1);
    }
    case json::value_t::null:
    case json::value_t::binary:
    case json::value_t::discarded:
      break;
  }
  return double_var(name, nullptr, 0, 0);  // null: []
}

void silent_log(int /*level*/, char* /*message*/) {}

// libmatio prints its warnings and errors to stderr unless told otherwise; the library
// never prints, so they go nowhere (the failure itself is the exception we throw).
void silence_matio() {
  static std::once_flag once;
  std::call_once(once, [] { (void)Mat_LogInitFunc("difflock", silent_log); });
}

std::filesystem::path temporary_beside(const std::filesystem::path& path) {
  static std::atomic<unsigned long> counter{0};
  return path.parent_path() / ("." + path.filename().string() + ".tmp-" +
                               std::to_string(::getpid()) + "-" + std::to_string(++counter));
}

struct MatCloser {
  void operator()(mat_t* m) const noexcept { Mat_Close(m); }
};

void write_var(mat_t* mat, const Var& v) {
  if (Mat_VarWrite(mat, v.get(), MAT_COMPRESSION_ZLIB) != 0)
    throw std::runtime_error(std::string("libmatio cannot write variable '") + v->name + "'");
}

void write_all(const std::filesystem::path& tmp, const Trace& trace,
               const nlohmann::json& metrics) {
  if (!metrics.is_object()) throw std::logic_error("write_trace_mat: metrics is not an object");
  std::unique_ptr<mat_t, MatCloser> mat(Mat_CreateVer(
      tmp.c_str(), "MATLAB 5.0 MAT-file, written by difflock: trace columns and metrics",
      MAT_FT_MAT5));
  if (!mat) throw std::runtime_error("cannot create '" + tmp.string() + "'");

  const std::vector<std::string> vars = matlab_names(trace.names(), {"metrics", "trace_columns"});
  const std::size_t rows = trace.rows();
  for (std::size_t c = 0; c < trace.cols(); ++c) {
    const std::vector<double> x = trace.column_values(c);
    if (trace.kind(c) == ColumnKind::phase) {
      Var cell = cell_var(vars[c].c_str(), rows, 1);
      for (std::size_t r = 0; r < rows; ++r) {
        const char* p = phase_name(static_cast<control::Phase>(static_cast<int>(x[r])));
        set_cell(cell.get(), r, char_var(nullptr, p));
      }
      write_var(mat.get(), cell);
    } else if (trace.kind(c) == ColumnKind::flag) {
      std::vector<double> flag(rows);
      for (std::size_t r = 0; r < rows; ++r)
        flag[r] = x[r] != 0.0 ? 1.0 : 0.0;  // trace.csv's 0/1
      write_var(mat.get(), double_var(vars[c].c_str(), flag.data(), rows, 1));
    } else {
      write_var(mat.get(), double_var(vars[c].c_str(), x.data(), rows, 1));
    }
  }

  const std::size_t n = trace.cols();
  Var columns = cell_var("trace_columns", n, 2);
  for (std::size_t c = 0; c < n; ++c) {  // column-major: first the CSV names, then the vars
    set_cell(columns.get(), c, char_var(nullptr, trace.names()[c]));
    set_cell(columns.get(), n + c, char_var(nullptr, vars[c]));
  }
  write_var(mat.get(), columns);
  write_var(mat.get(), json_var("metrics", metrics));
  if (Mat_Close(mat.release()) != 0)
    throw std::runtime_error("cannot finish writing '" + tmp.string() + "'");
}

}  // namespace

std::vector<std::string> matlab_names(const std::vector<std::string>& names,
                                      const std::vector<std::string>& reserved) {
  std::vector<std::string> taken = reserved;
  std::vector<std::string> out;
  out.reserve(names.size());
  const auto free = [&taken](const std::string& s) {
    return std::find(taken.begin(), taken.end(), s) == taken.end();
  };
  for (const std::string& in : names) {
    std::string s = valid_name(in);
    for (unsigned k = 2; !free(s); ++k) {
      const std::string suffix = "_" + std::to_string(k);
      std::string base = valid_name(in);
      if (base.size() + suffix.size() > kMaxName) base.resize(kMaxName - suffix.size());
      s = base + suffix;
    }
    taken.push_back(s);
    out.push_back(std::move(s));
  }
  return out;
}

void write_trace_mat(const std::filesystem::path& path, const Trace& trace,
                     const nlohmann::json& metrics) {
  silence_matio();
  const std::filesystem::path tmp = temporary_beside(path);
  try {
    write_all(tmp, trace, metrics);
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace difflock::sim
