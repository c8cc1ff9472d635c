#pragma once
// Design-time error reporting shared by every loader and builder.
//
// Only design-time code throws (config loading, model derivation, gain synthesis); the
// run-time step never does. Every problem with user input is an InputError, which carries
// where it came from so the CLI can print one clear line and exit with status 2.

#include <stdexcept>
#include <string>
#include <string_view>

namespace difflock {

/// Where a bad value came from. Empty fields are left out of the message.
struct InputLocation {
  std::string file;  ///< path of the file, or "--set", or "command line"
  int line = 0;      ///< 1-based line, 0 when unknown
  std::string key;   ///< dotted key, e.g. "truck.mass_kg"
};

/// Bad user input: an unknown key, a wrong type, a value out of range, an impossible
/// combination. what() reads "FILE:LINE: key 'KEY': PROBLEM".
class InputError : public std::runtime_error {
 public:
  InputError(InputLocation where, const std::string& problem);
  explicit InputError(const std::string& problem);

  const InputLocation& where() const noexcept { return where_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  InputLocation where_;
  std::string problem_;
};

/// Formats a location and a problem the way InputError::what() does.
std::string format_input_error(const InputLocation& where, const std::string& problem);

/// Which bytes escaped_excerpt() writes as \xNN besides the control characters.
enum class ExcerptBytes { keep_utf8, ascii_only };

/// `text` for a one-line message: control characters (and, with ascii_only, every byte
/// outside printable ASCII, for content that may be binary) escaped as \xNN, cut after
/// `max_chars` output characters with "...". Keys, file names and file contents come from
/// the user and may hold anything.
std::string escaped_excerpt(std::string_view text, std::size_t max_chars, ExcerptBytes bytes);

}  // namespace difflock
