#include "difflock/test/cli_runner.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace difflock::test {

std::filesystem::path difflock_binary() {
  return std::filesystem::path(DIFFLOCK_BINARY_DIR) / "difflock";
}

std::filesystem::path fresh_dir(const std::string& group, const std::string& name) {
  const std::filesystem::path d = std::filesystem::path(DIFFLOCK_BINARY_DIR) / group / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

CliOutcome run_difflock(const std::filesystem::path& scratch_dir, const std::string& args) {
  const std::filesystem::path out = scratch_dir / "stdout.txt";
  const std::filesystem::path err = scratch_dir / "stderr.txt";
  const std::string cmd =
      difflock_binary().string() + " " + args + " > " + out.string() + " 2> " + err.string();
  const int raw = std::system(cmd.c_str());
  CliOutcome o;
  o.status = raw != -1 && WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  o.out = read_file(out);
  o.err = read_file(err);
  return o;
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace difflock::test
