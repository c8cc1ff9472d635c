// The replay's platform on the host (platform.hpp): stdio files named on the command line,
//   difflock_ecu_replay INPUTS OUTPUTS
// and no clock (the host's cost is not what this program measures).
#include <cstdio>

#include "platform.hpp"

namespace difflock_embedded::platform {

namespace {
std::FILE* in = nullptr;
std::FILE* out = nullptr;
}  // namespace

bool open(int argc, char** argv) noexcept {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s INPUTS OUTPUTS\n", argc > 0 ? argv[0] : "replay");
    return false;
  }
  in = std::fopen(argv[1], "rb");
  out = std::fopen(argv[2], "wb");
  return in != nullptr && out != nullptr;
}

bool read_input(unsigned char* record, std::size_t bytes) noexcept {
  return std::fread(record, 1, bytes, in) == bytes;
}

bool write_output(const unsigned char* record, std::size_t bytes) noexcept {
  return std::fwrite(record, 1, bytes, out) == bytes;
}

void write_cost(std::uint32_t) noexcept {}

void close() noexcept {
  if (in != nullptr) std::fclose(in);
  if (out != nullptr && std::fclose(out) != 0) std::fprintf(stderr, "replay: write failed\n");
}

void print(const char* line) noexcept {
  std::fputs(line, stdout);
}

void start_clock() noexcept {}
std::uint32_t now() noexcept {
  return 0;
}

}  // namespace difflock_embedded::platform
