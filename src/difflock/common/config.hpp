#pragma once
// Typed, validated access to TOML configuration (design time only; may throw).
//
// Every scenario, truck, tuning and grid file goes through ConfigTable so that every bad
// value gets the same kind of message: "FILE:LINE: key 'table.key': expected ..., got ...".
// A getter both reads a key and records it as known; finish() then rejects every key in the
// table that no getter asked for, with a "did you mean" hint. Each module owns one top-level
// table and reads it in a from_config() function that ends with finish().
//
//   difflock::ConfigDocument doc = difflock::load_config_file("scenario.toml");
//   difflock::apply_override(doc, "smc.k1=20");        // from --set
//   difflock::ConfigTable root(doc);
//   difflock::ConfigTable smc = root.table("smc");
//   double k1 = smc.number("k1", 25.0, difflock::NumberRule::positive());
//   smc.finish();
//   root.finish();                                      // unknown top-level tables

#include <toml++/toml.h>
#include <filesystem>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "difflock/common/error.hpp"

namespace difflock {

/// A parsed TOML document and the name of the file it came from.
struct ConfigDocument {
  toml::table root;
  std::string file;  ///< path as given, or a name like "<built-in split-mu>"
};

/// Limits checked before any text reaches the TOML parser (toml++ 3.3 recurses per key
/// component and per nesting level: a dotted key of 50 000 components overflows the stack).
/// Real configurations use keys of at most 3 components, 3 levels of nesting and files of a
/// few kB, so these leave orders of magnitude of room.
inline constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;  ///< 1 MiB per file
inline constexpr std::size_t kMaxKeyComponents = 16;                  ///< "a.b.c": 3 components
inline constexpr int kMaxNesting = 16;                                ///< open [ and { at once
inline constexpr std::size_t kMaxTokenLength = 256;  ///< one bare key or value, in characters

/// Checks `text` against the limits above (file size, dotted-key components, nesting,
/// token length) without parsing it. Throws InputError naming `name` and the line.
void prescan_toml(std::string_view text, const std::string& name);

/// Parses a TOML file. Throws InputError (file, line) on a missing file, a file over the
/// limits above or a syntax error.
ConfigDocument load_config_file(const std::filesystem::path& path);

/// Parses TOML text held in memory (built-in defaults). `name` appears in messages.
ConfigDocument parse_config_string(std::string_view text, const std::string& name);

/// Applies one `--set` override "dotted.key=value". The value is read as a TOML value
/// (1e6, true, "text", [1, 2]); a bare word that is not valid TOML is taken as a string.
/// Intermediate tables are created. Throws InputError naming "--set" and the key when the
/// assignment has no '=' or an empty key, or when it would replace a table by a value.
void apply_override(ConfigDocument& doc, std::string_view assignment);

/// Renders a table as TOML text (round-trips every double exactly).
std::string to_toml_string(const toml::table& table);

/// Allowed range of a number. Non-finite values are always rejected.
///
/// Every key a module reads gets a physically meaningful range at its read site, with the
/// reason or source in `why` (shown in the message: "expected a number in [0, 2] (peak
/// friction of rubber on any road), got 5"). The open-ended any()/positive()/non_negative()
/// are for tests and for values bounded by a later cross-key check.
struct NumberRule {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  const char* why = nullptr;  ///< reason or source of the range, for messages

  static NumberRule any() { return {}; }
  static NumberRule positive() { return {0.0, std::numeric_limits<double>::infinity(), true}; }
  static NumberRule non_negative() { return {0.0}; }
  /// [lo, hi]
  static NumberRule closed(double lo, double hi, const char* why = nullptr) {
    return {lo, hi, false, false, why};
  }
  /// (lo, hi]: a quantity that must be strictly above lo (usually 0)
  static NumberRule above(double lo, double hi, const char* why = nullptr) {
    return {lo, hi, true, false, why};
  }
  /// Human-readable description, e.g. "a number > 0".
  std::string describe() const;
  bool accepts(double x) const;
};

/// One table of a configuration, with the keys read so far.
class ConfigTable {
 public:
  /// The document's root table.
  explicit ConfigTable(const ConfigDocument& doc);

  /// True when `key` is present in this table.
  bool has(std::string_view key) const;
  /// Sub-table `key` (an empty table when absent). Throws InputError if `key` is not a table.
  ConfigTable table(std::string_view key) const;

  /// A number (TOML integer or float) within `rule`, or `fallback` when absent.
  double number(std::string_view key, double fallback, NumberRule rule = {}) const;
  /// A number that must be present.
  double required_number(std::string_view key, NumberRule rule = {}) const;
  /// An integer in [lo, hi], or `fallback` when absent.
  long long integer(std::string_view key, long long fallback,
                    long long lo = std::numeric_limits<long long>::min(),
                    long long hi = std::numeric_limits<long long>::max()) const;
  bool boolean(std::string_view key, bool fallback) const;
  /// A string; when `choices` is not empty it must be one of them.
  std::string string(std::string_view key, const std::string& fallback,
                     const std::vector<std::string>& choices = {}) const;
  /// An array of numbers within `rule`; when `expected_size` > 0 it must have that length.
  std::vector<double> numbers(std::string_view key, const std::vector<double>& fallback,
                              std::size_t expected_size = 0, NumberRule rule = {}) const;
  /// An array of strings; when `choices` is not empty each must be one of them.
  std::vector<std::string> strings(std::string_view key, const std::vector<std::string>& fallback,
                                   const std::vector<std::string>& choices = {}) const;

  /// Rejects every key of this table that no getter asked for ("did you mean ...?").
  void finish() const;

  /// Location of `key` (its line when present, the table's otherwise) for messages.
  InputLocation where(std::string_view key) const;
  /// Throws InputError at `key` with `problem`.
  [[noreturn]] void fail(std::string_view key, const std::string& problem) const;

  /// Dotted path of this table ("" for the root).
  const std::string& path() const noexcept { return prefix_; }
  const std::string& file() const noexcept { return file_; }
  const toml::table& raw() const noexcept { return *table_; }

 private:
  ConfigTable(const toml::table* table, std::string file, std::string prefix);
  const toml::node* get(std::string_view key) const;
  std::string full_key(std::string_view key) const;

  const toml::table* table_;
  std::string file_;
  std::string prefix_;
  std::shared_ptr<std::set<std::string, std::less<>>> known_;
};

/// The closest candidate to `word` by edit distance, or "" when none is close.
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace difflock
