// `difflock report DIR`: figures (PNG) and report.html of a study directory, drawn by
// python/difflock_report.py with Debian's matplotlib. It adds figures/ and report.html to
// DIR, so DIR must be a directory difflock wrote (its marker, common/output_dir.hpp): a
// directory of the user's own is refused before anything is written.

#include <CLI/CLI.hpp>
#include <filesystem>

#include "difflock/cli/commands.hpp"
#include "difflock/cli/report_runner.hpp"
#include "difflock/common/error.hpp"
#include "difflock/common/output_dir.hpp"

namespace difflock::cli {

void add_report(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "report", "Write figures (PNG) and a self-contained report.html for a study directory");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir, "study directory written by 'difflock study'")->required();
  cmd->callback([&action, dir] {
    action = [dir] {
      check_difflock_output(*dir);
      return run_report(*dir);
    };
  });
}

}  // namespace difflock::cli
