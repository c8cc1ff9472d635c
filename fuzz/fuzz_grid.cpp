// libFuzzer target: the study's tuning-grid loader (configs/grids/*.toml, `--grid FILE`).
//
// The input is a grid TOML document, parsed by study::parse_grid as `--grid FILE` does.
// Findings: a crash or sanitizer report; any exception other than difflock::InputError;
// an accepted grid that breaks the loader's promises:
//   - every axis non-empty with finite values and a config key of the form table.name,
//     every fixed value finite, no key twice;
//   - at most 1e6 tunings (the loader's cap), size() the product of the axis sizes;
//   - expand_grid gives size() tunings, each with every fixed key then every axis key, and
//     each value printed so that it parses back to the same double (runs.csv re-runs).
// expand_grid is only exercised for grids of up to kExpandLimit tunings (the cap itself is
// checked for all), so one input stays fast.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "difflock/common/error.hpp"
#include "difflock/study/grid.hpp"

namespace {

namespace ds = difflock::study;

constexpr std::size_t kMaxTunings = 1'000'000;  // the loader's documented cap
constexpr std::size_t kExpandLimit = 2'000;

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_grid finding: %s\n%s\n", what, detail.c_str());
  std::abort();
}

bool parses_back(const std::string& text, double v) {
  char* end = nullptr;
  const double w = std::strtod(text.c_str(), &end);
  return end != nullptr && *end == '\0' && !text.empty() &&
         (w == v && std::signbit(w) == std::signbit(v));
}

void check(const ds::Grid& g) {
  std::vector<std::string> keys;
  std::size_t product = 1;
  for (const ds::GridAxis& a : g.axes) {
    if (a.values.empty()) finding("empty axis", a.key);
    if (a.key.find('.') == std::string::npos) finding("axis key without a table", a.key);
    for (double v : a.values) {
      if (!std::isfinite(v)) finding("non-finite axis value", a.key);
    }
    keys.push_back(a.key);
    if (product <= kMaxTunings) product *= a.values.size();
  }
  for (const auto& [key, value] : g.fixed) {
    if (!std::isfinite(value)) finding("non-finite fixed value", key);
    keys.push_back(key);
  }
  for (std::size_t i = 0; i < keys.size(); ++i) {
    for (std::size_t j = i + 1; j < keys.size(); ++j) {
      if (keys[i] == keys[j]) finding("key accepted twice", keys[i]);
    }
  }
  if (product > kMaxTunings) finding("grid above the tuning cap accepted", std::to_string(product));
  if (g.size() != product) finding("size() is not the product of the axis sizes", g.source);
  if (product > kExpandLimit) return;

  for (const ds::GridAxis& a : g.axes) {
    for (double v : a.values) {
      if (!parses_back(ds::format_double(v), v))
        finding("axis value does not round-trip", a.key + "=" + ds::format_double(v));
    }
  }
  const std::vector<ds::Overrides> tunings = ds::expand_grid(g);
  if (tunings.size() != product) finding("expand_grid count differs from size()", g.source);
  for (std::size_t t = 0; t < tunings.size(); ++t) {
    const ds::Overrides& o = tunings[t];
    if (o.size() != g.fixed.size() + g.axes.size()) finding("tuning has a wrong length", "");
    for (std::size_t i = 0; i < g.fixed.size(); ++i) {
      if (o[i].key != g.fixed[i].first) finding("fixed keys out of order", o[i].key);
      if (!parses_back(o[i].value, g.fixed[i].second))
        finding("fixed value does not round-trip", o[i].key + "=" + o[i].value);
    }
    // Product order: the last axis varies fastest.
    std::size_t rest = t;
    for (std::size_t a = g.axes.size(); a-- > 0;) {
      const std::vector<double>& values = g.axes[a].values;
      const ds::Override& ov = o[g.fixed.size() + a];
      if (ov.key != g.axes[a].key) finding("axis keys out of order", ov.key);
      if (!parses_back(ov.value, values[rest % values.size()]))
        finding("tuning is not the product-order point", ov.key + "=" + ov.value);
      rest /= values.size();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    check(ds::parse_grid(text, "<fuzz>"));
  } catch (const difflock::InputError&) {
    // Rejected with a located message: the expected outcome for bad input.
  } catch (const std::exception& e) {
    finding("exception other than InputError", e.what());
  }
  return 0;
}
