#include "difflock/common/config.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

namespace difflock {
namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

std::string number_text(double x) {
  // Shortest text that reads back as x: 0.3, not 0.29999999999999999.
  // Plain digits within [1e-4, 1e15), as a person writes limits (100000, not 1e+05).
  const double a = std::abs(x);
  const bool plain = a == 0.0 || (a >= 1e-4 && a < 1e15);
  char buf[400];
  const auto res = std::to_chars(buf, buf + sizeof buf, x,
                                 plain ? std::chars_format::fixed : std::chars_format::scientific);
  return std::string(buf, res.ptr);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  // Only suggest when the typo is small relative to the word.
  if (best_d <= std::max<std::size_t>(2, word.size() / 3)) return best;
  return {};
}

void prescan_toml(std::string_view text, const std::string& name) {
  if (text.size() > kMaxConfigBytes) {
    throw InputError({name, 0, ""}, "file is " + std::to_string(text.size()) +
                                        " bytes; a configuration is at most " +
                                        std::to_string(kMaxConfigBytes) + " bytes (1 MiB)");
  }
  int line = 1;
  int depth = 0;             // open [ and { brackets
  std::size_t dots = 0;      // '.' in the current dotted run (key components - 1)
  std::size_t bare_len = 0;  // length of the current bare token
  const auto fail = [&](const std::string& problem) {
    throw InputError({name, line, ""}, problem);
  };
  const auto is_bare = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '+';
  };
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      dots = 0;
      bare_len = 0;
      ++i;
      continue;
    }
    if (c == '#') {  // comment: skip to the end of the line
      while (i < n && text[i] != '\n')
        ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      // A string (basic, literal, or multi-line): skip its contents, counting lines. A
      // quoted key component counts as one component of the dotted run.
      const bool multi = i + 2 < n && text[i + 1] == c && text[i + 2] == c;
      const std::size_t open = multi ? 3 : 1;
      i += open;
      while (i < n) {
        if (text[i] == '\n') {
          if (!multi) break;  // unterminated: toml++ reports it; scanning goes on
          ++line;
        }
        if (c == '"' && text[i] == '\\') {
          if (i + 1 < n && text[i + 1] == '\n') ++line;  // line-ending backslash
          i += 2;
          continue;
        }
        if (text[i] == c && (!multi || (i + 2 < n && text[i + 1] == c && text[i + 2] == c))) {
          i += open;
          // A multi-line string may end in one or two quotes before its delimiter.
          for (int extra = 0; multi && extra < 2 && i < n && text[i] == c; ++extra)
            ++i;
          break;
        }
        ++i;
      }
      bare_len = 0;
      continue;
    }
    if (c == '.') {
      if (++dots >= kMaxKeyComponents) {
        fail("dotted key of more than " + std::to_string(kMaxKeyComponents) + " components");
      }
      bare_len = 0;
      ++i;
      continue;
    }
    if (is_bare(c)) {
      if (++bare_len > kMaxTokenLength) {
        fail("key or value longer than " + std::to_string(kMaxTokenLength) + " characters");
      }
      ++i;
      continue;
    }
    if (c == '[' || c == '{') {
      if (++depth > kMaxNesting) {
        fail("nested deeper than " + std::to_string(kMaxNesting) + " arrays or tables");
      }
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
    }
    if (c != ' ' && c != '\t') dots = 0;  // '=', ',', brackets ... end a dotted run
    bare_len = 0;
    ++i;
  }
}

