#pragma once
// All-or-nothing output directories.
//
// Commands that write several files (simulate, sweep, study) write them into a hidden
// staging directory beside the target and rename it into place only when every file is
// complete. A failed or interrupted run therefore leaves either the previous complete
// directory or nothing: never a half-written one.

#include <filesystem>
#include <string>

namespace difflock {

class StagedOutputDir {
 public:
  /// Creates a fresh staging directory next to `target`. Throws std::runtime_error if the
  /// parent cannot be created or written.
  explicit StagedOutputDir(std::filesystem::path target);
  /// Removes the staging directory unless commit() succeeded.
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;

  /// Directory to write files into before commit().
  const std::filesystem::path& staging() const noexcept { return staging_; }
  /// Full path of `name` inside the staging directory.
  std::filesystem::path file(const std::string& name) const { return staging_ / name; }
  const std::filesystem::path& target() const noexcept { return target_; }

  /// Replaces `target` with the staged directory (the old contents are removed only after
  /// the new directory is complete). Throws std::runtime_error on failure.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

/// Writes `contents` to `path` through a temporary file and a rename, so a reader never
/// sees a partial file. Throws std::runtime_error on failure.
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace difflock
