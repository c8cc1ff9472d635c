// libFuzzer target: configuration loading end to end.
//
// The input is a TOML document. Comment lines of the form "#set KEY=VALUE" are also
// applied as `--set` overrides (so the corpus stays valid TOML and exercises both paths),
// and comment lines "#map ROW" are written, without the prefix, as map.csv beside the
// scenario file, so `[road] type = "map", map_file = "map.csv"` drives the friction map
// reader (BOM, limits, mu range, the map_fnv1a content check) too. Every input first meets
// the pre-parse limits of load_config_file (size, dotted-key depth, nesting, token length).
// With the sim module the document is written to a file and loaded as a scenario file
// (sim::load_scenario resolves `base`) and fully prepared (sim::prepare: every module's
// from_config, the road, the controller's design); otherwise the [driveline] and [model]
// tables are read as `difflock analyze` does.
//
// Findings: a crash or sanitizer report; any exception other than difflock::InputError
// (a loader must reject bad input only with a located message); a resolved configuration
// that does not load again to exactly itself (config.toml must reproduce the run).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"
#include "difflock/driveline/model.hpp"
#include "difflock/driveline/topology.hpp"
#ifdef DIFFLOCK_FUZZ_HAVE_SIM
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#endif

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_config finding: %s\n%s\n", what, detail.c_str());
  std::abort();
}

/// The lines of `text` that start with `prefix`, without it.
std::vector<std::string> lines_with(std::string_view text, std::string_view prefix) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    if (line.starts_with(prefix)) out.emplace_back(line.substr(prefix.size()));
    pos = end + 1;
  }
  return out;
}

std::vector<std::string> overrides_in(std::string_view text) {
  return lines_with(text, "#set ");
}

#ifdef DIFFLOCK_FUZZ_HAVE_SIM
const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path p = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("difflock-fuzz-config-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return p;
}

const std::filesystem::path& scratch_file() {
  static const std::filesystem::path p = scratch_dir() / "scenario.toml";
  return p;
}

void check(std::string_view text) {
  {
    std::ofstream f(scratch_file(), std::ios::binary | std::ios::trunc);
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  {
    std::ofstream m(scratch_dir() / "map.csv", std::ios::binary | std::ios::trunc);
    for (const std::string& row : lines_with(text, "#map "))
      m << row << '\n';
  }
  difflock::ConfigDocument doc = difflock::sim::load_scenario(scratch_file().string());
  difflock::sim::apply_overrides(doc, overrides_in(text));
  const difflock::sim::PreparedScenario prep = difflock::sim::prepare(doc);

  // The resolved configuration must load again, to itself.
  const std::string resolved = difflock::to_toml_string(prep.resolved);
  difflock::ConfigDocument again;
  try {
    again = difflock::parse_config_string(resolved, "<resolved>");
  } catch (const difflock::InputError& e) {
    finding("resolved config does not parse", std::string(e.what()) + "\n" + resolved);
  }
  try {
    const difflock::sim::PreparedScenario prep2 = difflock::sim::prepare(again);
    const std::string resolved2 = difflock::to_toml_string(prep2.resolved);
    if (resolved2 != resolved)
      finding("resolved config is not a fixed point", resolved + "\n---\n" + resolved2);
  } catch (const difflock::InputError& e) {
    finding("resolved config is rejected", std::string(e.what()) + "\n" + resolved);
  }
}
#else
void check(std::string_view text) {
  difflock::ConfigDocument doc = difflock::parse_config_string(text, "<fuzz>");
  for (const std::string& o : overrides_in(text))
    difflock::apply_override(doc, o);
  difflock::ConfigTable root(doc);
  const difflock::driveline::Topology topo =
      difflock::driveline::from_config(root.table("driveline"), false);
  (void)difflock::driveline::locks_from_config(topo, root.table("driveline"), "locks");
  root.table("driveline").finish();
  (void)difflock::driveline::params_from_config(root.table("model"));
  root.finish();

  toml::table out;
  difflock::driveline::to_config(topo, out);
  toml::table wrapped;
  wrapped.insert("driveline", out);
  const std::string text2 = difflock::to_toml_string(wrapped);
  try {
    difflock::ConfigDocument d2 = difflock::parse_config_string(text2, "<resolved>");
    difflock::ConfigTable r2(d2);
    const auto topo2 = difflock::driveline::from_config(r2.table("driveline"));
    toml::table out2;
    difflock::driveline::to_config(topo2, out2);
    toml::table wrapped2;
    wrapped2.insert("driveline", out2);
    if (difflock::to_toml_string(wrapped2) != text2) finding("driveline round trip differs", text2);
  } catch (const difflock::InputError& e) {
    finding("written driveline is rejected", std::string(e.what()) + "\n" + text2);
  }
}
#endif

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    check(text);
  } catch (const difflock::InputError&) {
    // Rejected with a located message: the expected outcome for bad input.
  } catch (const std::exception& e) {
    finding("exception other than InputError", e.what());
  }
  return 0;
}