ConfigDocument load_config_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError({path.string(), 0, ""}, "no such file");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxConfigBytes) {
    throw InputError({path.string(), 0, ""},
                     "file is " + std::to_string(size) + " bytes; a configuration is at most " +
                         std::to_string(kMaxConfigBytes) + " bytes (1 MiB)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError({path.string(), 0, ""}, "cannot read file");
  std::string text(std::istreambuf_iterator<char>(in), {});
  return parse_config_string(text, path.string());
}

ConfigDocument parse_config_string(std::string_view text, const std::string& name) {
  prescan_toml(text, name);
  try {
    return ConfigDocument{toml::parse(text, name), name};
  } catch (const toml::parse_error& e) {
    throw InputError({name, static_cast<int>(e.source().begin.line), ""},
                     "TOML syntax error: " + std::string(e.description()));
  }
}

void apply_override(ConfigDocument& doc, std::string_view assignment) {
  const auto eq = assignment.find('=');
  std::string key(assignment.substr(0, eq == std::string_view::npos ? assignment.size() : eq));
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  if (eq == std::string_view::npos || key.empty()) {
    throw InputError({"--set", 0, key},
                     "expected KEY=VALUE, got '" + std::string(assignment) + "'");
  }
  if (key.size() > kMaxTokenLength) {
    throw InputError({"--set", 0, key.substr(0, 40) + "..."},
                     "key longer than " + std::to_string(kMaxTokenLength) + " characters");
  }
  if (static_cast<std::size_t>(std::count(key.begin(), key.end(), '.')) >= kMaxKeyComponents) {
    throw InputError(
        {"--set", 0, key.substr(0, 40) + "..."},
        "dotted key of more than " + std::to_string(kMaxKeyComponents) + " components");
  }
  std::string value(assignment.substr(eq + 1));
  try {
    prescan_toml("v = " + value, "--set");
  } catch (const InputError& e) {
    throw InputError({"--set", 0, key}, "value: " + e.problem());
  }
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw InputError({"--set", 0, key}, "empty component in dotted key");
    for (const char c : part) {
      const bool bare = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                        (c >= '0' && c <= '9') || c == '_' || c == '-';
      if (!bare) {
        throw InputError(
            {"--set", 0, key},
            "expected a dotted key of letters, digits, '_' and '-', got '" + key + "'");
      }
    }
    parts.push_back(part);
  }
  if (key.back() == '.') throw InputError({"--set", 0, key}, "empty component in dotted key");
  // Parse "key = value" as one TOML document, so every table the override creates carries
  // the "--set" source too: an unknown table is then reported at --set, not at the file.
  toml::table parsed;
  try {
    parsed = toml::parse(key + " = " + value, std::string_view("--set"));
  } catch (const toml::parse_error&) {
    // A bare word (a mode or scenario name) is a string. Parse it as a quoted TOML string
    // so it carries the "--set" source like every other override.
    toml::table t;
    t.insert("v", value);
    std::ostringstream quoted;
    quoted << toml::toml_formatter{t};
    std::string text = quoted.str();
    text.replace(0, text.find('='), key + " ");
    try {
      parsed = toml::parse(text, std::string_view("--set"));
    } catch (const toml::parse_error& e) {
      throw InputError({"--set", 0, key}, "TOML syntax error: " + std::string(e.description()));
    }
  }
  toml::table* t = &doc.root;
  toml::table* from = &parsed;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    toml::table* sub = from->get(parts[i])->as_table();
    if (n == nullptr) {
      t->insert(parts[i], std::move(*sub));
      return;
    }
    if (!n->is_table()) {
      throw InputError({"--set", 0, key}, "'" + parts[i] + "' is a value, not a table");
    }
    t = n->as_table();
    from = sub;
  }
  if (const toml::node* old = t->get(parts.back()); old != nullptr && old->is_table()) {
    throw InputError({"--set", 0, key}, "is a table; set one of its keys instead");
  }
  // Erase, then insert: assigning over an existing value would keep the old value's
  // source position, and errors must point at the --set that supplied the value.
  t->erase(parts.back());
  t->insert(parts.back(), std::move(*from->get(parts.back())));
}

std::string to_toml_string(const toml::table& table) {
  std::ostringstream os;
  os << toml::toml_formatter{table};
  os << '\n';
  return os.str();
}

std::string NumberRule::describe() const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  std::string d;
  if (has_min && has_max) {
    d = std::string("a number in ") + (min_exclusive ? "(" : "[") + number_text(min) + ", " +
        number_text(max) + (max_exclusive ? ")" : "]");
  } else if (has_min) {
    d = std::string("a number ") + (min_exclusive ? "> " : ">= ") + number_text(min);
  } else if (has_max) {
    d = std::string("a number ") + (max_exclusive ? "< " : "<= ") + number_text(max);
  } else {
    d = "a finite number";
  }
  if (why != nullptr) d += std::string(" (") + why + ")";
  return d;
}

bool NumberRule::accepts(double x) const {
  if (!std::isfinite(x)) return false;
  if (min_exclusive ? !(x > min) : !(x >= min)) return false;
  if (max_exclusive ? !(x < max) : !(x <= max)) return false;
  return true;
}

ConfigTable::ConfigTable(const ConfigDocument& doc) : ConfigTable(&doc.root, doc.file, "") {}

ConfigTable::ConfigTable(const toml::table* table, std::string file, std::string prefix)
    : table_(table),
      file_(std::move(file)),
      prefix_(std::move(prefix)),
      known_(std::make_shared<std::set<std::string, std::less<>>>()) {}

