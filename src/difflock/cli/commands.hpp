#pragma once
// Subcommand registration for the difflock executable.
//
// Each subcommand file defines one add_<name>() that declares its options on `app` and,
// when the subcommand is chosen, stores the action to run in `action`. Actions return the
// process exit status; they may throw difflock::InputError (printed, status 2) or other
// exceptions (printed, status 1). Only the CLI prints.

#include <functional>

namespace CLI {
class App;
}

namespace difflock::cli {

using Action = std::function<int()>;

/// Exit statuses of the executable.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;        ///< a run failed for a reason other than input
inline constexpr int kExitBadInput = 2;       ///< bad flags, files, keys or values
inline constexpr int kExitInterrupted = 130;  ///< SIGINT during a sweep or study (128 + SIGINT)

// One registration function per subcommand file; main.cpp calls each of them.
void add_analyze(CLI::App& app, Action& action);
void add_simulate(CLI::App& app, Action& action);
void add_report(CLI::App& app, Action& action);
void add_sweep(CLI::App& app, Action& action);
void add_study(CLI::App& app, Action& action);

}  // namespace difflock::cli
