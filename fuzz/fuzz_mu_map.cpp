// libFuzzer target: the mu-map CSV reader (plant::load_friction_csv) and the lookup.
//
// The input is the CSV text, written to a scratch file because the reader takes a path.
// Findings: a crash or sanitizer report; any exception other than difflock::InputError;
// an accepted map whose distances are not strictly increasing or whose friction at any
// distance (inside, before, after the table, and between its rows) is not finite and within
// [0, 2] (the reader's range: peak friction of rubber on any road); a map hash that is not
// 16 hex digits.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "difflock/common/error.hpp"
#include "difflock/plant/road.hpp"

namespace {

[[noreturn]] void finding(const char* what, double d) {
  std::fprintf(stderr, "fuzz_mu_map finding: %s (d = %.17g)\n", what, d);
  std::abort();
}

const std::filesystem::path& scratch_file() {
  static const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                         ("difflock-fuzz-mu-" + std::to_string(getpid()) + ".csv");
  return p;
}

void check_map(const difflock::plant::FrictionMap& m) {
  if (m.d_m.size() != m.mu.size() || m.d_m.size() < 2) finding("inconsistent map size", 0.0);
  for (std::size_t i = 0; i + 1 < m.d_m.size(); ++i) {
    if (!(m.d_m[i + 1] > m.d_m[i])) finding("distances not strictly increasing", m.d_m[i]);
  }
  auto probe = [&](double d) {
    const double mu = m.mu_at(d);
    if (!std::isfinite(mu) || mu < 0.0 || mu > 2.0) finding("friction not finite in [0, 2]", d);
  };
  probe(m.d_m.front() - 1.0);
  probe(m.d_m.back() + 1.0);
  probe(-1e300);
  probe(1e300);
  for (std::size_t i = 0; i < m.d_m.size() && i < 64; ++i) {
    probe(m.d_m[i]);
    if (i + 1 < m.d_m.size()) probe(0.5 * m.d_m[i] + 0.5 * m.d_m[i + 1]);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream f(scratch_file(), std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  difflock::plant::FrictionMap left, right;
  try {
    const std::string hash = difflock::plant::load_friction_csv(scratch_file(), left, right);
    if (hash.size() != 16 || hash.find_first_not_of("0123456789abcdef") != std::string::npos) {
      finding("map hash is not 16 hex digits", 0.0);
    }
  } catch (const difflock::InputError&) {
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_mu_map finding: exception other than InputError: %s\n", e.what());
    std::abort();
  }
  check_map(left);
  check_map(right);
  return 0;
}
