#include "difflock/common/output_dir.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include <pwd.h>
#include <unistd.h>

#include "difflock/common/error.hpp"

namespace difflock {
namespace fs = std::filesystem;

namespace {
std::string unique_suffix() {
  static std::atomic<unsigned> counter{0};
  const auto ticks = std::chrono::steady_clock::now().time_since_epoch().count();
  return std::to_string(::getpid()) + "-" + std::to_string(ticks) + "-" +
         std::to_string(counter.fetch_add(1));
}

[[noreturn]] void refuse(const fs::path& p, const std::string& problem) {
  throw InputError({"--out", 0, ""}, "'" + p.string() + "' " + problem);
}

fs::path absolute_target(const fs::path& target) {
  if (target.empty()) throw InputError({"--out", 0, ""}, "empty path");
  fs::path p = fs::absolute(target).lexically_normal();
  if (!p.has_filename() && p != p.root_path()) p = p.parent_path();  // "out/" -> "out"
  return p;
}

/// True when `a` is `b` or one of the directories above it (both absolute and normal).
bool is_same_or_ancestor(const fs::path& a, const fs::path& b) {
  auto ia = a.begin();
  auto ib = b.begin();
  for (; ia != a.end(); ++ia, ++ib) {
    if (ib == b.end() || *ia != *ib) return false;
  }
  return true;
}

// The paths whose replacement would take more than an output with it. Checked on the path
// as written and on the path with symlinks resolved, so neither spelling slips through.
void refuse_forbidden(const fs::path& p) {
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(p, ec);
  if (ec) resolved = p;
  const fs::path cwd = fs::current_path(ec);
  // $HOME, or the account's home directory when $HOME is unset (as under some daemons).
  const char* home_env = std::getenv("HOME");
  if (home_env == nullptr || *home_env == '\0') {
    const passwd* pw = ::getpwuid(::getuid());
    home_env = pw != nullptr ? pw->pw_dir : nullptr;
  }
  fs::path home;
  if (home_env != nullptr && *home_env != '\0') {
    home = fs::weakly_canonical(fs::path(home_env), ec);
    if (ec) home = fs::path(home_env).lexically_normal();
  }
  for (const fs::path& q : {p, resolved}) {
    if (q == q.root_path()) refuse(p, "is the root directory; difflock never replaces it");
    auto it = q.begin();
    if (it != q.end() && ++it != q.end() && (*it == "proc" || *it == "sys" || *it == "dev")) {
      refuse(p, "is under /" + it->string() + " (a kernel file system), not a place for output");
    }
    if (!home.empty() && q == home) {
      refuse(p, "is the home directory; difflock never replaces it, even with --force");
    }
    if (!cwd.empty() && is_same_or_ancestor(q, cwd)) {
      refuse(p, q == cwd ? "is the current directory; difflock never replaces it, even with "
                           "--force"
                         : "contains the current directory; difflock never replaces it, even "
                           "with --force");
    }
  }
}

// The target's parents are created when missing, so the nearest one that exists must be a
// directory this process may write in. For root, permission bits do not stop a write, but a
// read-only file system or an immutable directory does, and access() reports both.
void check_parent(const fs::path& p) {
  fs::path a = p.parent_path();
  std::error_code ec;
  for (;;) {
    const fs::file_status st = fs::status(a, ec);
    if (!ec && fs::exists(st)) {
      if (!fs::is_directory(st)) {
        refuse(p, "cannot be created: '" + a.string() + "' is not a directory");
      }
      if (::access(a.c_str(), W_OK | X_OK) != 0) {
        const int err = errno;
        refuse(p, "cannot be created: cannot write in '" + a.string() + "' (" + std::strerror(err) +
                      ")");
      }
      return;
    }
    // ENOTDIR: something above `a` is a file; walking up finds it and names it.
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory) {
      refuse(p, "cannot be created: '" + a.string() + "': " + ec.message());
    }
    if (a == a.root_path()) return;
    a = a.parent_path();
  }
}

std::string marker_text(const OutputRequest& r) {
  // Command and version are plain identifiers; the marker is written by hand because this
  // module does not depend on a JSON library.
  return "{\n  \"difflock_output\": 1,\n  \"command\": \"" + r.command +
         "\",\n  \"difflock_version\": \"" + r.version + "\"\n}\n";
}

bool is_empty_directory(const fs::path& p) {
  std::error_code ec;
  const bool empty = fs::is_empty(p, ec);
  return !ec && empty;
}
}  // namespace

bool is_difflock_output(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  const fs::path marker = dir / kOutputMarker;
  if (!fs::is_regular_file(fs::symlink_status(marker, ec))) return false;
  std::ifstream in(marker, std::ios::binary);
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head.find("\"difflock_output\"") != std::string::npos;
}

