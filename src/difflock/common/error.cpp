#include "difflock/common/error.hpp"

#include <string_view>

namespace difflock {

std::string escaped_excerpt(std::string_view text, std::size_t max_chars, ExcerptBytes bytes) {
  std::string out;
  for (const char c : text) {
    if (out.size() >= max_chars) {
      out += "...";
      break;
    }
    const auto u = static_cast<unsigned char>(c);
    const bool escape = u < 0x20 || u == 0x7f || (bytes == ExcerptBytes::ascii_only && u > 0x7f);
    if (escape) {
      static const char* const hex = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out;
}

namespace {
std::string one_line(std::string_view text, std::size_t max_chars) {
  return escaped_excerpt(text, max_chars, ExcerptBytes::keep_utf8);
}
}  // namespace

std::string format_input_error(const InputLocation& where, const std::string& problem) {
  std::string out;
  if (!where.file.empty()) {
    out += one_line(where.file, 4096);
    if (where.line > 0) out += ":" + std::to_string(where.line);
    out += ": ";
  }
  if (!where.key.empty()) out += "key '" + one_line(where.key, 200) + "': ";
  out += one_line(problem, 4096);
  return out;
}

InputError::InputError(InputLocation where, const std::string& problem)
    : std::runtime_error(format_input_error(where, problem)),
      where_(std::move(where)),
      problem_(problem) {}

InputError::InputError(const std::string& problem)
    : std::runtime_error(problem), problem_(problem) {}

}  // namespace difflock