std::string ConfigTable::full_key(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

InputLocation ConfigTable::where(std::string_view key) const {
  const toml::node* n = table_->get(key);
  const toml::source_region& src = n != nullptr ? n->source() : table_->source();
  std::string file = file_;
  if (src.path && !src.path->empty()) file = *src.path;
  return {file, static_cast<int>(src.begin.line), full_key(key)};
}

void ConfigTable::fail(std::string_view key, const std::string& problem) const {
  throw InputError(where(key), problem);
}

const toml::node* ConfigTable::get(std::string_view key) const {
  known_->insert(std::string(key));
  return table_->get(key);
}

bool ConfigTable::has(std::string_view key) const {
  return table_->get(key) != nullptr;
}

ConfigTable ConfigTable::table(std::string_view key) const {
  static const toml::table kEmpty;
  const toml::node* n = get(key);
  if (n == nullptr) return ConfigTable(&kEmpty, file_, full_key(key));
  if (!n->is_table()) fail(key, "expected a table, got " + type_name(*n));
  return ConfigTable(n->as_table(), file_, full_key(key));
}

double ConfigTable::number(std::string_view key, double fallback, NumberRule rule) const {
  const toml::node* n = get(key);
  if (n == nullptr) return fallback;
  if (!n->is_number()) fail(key, "expected " + rule.describe() + ", got " + type_name(*n));
  const double x = n->value<double>().value_or(std::numeric_limits<double>::quiet_NaN());
  if (!rule.accepts(x)) fail(key, "expected " + rule.describe() + ", got " + number_text(x));
  return x;
}

double ConfigTable::required_number(std::string_view key, NumberRule rule) const {
  if (!has(key)) {
    known_->insert(std::string(key));
    fail(key, "required " + rule.describe() + " is missing");
  }
  return number(key, 0.0, rule);
}

long long ConfigTable::integer(std::string_view key, long long fallback, long long lo,
                               long long hi) const {
  const toml::node* n = get(key);
  if (n == nullptr) return fallback;
  const std::string want = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!n->is_integer()) fail(key, "expected " + want + ", got " + type_name(*n));
  const long long x = n->value<long long>().value_or(0);
  if (x < lo || x > hi) fail(key, "expected " + want + ", got " + std::to_string(x));
  return x;
}

bool ConfigTable::boolean(std::string_view key, bool fallback) const {
  const toml::node* n = get(key);
  if (n == nullptr) return fallback;
  if (!n->is_boolean()) fail(key, "expected true or false, got " + type_name(*n));
  return n->value<bool>().value_or(fallback);
}

std::string ConfigTable::string(std::string_view key, const std::string& fallback,
                                const std::vector<std::string>& choices) const {
  const toml::node* n = get(key);
  if (n == nullptr) return fallback;
  std::string list;
  for (const auto& c : choices)
    list += (list.empty() ? "" : "|") + c;
  if (!n->is_string()) {
    fail(key, "expected " + (choices.empty() ? std::string("a string") : "one of " + list) +
                  ", got " + type_name(*n));
  }
  std::string s = n->value<std::string>().value_or(fallback);
  if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
    const std::string hint = closest_match(s, choices);
    fail(key, "expected one of " + list + ", got '" + s + "'" +
                  (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
  }
  return s;
}

std::vector<double> ConfigTable::numbers(std::string_view key, const std::vector<double>& fallback,
                                         std::size_t expected_size, NumberRule rule) const {
  const toml::node* n = get(key);
  if (n == nullptr) return fallback;
  const std::string want = "an array of " +
                           (expected_size > 0 ? std::to_string(expected_size) + " " : "") +
                           "numbers (each " + rule.describe() + ")";
  if (!n->is_array()) fail(key, "expected " + want + ", got " + type_name(*n));
  const toml::array& arr = *n->as_array();
  if (expected_size > 0 && arr.size() != expected_size) {
    fail(key, "expected " + want + ", got " + std::to_string(arr.size()) + " elements");
  }
  std::vector<double> out;
  out.reserve(arr.size());
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const toml::node& e = arr[i];
    const double x = e.is_number() ? e.value<double>().value_or(std::nan("")) : std::nan("");
    if (!e.is_number() || !rule.accepts(x)) {
      fail(key, "element " + std::to_string(i) + ": expected " + rule.describe() + ", got " +
                    (e.is_number() ? number_text(x) : type_name(e)));
    }
    out.push_back(x);
  }
  return out;
}

std::vector<std::string> ConfigTable::strings(std::string_view key,
                                              const std::vector<std::string>& fallback,
                                              const std::vector<std::string>& choices) const {
  const toml::node* n = get(key);
  if (n == nullptr) return fallback;
  std::string list;
  for (const auto& c : choices)
    list += (list.empty() ? "" : "|") + c;
  const std::string each = choices.empty() ? std::string("a string") : "one of " + list;
  if (!n->is_array())
    fail(key, "expected an array of strings (each " + each + "), got " + type_name(*n));
  const toml::array& arr = *n->as_array();
  std::vector<std::string> out;
  out.reserve(arr.size());
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const toml::node& e = arr[i];
    if (!e.is_string()) {
      fail(key, "element " + std::to_string(i) + ": expected " + each + ", got " + type_name(e));
    }
    std::string s = e.value<std::string>().value_or("");
    if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
      const std::string hint = closest_match(s, choices);
      fail(key, "element " + std::to_string(i) + ": expected " + each + ", got '" + s + "'" +
                    (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
    }
    out.push_back(std::move(s));
  }
  return out;
}

void ConfigTable::finish() const {
  std::vector<std::string> known(known_->begin(), known_->end());
  for (const auto& [k, node] : *table_) {
    const std::string_view key = k.str();
    if (known_->count(key) != 0) continue;
    const std::string hint = closest_match(key, known);
    std::string msg = "unknown key";
    if (!hint.empty()) {
      msg += " (did you mean '" + hint + "'?)";
    } else if (!known.empty()) {
      std::string list;
      for (const auto& c : known)
        list += (list.empty() ? "" : ", ") + c;
      msg += " (known keys here: " + list + ")";
    }
    fail(key, msg);
  }
}

}  // namespace difflock
