#pragma once
// Tuning grids for sweeps (thesis §4.4, Tables 4.2 and 4.3).
//
// A tuning is nothing but a list of config overrides, exactly what `--set KEY=VALUE`
// takes (`lqr.q1=1e6`, `smc.k2=27.5`), so a sweep never needs to know a controller's
// internals and a row of runs.csv can be re-run with `difflock simulate --set ...`.
//
// A grid is the Cartesian product of its axes, the first axis varying slowest, plus fixed
// overrides applied to every tuning. Grids are data: the thesis grids ship as TOML files in
// configs/grids/ (compiled in), and `--grid FILE` reads the same format:
//
//   controller = "lqr"            # optional; when given it must match --controller
//   [[axis]]                      # one table per swept parameter, in product order
//   key = "lqr.q1"
//   min = 1e4                     # either min/max/n with spacing = "log" | "linear"
//   max = 1e8
//   n = 5
//   spacing = "log"
//   [[axis]]
//   key = "lqr.q2"
//   values = [1e4, 1e6, 1e8]      # ... or explicit values
//   [fixed]                       # overrides applied to every tuning
//   "lqr.q4" = 1e4                # (quoted or dotted keys both work)
//
// `difflock sweep --set K=V` is applied after the grid's overrides, so the user's value
// wins over [fixed] (runs.csv records the value used); a --set of an [[axis]] key is
// refused, naming the grid.
//
// Every problem is an InputError naming the file, line and key (the CLI exits with 2).

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace difflock::study {

/// One `--set` override: dotted key and value text.
struct Override {
  std::string key;
  std::string value;
  bool operator==(const Override&) const = default;
};
using Overrides = std::vector<Override>;

enum class Spacing { linear, log };

/// One swept parameter.
struct GridAxis {
  std::string key;
  std::vector<double> values;
};

struct Grid {
  std::string source;      ///< file path or "builtin:thesis_lqr"
  std::string controller;  ///< empty when the file does not name one
  std::vector<GridAxis> axes;
  std::vector<std::pair<std::string, double>> fixed;

  /// Number of tunings: the product of the axis sizes (1 for a grid without axes).
  std::size_t size() const;
};

/// n values from min to max inclusive. Log spacing is even in log10 (min > 0); the end
/// points are exactly min and max. Throws std::invalid_argument on n == 0, min > max,
/// or log spacing with min <= 0.
std::vector<double> spaced_values(double min, double max, std::size_t n, Spacing spacing);

/// Parses a grid from TOML text; `source` names it in error messages.
Grid parse_grid(std::string_view toml_text, const std::string& source);
/// Reads and parses a grid file. InputError if it cannot be read.
Grid load_grid_file(const std::filesystem::path& path);

/// Names of the compiled-in grids ("thesis_lqr", "thesis_mpc", "thesis_smc", ...).
std::vector<std::string> builtin_grid_names();
/// TOML text of a compiled-in grid; InputError if there is none of that name.
std::string_view builtin_grid_text(std::string_view name);
/// Parsed compiled-in grid.
Grid builtin_grid(std::string_view name);

/// Resolves `--grid`: "thesis" means builtin "thesis_<controller>", another builtin name
/// is taken as is, anything else is a file. If the grid names a controller it must equal
/// `controller` (InputError otherwise).
Grid resolve_grid(const std::string& grid_arg, const std::string& controller);

/// All tunings in product order (first axis slowest); each lists the fixed overrides
/// first (sorted by key), then one override per axis in axis order. Values are printed
/// with format_double so they round-trip.
std::vector<Overrides> expand_grid(const Grid& grid);

/// Prints a double so that parsing it back gives the same bits (%.17g, shortened when a
/// shorter form round-trips, e.g. "10000" rather than "10000.000000000000").
std::string format_double(double v);

}  // namespace difflock::study
