#include "difflock/common/error.hpp"

namespace difflock {

std::string format_input_error(const InputLocation& where, const std::string& problem) {
  std::string out;
  if (!where.file.empty()) {
    out += where.file;
    if (where.line > 0) out += ":" + std::to_string(where.line);
    out += ": ";
  }
  if (!where.key.empty()) out += "key '" + where.key + "': ";
  out += problem;
  return out;
}

InputError::InputError(InputLocation where, const std::string& problem)
    : std::runtime_error(format_input_error(where, problem)),
      where_(std::move(where)),
      problem_(problem) {}

InputError::InputError(const std::string& problem)
    : std::runtime_error(problem), problem_(problem) {}

}  // namespace difflock
