// difflock command-line entry point: parses the subcommand, runs it, maps failures to
// exit statuses (DESIGN.md section 6: bad input -> one message, status 2).

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "difflock/cli/commands.hpp"
#include "difflock/common/error.hpp"

int main(int argc, char** argv) {
  namespace cli = difflock::cli;
  CLI::App app{"difflock: active differential-lock synchronization for heavy trucks"};
  app.set_version_flag("--version", std::string("difflock ") + DIFFLOCK_VERSION);
  app.require_subcommand(1);
  cli::Action action;
  cli::add_analyze(app, action);
  cli::add_simulate(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "difflock: " << e.what() << "\n(run 'difflock --help' for usage)\n";
    return cli::kExitBadInput;
  } catch (const difflock::InputError& e) {
    std::cerr << "difflock: " << e.what() << "\n";
    return cli::kExitBadInput;
  }
  if (!action) {
    std::cerr << "difflock: no subcommand given (run 'difflock --help')\n";
    return cli::kExitBadInput;
  }
  try {
    return action();
  } catch (const difflock::InputError& e) {
    std::cerr << "difflock: " << e.what() << "\n";
    return cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "difflock: error: " << e.what() << "\n";
    return cli::kExitFailure;
  }
}
