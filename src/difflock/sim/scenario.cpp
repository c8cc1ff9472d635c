#include "difflock/sim/scenario.hpp"

#include <algorithm>
#include <filesystem>
#include <utility>

namespace difflock::sim {
namespace detail {
const std::vector<std::pair<std::string_view, std::string_view>>& builtin_scenario_table();
}

std::vector<std::string> builtin_scenario_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::builtin_scenario_table())
    names.emplace_back(name);
  std::sort(names.begin(), names.end());
  return names;
}

std::optional<std::string_view> builtin_scenario_text(std::string_view name) {
  for (const auto& [n, text] : detail::builtin_scenario_table())
    if (n == name) return text;
  return std::nullopt;
}

void merge_into(toml::table& base, toml::table&& over) {
  for (auto&& [key, node] : over) {
    toml::node* mine = base.get(key.str());
    if (mine != nullptr && mine->is_table() && node.is_table()) {
      merge_into(*mine->as_table(), std::move(*node.as_table()));
    } else {
      node.visit([&, k = key](auto&& n) { base.insert_or_assign(k, std::move(n)); });
    }
  }
}

namespace {
ConfigDocument builtin(std::string_view name) {
  const auto text = builtin_scenario_text(name);
  return parse_config_string(*text, "<built-in " + std::string(name) + ">");
}
}  // namespace

ConfigDocument load_scenario(const std::string& name_or_file) {
  if (builtin_scenario_text(name_or_file)) return builtin(name_or_file);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(name_or_file, ec)) {
    const std::vector<std::string> names = builtin_scenario_names();
    std::string list;
    for (const auto& n : names)
      list += (list.empty() ? "" : ", ") + n;
    const std::string hint = closest_match(name_or_file, names);
    throw InputError({"command line", 0, "--scenario"},
                     "'" + name_or_file + "' is neither a built-in scenario (" + list +
                         ") nor a file" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
  }
  ConfigDocument doc = load_config_file(name_or_file);
  // An empty file (or one of comments only) would silently run the defaults.
  if (doc.root.empty()) {
    throw InputError({name_or_file, 0, ""},
                     "empty: nothing to run (set base = \"split-mu\" or tables)");
  }
  const toml::node* base = doc.root.get("base");
  if (base == nullptr) return doc;
  const ConfigTable root(doc);
  const std::string name = root.string("base", "", builtin_scenario_names());
  ConfigDocument merged = builtin(name);
  doc.root.erase("base");
  merge_into(merged.root, std::move(doc.root));
  merged.file = doc.file;
  return merged;
}

void apply_overrides(ConfigDocument& doc, const std::vector<std::string>& assignments) {
  for (const auto& a : assignments)
    apply_override(doc, a);
}

}  // namespace difflock::sim
