#include "difflock/cli/report_runner.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <vector>

#include "difflock/cli/commands.hpp"

extern char** environ;

namespace difflock::cli {
namespace {

// Spawns argv[0] (searched on PATH when it has no '/') and waits; -1 if it cannot start.
int spawn_and_wait(const std::vector<std::string>& args, bool quiet) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

bool can_import_matplotlib(const std::string& python) {
  return spawn_and_wait({python, "-c", "import matplotlib, numpy"}, true) == 0;
}

}  // namespace

std::optional<std::filesystem::path> find_report_script() {
  for (const char* dir : {DIFFLOCK_PYTHON_DIR, DIFFLOCK_INSTALLED_PYTHON_DIR}) {
    const auto p = std::filesystem::path(dir) / "difflock_report.py";
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p;
  }
  return std::nullopt;
}

std::optional<std::string> find_report_python() {
  const std::string debian = "/usr/bin/python3";
  if (access(debian.c_str(), X_OK) == 0 && can_import_matplotlib(debian)) return debian;
  const char* path = std::getenv("PATH");
  if (path == nullptr) return std::nullopt;
  std::stringstream dirs(path);
  for (std::string d; std::getline(dirs, d, ':');) {
    if (d.empty()) continue;
    const std::string candidate = d + "/python3";
    if (candidate != debian && access(candidate.c_str(), X_OK) == 0 &&
        can_import_matplotlib(candidate)) {
      return candidate;
    }
  }
  return std::nullopt;
}

int run_report(const std::filesystem::path& dir) {
  const auto script = find_report_script();
  if (!script) {
    std::cerr << "difflock report: difflock_report.py not found in " << DIFFLOCK_PYTHON_DIR
              << " or " << DIFFLOCK_INSTALLED_PYTHON_DIR << "\n";
    return kExitBadInput;
  }
  const auto python = find_report_python();
  if (!python) {
    std::cerr << "difflock report: no python3 that can import matplotlib and numpy (install "
                 "Debian's python3-matplotlib: bash scripts/setup.sh)\n";
    return kExitBadInput;
  }
  const int rc = spawn_and_wait({*python, script->string(), dir.string()}, false);
  if (rc == 0) return kExitOk;
  if (rc == 2) return kExitBadInput;
  if (rc < 0) std::cerr << "difflock report: cannot start " << *python << "\n";
  return kExitFailure;
}

}  // namespace difflock::cli
