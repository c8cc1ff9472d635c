// Host only: the image's calibration (the generated source) against the JSON it was
// generated from. Prints nothing and exits 0 when calibration_to_json of the loaded
// calibration equals the file's canonical text byte for byte (every double is printed in
// its shortest exact form, so equal text is equal bits); else names the first difference.
//   difflock_cal_check calibration.json
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "difflock/control/calibration_json.hpp"
#include "embedded_calibration.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: difflock_cal_check calibration.json\n");
    return 2;
  }
  std::ifstream f(argv[1], std::ios::binary);
  const std::string expected{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  difflock::control::Calibration c;
  difflock_embedded::load_calibration(c);
  const std::string got = difflock::control::calibration_to_json(c);
  if (got == expected) return 0;
  std::size_t k = 0;
  while (k < got.size() && k < expected.size() && got[k] == expected[k])
    ++k;
  const std::size_t from = k > 80 ? k - 80 : 0;
  std::fprintf(stderr, "cal_check: %s: the generated calibration differs at byte %zu:\n%s\n",
               argv[1], k, got.substr(from, 160).c_str());
  return 1;
}
