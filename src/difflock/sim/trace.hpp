#pragma once
// The closed-loop trace: named columns of doubles in one preallocated buffer.
//
// The runner sizes the buffer from the known maximum run length before the loop starts, so
// appending a row never allocates. Columns have a kind only for writing: real numbers are
// written with the shortest text that round-trips (std::to_chars), flags as 0/1, the phase
// column by name.
//
// The closed-loop trace (sim::trace_column_names, runner.cpp), one row per logged plant step,
// the first row the state at t = 0. True plant signals: t [s], x [m], v [m/s], a [m/s^2],
// omega_1..4 [rad/s], F_1..4 [N] (|F_i| <= mu_i Fz_i), Fz_1..4 [N], T_e [N m at the
// transmission output], T_b1..4 [N m, applied, >= 0], lock_ia, lock_iw_front, lock_iw_rear
// (0/1), lock_dw_ia, lock_dw_iw_front, lock_dw_iw_rear [rad/s, the speed difference across
// each dog clutch that its engagement window judges: mean of the differential's branch 0
// minus branch 1 (IA front - rear, IW left - right) at the differential, i.e. of the
// differential-side nodes of the half shafts; with compliant shafts it differs from the
// difference of omega_* by the half shafts' twist rates], mu_1..4, yaw_moment [N m], shock_energy
// [J, cumulative], engine_speed_rpm (crank), clutch_engaged (0/1: the AMT clutch is locked; 0 while
// it slips or after the AMT opened it) clutch_slip_radps (crank minus gearbox-input speed),
// T_shaft_prop [N m, propeller-shaft torque at the transmission output] and T_halfshaft_1..4 [N m,
// half-shaft torque on the wheel in the drive direction] (spring + damper, means over the plant
// step; 0 with PlantConfig::rigid_shafts). Then the ECU's view: meas_*, driver_T_e, the
// controller's diagnostics (est_*, ref_*, ...), its requests req_*, the command cmd_T_e and the
// supervisor phase.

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
  /// How column `col` is written (real, 0/1 flag, phase name).
  ColumnKind kind(std::size_t col) const noexcept { return kinds_[col]; }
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
