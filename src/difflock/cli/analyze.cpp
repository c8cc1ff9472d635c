// `difflock analyze`: controller-side model analysis (thesis ch. 2 and 3.2.2.1).
// The driveline module fills in model, coupling and observability.

#include <CLI/CLI.hpp>
#include <iostream>

#include "difflock/cli/commands.hpp"

namespace difflock::cli {

void add_analyze(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("analyze", "Analyze the controller-side driveline model");
  cmd->require_subcommand(1);
  (void)action;
}

}  // namespace difflock::cli
