#include "difflock/study/grid.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
#include "difflock/sim/sim_config.hpp"
#include "difflock/study/builtin_grids.hpp"

namespace difflock::study {
namespace {

// A grid larger than this is almost certainly a typo (n = 50 on five axes) and would
// run for hours; refuse it with a clear message instead.
constexpr std::size_t kMaxTunings = 1'000'000;

[[noreturn]] void fail(const std::string& source, const toml::node* node, const std::string& key,
                       const std::string& problem) {
  InputLocation where{source, 0, key};
  if (node != nullptr) where.line = static_cast<int>(node->source().begin.line);
  throw InputError(where, problem);
}

bool is_valid_key(std::string_view key) {
  // Dotted config path: at least two non-empty segments of [A-Za-z0-9_], starting lowercase
  // (table names are lowercase; keys carry unit suffixes like _Nm).
  if (key.empty() || key.front() == '.' || key.back() == '.') return false;
  if (key.find('.') == std::string_view::npos) return false;
  if (!(key.front() >= 'a' && key.front() <= 'z')) return false;
  char prev = ' ';
  for (char c : key) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.';
    if (!ok) return false;
    if (c == '.' && prev == '.') return false;
    prev = c;
  }
  return true;
}

std::string unknown_key_message(std::string_view key, const std::vector<std::string>& known) {
  std::string msg = "unknown key";
  const std::string best = closest_match(key, known);
  if (!best.empty()) msg += " (did you mean '" + best + "'?)";
  msg += "; allowed:";
  for (const auto& k : known)
    msg += " " + k;
  return msg;
}

double number_of(const std::string& source, const toml::node& node, const std::string& key) {
  if (!node.is_number()) fail(source, &node, key, "expected a number");
  const double v = node.value<double>().value_or(std::numeric_limits<double>::quiet_NaN());
  if (!std::isfinite(v)) fail(source, &node, key, "expected a finite number");
  return v;
}

void flatten_fixed(const std::string& source, const toml::table& table, const std::string& prefix,
                   std::vector<std::pair<std::string, double>>& out) {
  for (const auto& [k, node] : table) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) {
      flatten_fixed(source, *sub, key, out);
      continue;
    }
    const std::string where = "fixed." + key;
    if (!is_valid_key(key)) {
      fail(source, &node, where, "not a config key of the form table.name (letters, digits, _)");
    }
    out.emplace_back(key, number_of(source, node, where));
  }
}

GridAxis parse_axis(const std::string& source, const toml::table& t, std::size_t index) {
  const std::string base = "axis[" + std::to_string(index) + "]";
  for (const auto& [k, node] : t) {
    const auto name = k.str();
    if (name != "key" && name != "values" && name != "min" && name != "max" && name != "n" &&
        name != "spacing") {
      fail(source, &node, base + "." + std::string(name),
           unknown_key_message(name, {"key", "values", "min", "max", "n", "spacing"}));
    }
  }
  GridAxis axis;
  const auto* key_node = t.get("key");
  if (key_node == nullptr) fail(source, &t, base, "missing 'key' (the config key to sweep)");
  if (!key_node->is_string()) fail(source, key_node, base + ".key", "expected a string");
  axis.key = key_node->value<std::string>().value_or("");
  if (!is_valid_key(axis.key)) {
    fail(source, key_node, base + ".key",
         "'" + axis.key + "' is not a config key of the form table.name (letters, digits, _)");
  }
  const std::string where = base + " (" + axis.key + ")";
  const bool has_values = t.contains("values");
  const bool has_range =
      t.contains("min") || t.contains("max") || t.contains("n") || t.contains("spacing");
  if (has_values == has_range) {
    fail(source, &t, where, "give either 'values' or all of 'min', 'max', 'n', 'spacing'");
  }
  if (has_values) {
    const auto* arr = t.get("values")->as_array();
    if (arr == nullptr || arr->empty()) {
      fail(source, t.get("values"), where + ".values", "expected a non-empty array of numbers");
    }
    for (const auto& v : *arr)
      axis.values.push_back(number_of(source, v, where + ".values"));
    return axis;
  }
  for (const char* needed : {"min", "max", "n", "spacing"}) {
    if (!t.contains(needed)) fail(source, &t, where, std::string("missing '") + needed + "'");
  }
  const double lo = number_of(source, *t.get("min"), where + ".min");
  const double hi = number_of(source, *t.get("max"), where + ".max");
  const auto* n_node = t.get("n");
  if (!n_node->is_integer()) fail(source, n_node, where + ".n", "expected an integer");
  const auto n = n_node->value<std::int64_t>().value_or(0);
  if (n < 1 || n > 10'000) fail(source, n_node, where + ".n", "must be between 1 and 10000");
  const auto* sp_node = t.get("spacing");
  const std::string sp = sp_node->value<std::string>().value_or("");
  Spacing spacing = Spacing::linear;
  if (sp == "log") {
    spacing = Spacing::log;
  } else if (sp != "linear") {
    fail(source, sp_node, where + ".spacing", "expected \"log\" or \"linear\"");
  }
  if (lo > hi) fail(source, t.get("min"), where + ".min", "min is greater than max");
  if (n == 1 && lo != hi) fail(source, n_node, where + ".n", "n = 1 needs min == max");
  if (spacing == Spacing::log && lo <= 0.0) {
    fail(source, t.get("min"), where + ".min", "log spacing needs min > 0");
  }
  axis.values = spaced_values(lo, hi, static_cast<std::size_t>(n), spacing);
  return axis;
}

}  // namespace

