// `difflock report DIR`: figures (PNG) and report.html of a study directory, drawn by
// python/difflock_report.py with Debian's matplotlib.

#include <CLI/CLI.hpp>
#include <filesystem>

#include "difflock/cli/commands.hpp"
#include "difflock/cli/report_runner.hpp"
#include "difflock/common/error.hpp"

namespace difflock::cli {

void add_report(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "report", "Write figures (PNG) and a self-contained report.html for a study directory");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir, "study directory written by 'difflock study'")->required();
  cmd->callback([&action, dir] {
    action = [dir] {
      std::error_code ec;
      if (!std::filesystem::is_directory(*dir, ec)) {
        throw InputError(InputLocation{*dir, 0, ""}, "not a directory");
      }
      return run_report(*dir);
    };
  });
}

}  // namespace difflock::cli
