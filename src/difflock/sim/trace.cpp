#include "difflock/sim/trace.hpp"

#include <charconv>
#include <cmath>
#include <ostream>
#include <stdexcept>

#include "difflock/control/ecu_io.hpp"
#include "difflock/sim/metrics.hpp"

namespace difflock::sim {

void Trace::add_column(std::string name, ColumnKind kind) {
  if (rows_ != 0 || capacity_ != 0) throw std::logic_error("Trace: columns after reserve_rows");
  names_.push_back(std::move(name));
  kinds_.push_back(kind);
}

void Trace::reserve_rows(std::size_t rows) {
  capacity_ = rows;
  rows_ = 0;
  data_.assign(rows * cols(), 0.0);
}

std::span<double> Trace::append_row() noexcept {
  if (rows_ >= capacity_) return {};
  const std::size_t c = cols();
  std::span<double> row(data_.data() + rows_ * c, c);
  ++rows_;
  return row;
}

int Trace::column(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return static_cast<int>(i);
  return -1;
}

std::vector<double> Trace::column_values(std::size_t col) const {
  std::vector<double> v(rows_);
  for (std::size_t r = 0; r < rows_; ++r)
    v[r] = at(r, col);
  return v;
}

void Trace::write_csv(std::ostream& out) const {
  for (std::size_t i = 0; i < names_.size(); ++i)
    out << (i == 0 ? "" : ",") << names_[i];
  out << '\n';
  std::string line;
  char buf[64];
  for (std::size_t r = 0; r < rows_; ++r) {
    line.clear();
    for (std::size_t c = 0; c < cols(); ++c) {
      if (c != 0) line += ',';
      const double x = at(r, c);
      switch (kinds_[c]) {
        case ColumnKind::flag:
          line += x != 0.0 ? '1' : '0';
          break;
        case ColumnKind::phase:
          line += phase_name(static_cast<control::Phase>(static_cast<int>(x)));
          break;
        case ColumnKind::real: {
          if (std::isnan(x)) {
            line += "nan";
            break;
          }
          // Shortest representation that reads back to the same double.
          const auto res = std::to_chars(buf, buf + sizeof buf, x);
          line.append(buf, res.ptr);
          break;
        }
      }
    }
    line += '\n';
    out << line;
  }
}

}  // namespace difflock::sim