std::size_t Grid::size() const {
  std::size_t total = 1;
  for (const auto& a : axes)
    total *= a.values.size();
  return total;
}

std::vector<double> spaced_values(double min, double max, std::size_t n, Spacing spacing) {
  if (n == 0) throw std::invalid_argument("spaced_values: n must be at least 1");
  if (min > max) throw std::invalid_argument("spaced_values: min > max");
  if (spacing == Spacing::log && min <= 0.0) {
    throw std::invalid_argument("spaced_values: log spacing needs min > 0");
  }
  std::vector<double> v(n);
  if (n == 1) {
    v[0] = min;
    return v;
  }
  const double denom = static_cast<double>(n - 1);
  if (spacing == Spacing::linear) {
    // std::lerp, not min + (max − min)·s: max − min overflows for a range wider than the
    // double range (−1e308..1e308), which gave inf values; lerp is exact at the ends,
    // monotone and finite for finite ends.
    for (std::size_t i = 0; i < n; ++i)
      v[i] = std::lerp(min, max, static_cast<double>(i) / denom);
  } else {
    // Interpolate the exponent so decades come out exact (pow(10, 5) == 1e5).
    const double a = std::log10(min);
    const double b = std::log10(max);
    for (std::size_t i = 0; i < n; ++i)
      // The clamp keeps rounding of log10/pow inside [min, max] (pow(10, log10(max)) may
      // round above max, which is inf for max near DBL_MAX).
      v[i] = std::clamp(std::pow(10.0, a + (b - a) * (static_cast<double>(i) / denom)), min, max);
  }
  v.front() = min;
  v.back() = max;
  return v;
}

