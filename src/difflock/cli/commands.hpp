#pragma once
// Subcommand registration for the difflock executable.
//
// Each subcommand file defines one add_<name>() that declares its options on `app` and,
// when the subcommand is chosen, stores the action to run in `action`. Actions return the
// process exit status; they may throw difflock::InputError (printed, status 2) or other
// exceptions (printed, status 1). Only the CLI prints.

#include <functional>
#include <string>

#include "difflock/common/output_dir.hpp"
#include "difflock/sim/trace_mat.hpp"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace difflock::cli {

using Action = std::function<int()>;

/// Exit statuses of the executable (listed in `difflock --help` and the README).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   ///< an internal error: a run failed for a reason other
                                         ///< than input (disk full, a bug)
inline constexpr int kExitBadInput = 2;  ///< bad flags, files, keys or values, or a refused --out
inline constexpr int kExitInterrupted = 130;  ///< SIGINT during a sweep or study (128 + SIGINT)

/// What a writing command records in its output's marker (difflock/common/output_dir.hpp).
inline OutputRequest output_request(const std::string& command, bool force) {
  return {command, DIFFLOCK_VERSION, force};
}

/// Declares `--force` on a command that writes `--out` (the same text everywhere).
void add_force_flag(CLI::App& cmd, bool& force);

/// Declares `--trace-format csv|mat` (trace.csv or trace.mat, difflock/sim/trace_mat.hpp) on
/// `simulate` and `sweep`; any other value is a parse error (one line, status 2).
CLI::Option* add_trace_format_option(CLI::App& cmd, sim::TraceFormat& format);

// One registration function per subcommand file; main.cpp calls each of them.
void add_analyze(CLI::App& app, Action& action);
void add_calibrate(CLI::App& app, Action& action);
void add_export_fmu(CLI::App& app, Action& action);
void add_simulate(CLI::App& app, Action& action);
void add_report(CLI::App& app, Action& action);
void add_sweep(CLI::App& app, Action& action);
void add_study(CLI::App& app, Action& action);

}  // namespace difflock::cli
