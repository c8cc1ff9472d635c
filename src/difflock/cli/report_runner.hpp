#pragma once
// Runs python/difflock_report.py on a study directory (used by `report` and `study`).

#include <filesystem>
#include <optional>
#include <string>

namespace difflock::cli {

/// The report script: DIFFLOCK_PYTHON_DIR (source tree) first, then the installed copy.
std::optional<std::filesystem::path> find_report_script();

/// Debian's /usr/bin/python3 when it can import matplotlib, else the first python3 on PATH
/// that can.
std::optional<std::string> find_report_python();

/// Runs the report on `dir` with the terminal inherited; returns the exit status to use
/// (0 ok, 2 missing interpreter/script or bad directory, 1 other failures). Prints one
/// clear line to stderr when it cannot start.
int run_report(const std::filesystem::path& dir);

}  // namespace difflock::cli