Grid parse_grid(std::string_view toml_text, const std::string& source) {
  const ConfigDocument doc = parse_config_string(toml_text, source);
  const toml::table& root = doc.root;
  Grid grid;
  grid.source = source;
  for (const auto& [k, node] : root) {
    const auto name = k.str();
    if (name != "controller" && name != "axis" && name != "fixed") {
      fail(source, &node, std::string(name),
           unknown_key_message(name, {"controller", "axis", "fixed"}));
    }
  }
  if (const auto* c = root.get("controller")) {
    if (!c->is_string()) fail(source, c, "controller", "expected a string");
    grid.controller = c->value<std::string>().value_or("");
    const auto& names = sim::controller_names();
    if (std::find(names.begin(), names.end(), grid.controller) == names.end()) {
      fail(source, c, "controller",
           "expected \"lqr\", \"mpc\", \"smc\", \"mpc_act\", \"smc_exp\", \"alloc\" or "
           "\"none\"");
    }
  }
  if (const auto* a = root.get("axis")) {
    const auto* arr = a->as_array();
    if (arr == nullptr || !arr->is_array_of_tables()) {
      fail(source, a, "axis", "expected [[axis]] tables");
    }
    std::size_t i = 0;
    for (const auto& el : *arr)
      grid.axes.push_back(parse_axis(source, *el.as_table(), i++));
  }
  if (const auto* f = root.get("fixed")) {
    const auto* t = f->as_table();
    if (t == nullptr) fail(source, f, "fixed", "expected a table of key = number");
    flatten_fixed(source, *t, "", grid.fixed);
  }
  // Each key at most once: a key both swept and fixed would make the tuning ambiguous.
  std::vector<std::string> seen;
  auto check_unique = [&](const std::string& key) {
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      throw InputError(InputLocation{source, 0, key}, "key appears more than once in the grid");
    }
    seen.push_back(key);
  };
  for (const auto& ax : grid.axes)
    check_unique(ax.key);
  for (const auto& [key, value] : grid.fixed)
    check_unique(key);
  std::size_t total = 1;
  for (const auto& ax : grid.axes) {
    total *= ax.values.size();
    if (total > kMaxTunings) {
      throw InputError(InputLocation{source, 0, ax.key},
                       "grid has more than " + std::to_string(kMaxTunings) + " tunings");
    }
  }
  return grid;
}

Grid load_grid_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(InputLocation{path.string(), 0, ""}, "cannot read grid file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_grid(ss.str(), path.string());
}

std::vector<std::string> builtin_grid_names() {
  std::vector<std::string> names;
  for (const auto& g : detail::builtin_grids())
    names.emplace_back(g.name);
  return names;
}

std::string_view builtin_grid_text(std::string_view name) {
  for (const auto& g : detail::builtin_grids()) {
    if (g.name == name) return g.text;
  }
  std::string known;
  for (const auto& g : detail::builtin_grids())
    known += " " + std::string(g.name);
  throw InputError(InputLocation{"--grid", 0, std::string(name)},
                   "no built-in grid of that name; built-in:" + known);
}

Grid builtin_grid(std::string_view name) {
  return parse_grid(builtin_grid_text(name),
                    "builtin:configs/grids/" + std::string(name) + ".toml");
}

Grid resolve_grid(const std::string& grid_arg, const std::string& controller) {
  Grid grid;
  const auto names = builtin_grid_names();
  if (grid_arg == "thesis") {
    grid = builtin_grid("thesis_" + controller);
  } else if (std::find(names.begin(), names.end(), grid_arg) != names.end()) {
    grid = builtin_grid(grid_arg);
  } else {
    grid = load_grid_file(grid_arg);
  }
  if (!grid.controller.empty() && grid.controller != controller) {
    throw InputError(InputLocation{grid.source, 0, "controller"},
                     "grid is for controller '" + grid.controller + "' but --controller is '" +
                         controller + "'");
  }
  return grid;
}

std::vector<Overrides> expand_grid(const Grid& grid) {
  const std::size_t total = grid.size();
  std::vector<Overrides> out;
  out.reserve(total);
  for (std::size_t t = 0; t < total; ++t) {
    Overrides o;
    o.reserve(grid.fixed.size() + grid.axes.size());
    for (const auto& [key, value] : grid.fixed)
      o.push_back({key, format_double(value)});
    // Mixed-radix digits of t with the last axis fastest.
    std::vector<std::size_t> digit(grid.axes.size());
    std::size_t rest = t;
    for (std::size_t a = grid.axes.size(); a-- > 0;) {
      digit[a] = rest % grid.axes[a].values.size();
      rest /= grid.axes[a].values.size();
    }
    for (std::size_t a = 0; a < grid.axes.size(); ++a) {
      o.push_back({grid.axes[a].key, format_double(grid.axes[a].values[digit[a]])});
    }
    out.push_back(std::move(o));
  }
  return out;
}

std::string format_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace difflock::study