void check_difflock_output(const fs::path& dir) {
  if (dir.empty()) throw InputError({"DIR", 0, ""}, "empty path");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError({dir.string(), 0, ""}, "not a directory");
  if (!is_difflock_output(dir)) {
    throw InputError({dir.string(), 0, ""},
                     std::string("not a directory written by difflock (no ") + kOutputMarker +
                         "); refusing to write into it");
  }
}

fs::path check_output_dir(const fs::path& target, bool force) {
  const fs::path p = absolute_target(target);
  refuse_forbidden(p);
  check_parent(p);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(p, ec);
  if (ec || !fs::exists(st) || force) return p;
  if (fs::is_symlink(st)) {
    refuse(p,
           "is a symbolic link; refusing to replace it (--force replaces the link, not what "
           "it points to)");
  }
  if (fs::is_directory(st)) {
    if (is_empty_directory(p) || is_difflock_output(p)) return p;
    refuse(p, std::string("is a directory difflock did not write (no ") + kOutputMarker +
                  "); refusing to replace it (--force replaces it)");
  }
  refuse(p, "is a file, not a directory; refusing to replace it (--force replaces it)");
}

fs::path check_output_file(const fs::path& target, bool force) {
  const fs::path p = absolute_target(target);
  refuse_forbidden(p);
  check_parent(p);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(p, ec);
  if (ec || !fs::exists(st)) return p;
  if (fs::is_directory(st)) refuse(p, "is a directory; refusing to replace it with a file");
  if (!force) refuse(p, "exists; refusing to overwrite it (--force overwrites it)");
  return p;
}

StagedOutputDir::StagedOutputDir(fs::path target, OutputRequest request)
    : target_(check_output_dir(target, request.force)), request_(std::move(request)) {
  std::error_code ec;
  for (fs::path a = target_.parent_path(); !fs::exists(fs::symlink_status(a, ec));
       a = a.parent_path()) {
    created_parents_.push_back(a);  // deepest first, the order to remove them in
    if (a == a.root_path()) break;
  }
  try {
    fs::create_directories(target_.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create '" + target_.parent_path().string() +
                               "': " + ec.message());
    }
    staging_ =
        target_.parent_path() / ("." + target_.filename().string() + ".partial-" + unique_suffix());
    fs::create_directory(staging_, ec);
    if (ec) {
      staging_.clear();  // not ours: it may exist for another reason
      throw std::runtime_error("cannot create staging directory in '" +
                               target_.parent_path().string() + "': " + ec.message());
    }
    write_file_atomically(staging_ / kOutputMarker, marker_text(request_));
  } catch (...) {
    discard();  // a constructor that throws gets no destructor call
    throw;
  }
}

StagedOutputDir::~StagedOutputDir() {
  if (!committed_) discard();
}

void StagedOutputDir::discard() noexcept {
  std::error_code ec;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  // The parents this object created go too, if nothing else was put in them meanwhile
  // (fs::remove deletes only an empty directory).
  for (const fs::path& p : created_parents_)
    fs::remove(p, ec);
}

void StagedOutputDir::commit() {
  (void)check_output_dir(target_, request_.force);
  std::error_code ec;
  fs::path old;
  if (fs::exists(fs::symlink_status(target_, ec))) {
    old = target_.parent_path() / ("." + target_.filename().string() + ".old-" + unique_suffix());
    fs::rename(target_, old, ec);
    if (ec) throw std::runtime_error("cannot replace '" + target_.string() + "': " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_);
    throw std::runtime_error("cannot move output into '" + target_.string() + "': " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

fs::path StagedOutputDir::write_into_target(const std::string& name, const std::string& contents) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target_, ec);
  if (!fs::exists(st)) {
    fs::create_directory(target_, ec);
    if (ec) throw std::runtime_error("cannot create '" + target_.string() + "': " + ec.message());
  } else if (!fs::is_directory(st)) {
    throw std::runtime_error("cannot write into '" + target_.string() + "': not a directory");
  }
  if (is_empty_directory(target_)) {
    write_file_atomically(target_ / kOutputMarker, marker_text(request_));
  }
  write_file_atomically(target_ / name, contents);
  return target_ / name;
}

void write_file_atomically(const fs::path& path, const std::string& contents) {
  const fs::path tmp =
      path.parent_path() / ("." + path.filename().string() + ".tmp-" + unique_suffix());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + tmp.string() + "'");
    out << contents;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("write to '" + tmp.string() + "' failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot rename into '" + path.string() + "'");
  }
}

}  // namespace difflock
