// difflock command-line entry point: parses the subcommand, runs it, maps failures to
// exit statuses (DESIGN.md section 6: bad input -> one message, status 2).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "difflock/cli/commands.hpp"
#include "difflock/common/error.hpp"

namespace difflock::cli {
namespace {

constexpr const char* kFooter =
    "Exit status: 0 success; 2 bad input (flags, files, keys, values) or a refused --out; "
    "1 internal error; 130 interrupted (Ctrl-C during sweep or study).\n"
    "--out: replaced only when it is empty or difflock wrote it (it holds "
    ".difflock-output.json); --force replaces any other directory or file, but never '/', "
    "the home directory, or the current directory or one above it.\n";

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1U : 0U)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// CLI11 reports a misspelt command as "A subcommand is required" or as an extra argument.
// Walks the words naming (sub)commands and, at the first one that names none, returns the
// message to print instead: the word, and the nearest command when one is close.
std::optional<std::string> unknown_command(CLI::App& app, int argc, char** argv) {
  CLI::App* current = &app;
  std::string path;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word.front() == '-') return std::nullopt;  // options: CLI11's part
    const auto subs = current->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) return std::nullopt;
    CLI::App* next = nullptr;
    std::string best;
    std::size_t best_d = 3;  // at most two edits, or a prefix, make a plausible typo
    std::vector<std::string> names;
    for (CLI::App* s : subs) {
      const std::string& name = s->get_name();
      names.push_back(name);
      if (name == word) next = s;
      const std::size_t d =
          name.starts_with(word) && word.size() >= 2 ? 1 : edit_distance(word, name);
      if (d < best_d) {
        best_d = d;
        best = name;
      }
    }
    if (next == nullptr) {
      std::string msg = "unknown command '" + path + word + "'";
      if (!best.empty()) {
        msg += " (did you mean '" + path + best + "'?)";
      } else {
        msg += " (commands:";
        for (std::size_t k = 0; k < names.size(); ++k)
          msg += (k == 0 ? " " : ", ") + names[k];
        msg += "; run '" + std::string("difflock ") + path + "--help')";
      }
      return msg;
    }
    current = next;
    path += word + " ";
  }
  return std::nullopt;
}

// One line for every CLI11 parse error, naming the command and its help. CLI11 checks for
// missing required options before it reports an unknown one, so `simulate --secnario x`
// would say "--out is required"; the unknown word is looked for first and, for an option,
// the nearest option of that command is suggested.
std::string parse_error_message(CLI::App& app, const CLI::ParseError& e) {
  std::vector<CLI::App*> chain{&app};
  while (!chain.back()->get_subcommands().empty())
    chain.push_back(chain.back()->get_subcommands().front());
  std::string command = "difflock";
  for (std::size_t i = 1; i < chain.size(); ++i)
    command += " " + chain[i]->get_name();
  const std::string help = " (run '" + command + " --help')";
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    const std::vector<std::string> rest = (*it)->remaining();
    if (rest.empty()) continue;
    const std::string& word = rest.front();
    if (word.empty() || word.front() != '-') return "unexpected argument '" + word + "'" + help;
    const std::string name = word.substr(0, word.find('='));
    std::string best;
    std::size_t best_d = 3;
    for (const CLI::Option* opt : (*it)->get_options()) {
      for (const std::string& l : opt->get_lnames()) {
        const std::size_t d = edit_distance(name, "--" + l);
        if (d < best_d) {
          best_d = d;
          best = "--" + l;
        }
      }
    }
    return "unknown option '" + name + "' for '" + command + "'" +
           (best.empty() ? help : " (did you mean '" + best + "'?)");
  }
  return std::string(e.what()) + help;
}

}  // namespace

void add_force_flag(CLI::App& cmd, bool& force) {
  cmd.add_flag("--force", force,
               "replace --out even when difflock did not write it (never '/', the home "
               "directory, or the current directory or one above it)");
}

CLI::Option* add_trace_format_option(CLI::App& cmd, sim::TraceFormat& format) {
  // A string checked by IsMember, not an enum: CLI11 would print the enum's uint8_t value
  // as a character in its message.
  return cmd
      .add_option_function<std::string>(
          "--trace-format",
          [&format](const std::string& s) {
            format = s == "mat" ? sim::TraceFormat::mat : sim::TraceFormat::csv;
          },
          "trace.csv (csv, the default) or trace.mat, a MATLAB MAT v5 file with one variable "
          "per column and the metrics as a struct (mat)")
      ->check(CLI::IsMember({"csv", "mat"}))
      ->default_str("csv");
}

}  // namespace difflock::cli

int main(int argc, char** argv) {
  namespace cli = difflock::cli;
  CLI::App app{"difflock: active differential-lock synchronization for heavy trucks"};
  app.set_version_flag("--version", std::string("difflock ") + DIFFLOCK_VERSION);
  app.footer(cli::kFooter);  // before the subcommands, which inherit it
  app.require_subcommand(1);
  cli::Action action;
  cli::add_analyze(app, action);
  cli::add_simulate(app, action);
  cli::add_report(app, action);
  cli::add_sweep(app, action);
  cli::add_study(app, action);
  cli::add_calibrate(app, action);
  cli::add_export_fmu(app, action);

  if (const auto msg = cli::unknown_command(app, argc, argv)) {
    std::cerr << "difflock: " << *msg << "\n";
    return cli::kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "difflock: " << cli::parse_error_message(app, e) << "\n";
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
