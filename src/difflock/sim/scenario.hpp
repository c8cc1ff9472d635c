#pragma once
// Scenario documents: where a run's configuration comes from (design time; may throw).
//
// Layers, later ones winning key by key:
//   1. compiled defaults of every module's from_config (absent keys)
//   2. a built-in scenario ("split-mu", "gravel": configs/scenarios/<name>.toml compiled
//      in) or a scenario FILE; a file may start from a built-in with a top-level
//      `base = "split-mu"` and override only what differs
//   3. `--set KEY=VALUE` overrides
// Every value keeps the file and line it came from, so errors name file, line and key.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "difflock/common/config.hpp"

namespace difflock::sim {

/// Names of the built-in scenarios, sorted.
std::vector<std::string> builtin_scenario_names();
/// The text of a built-in scenario file, or nullopt.
std::optional<std::string_view> builtin_scenario_text(std::string_view name);

/// A built-in scenario by name, or else a scenario file by path (with `base` resolved).
/// Throws InputError for an unknown name that is not a file (with a hint), a syntax error,
/// or an unknown base.
ConfigDocument load_scenario(const std::string& name_or_file);

/// Applies `--set` overrides in order (see difflock::apply_override).
void apply_overrides(ConfigDocument& doc, const std::vector<std::string>& assignments);

/// Moves every key of `over` into `base`, recursing into tables present in both. Moving
/// (not copying) keeps each value's file and line for error messages.
void merge_into(toml::table& base, toml::table&& over);

}  // namespace difflock::sim
