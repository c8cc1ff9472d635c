#pragma once
// The closed-loop trace: named columns of doubles in one preallocated buffer.
//
// The runner sizes the buffer from the known maximum run length before the loop starts, so
// appending a row never allocates. Columns have a kind only for writing: real numbers are
// written with the shortest text that round-trips (std::to_chars), flags as 0/1, the phase
// column by name.

#include <cstdint>
#include <iosfwd>
#include <span>
#include <string>
#include <vector>

namespace difflock::sim {

enum class ColumnKind : std::uint8_t { real, flag, phase };

class Trace {
 public:
  /// Defines the columns (design time).
  void add_column(std::string name, ColumnKind kind = ColumnKind::real);
  /// Preallocates `rows` rows (design time).
  void reserve_rows(std::size_t rows);

  /// Next row to fill (cols() values), or an empty span when the buffer is full.
  std::span<double> append_row() noexcept;

  std::size_t cols() const noexcept { return names_.size(); }
  std::size_t rows() const noexcept { return rows_; }
  std::size_t capacity_rows() const noexcept { return capacity_; }
  const std::vector<std::string>& names() const noexcept { return names_; }
  /// Index of a column, or -1.
  int column(std::string_view name) const noexcept;
  double at(std::size_t row, std::size_t col) const noexcept { return data_[row * cols() + col]; }
  /// Column `col` as a new vector (for tests and analysis).
  std::vector<double> column_values(std::size_t col) const;

  /// Writes the header and all rows as CSV.
  void write_csv(std::ostream& out) const;

 private:
  std::vector<std::string> names_;
  std::vector<ColumnKind> kinds_;
  std::vector<double> data_;
  std::size_t rows_ = 0;
  std::size_t capacity_ = 0;
};

}  // namespace difflock::sim
