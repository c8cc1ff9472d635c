#pragma once
// Output directories that never lose a user's data, written all or nothing.
//
// Rule: difflock replaces only what difflock wrote. Every output directory carries a small
// marker file, kOutputMarker (JSON naming the command and version; nothing else of the
// directory depends on it). `--out DIR` may be:
// - a path that does not exist yet (its missing parents are created),
// - an existing empty directory (nothing can be lost),
// - an existing directory with difflock's marker (an earlier output: replaced as a whole).
// Anything else (a directory without the marker and with entries, a regular file, a
// symlink, a device) is refused with an InputError, and nothing is touched, unless the
// caller passes `force` (the CLI's --force). Some paths are refused even with force,
// because replacing them would take more than an output with it: '/', the home directory,
// the current directory and every directory above it, and anything under /proc, /sys or
// /dev.
//
// Commands that write several files (simulate, sweep, study) write them into a hidden
// staging directory beside the target and rename it into place only when every file is
// complete. A failed or interrupted run therefore leaves either the previous complete
// directory or nothing: never a half-written one.
//
// All checks are design-time: they throw InputError (the CLI prints one line, status 2)
// before any simulation starts; only failures of the file system during the run itself
// (disk full, a race with another process) are std::runtime_error.

#include <filesystem>
#include <string>
#include <vector>

namespace difflock {

/// File name of the marker in every output directory difflock writes.
inline constexpr const char* kOutputMarker = ".difflock-output.json";

/// What an output is written for, and whether a foreign target may be replaced.
struct OutputRequest {
  std::string command;  ///< recorded in the marker, e.g. "simulate"
  std::string version;  ///< difflock version recorded in the marker
  bool force = false;   ///< replace a target difflock did not write (never a forbidden path)
};

/// Checks that `target` may become (or replace) an output directory, touching nothing.
/// Throws InputError (location "--out") naming the path when it is empty, forbidden (see
/// the file comment), below a file, below a directory that cannot be written, or (without
/// `force`) an existing target difflock did not write. Returns the absolute, normalized
/// target path.
std::filesystem::path check_output_dir(const std::filesystem::path& target, bool force);

/// The same checks for a single output file (`analyze coupling --out FILE`): an existing
/// directory is always refused, an existing file or symlink unless `force`.
std::filesystem::path check_output_file(const std::filesystem::path& target, bool force);

/// True when `dir` is a directory holding difflock's marker as a regular file.
bool is_difflock_output(const std::filesystem::path& dir);

/// Throws InputError naming `dir` unless it is a difflock output directory (used by
/// `report`, which adds files to an existing study directory).
void check_difflock_output(const std::filesystem::path& dir);

class StagedOutputDir {
 public:
  /// Runs check_output_dir(target, request.force), then creates a fresh staging directory
  /// next to `target` (creating missing parents) holding the marker. Throws InputError from
  /// the check, std::runtime_error if the file system refuses.
  StagedOutputDir(std::filesystem::path target, OutputRequest request);
  /// Unless commit() succeeded, removes the staging directory and the parents the
  /// constructor created (those still empty).
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;

  /// Directory to write files into before commit().
  const std::filesystem::path& staging() const noexcept { return staging_; }
  /// Full path of `name` inside the staging directory.
  std::filesystem::path file(const std::string& name) const { return staging_ / name; }
  const std::filesystem::path& target() const noexcept { return target_; }

  /// Replaces `target` with the staged directory (the old contents are removed only after
  /// the new directory is complete). The target is checked again first, since a long run
  /// gives time for it to change: if it is no longer replaceable, InputError and nothing is
  /// touched. Throws std::runtime_error if the file system refuses.
  void commit();

  /// Writes one file into the target directory itself, leaving the rest of it as it is
  /// (runs.partial.csv after an interrupt). A missing or empty target becomes a difflock
  /// directory (marker included). Returns the path written.
  std::filesystem::path write_into_target(const std::string& name, const std::string& contents);

 private:
  void discard() noexcept;

  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::vector<std::filesystem::path> created_parents_;  ///< removed again if never committed
  OutputRequest request_;
  bool committed_ = false;
};

/// Writes `contents` to `path` through a temporary file and a rename, so a reader never
/// sees a partial file. Throws std::runtime_error on failure.
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace difflock
