#pragma once
// Running the built `difflock` binary from a test, the way a user's shell does: the tests of
// the command line (bad input, simulate, analyze, fault handling) share this one runner, so
// every one captures the exit status and both streams the same way.

#include <filesystem>
#include <string>

namespace difflock::test {

/// What one run of the binary produced.
struct CliOutcome {
  int status = -1;  ///< exit status; -1 if the process did not exit normally (a signal)
  std::string out;  ///< everything written to stdout
  std::string err;  ///< everything written to stderr
};

/// The `difflock` executable of this build tree.
std::filesystem::path difflock_binary();

/// An empty directory <build tree>/`group`/`name` (removed and created again), for one test's
/// inputs and outputs; `name` is usually the running test's name.
std::filesystem::path fresh_dir(const std::string& group, const std::string& name);

/// Runs `difflock <args>` through the shell (`args` is shell words, quoted as on a command
/// line), with stdout and stderr redirected to `scratch_dir`/stdout.txt and stderr.txt, which
/// must be a writable directory. Blocks until the process ends.
CliOutcome run_difflock(const std::filesystem::path& scratch_dir, const std::string& args);

/// Whole file as bytes; empty if it cannot be read.
std::string read_file(const std::filesystem::path& p);
/// Writes `text` as the whole file (binary: no newline translation).
void write_file(const std::filesystem::path& p, const std::string& text);

}  // namespace difflock::test
