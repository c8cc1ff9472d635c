// The replay's platform on the Cortex-M7 under QEMU (platform.hpp): semihosting files and
// console, and SysTick as the clock.
//
// SysTick counts down from 0xFFFFFF at the core clock (CLKSOURCE = 1). QEMU's mps2-an500
// drives it at the board's 25 MHz system clock, from QEMU's virtual time; with
// `-icount shift=S` every guest instruction advances virtual time by 2^S ns, so a count is
// 40 / 2^S instructions (scripts/embedded.sh runs shift=6: 1.6 counts per instruction). These
// are instructions, not Cortex-M7 cycles (QEMU models no pipeline, cache or wait states).
#include <cstdint>

#include "platform.hpp"
#include "semihost.hpp"

namespace difflock_embedded::platform {

namespace {
int in_fd = -1, out_fd = -1, cost_fd = -1;

volatile std::uint32_t& reg(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}
constexpr std::uintptr_t kSystCsr = 0xE000E010u, kSystRvr = 0xE000E014u, kSystCvr = 0xE000E018u;
}  // namespace

bool open(int, char**) noexcept {
  in_fd = semihost::open("inputs.bin", false);
  out_fd = semihost::open("outputs_target.bin", true);
  cost_fd = semihost::open("cost_target.bin", true);
  return in_fd >= 0 && out_fd >= 0 && cost_fd >= 0;
}

bool read_input(unsigned char* record, std::size_t bytes) noexcept {
  return semihost::read(in_fd, record, bytes) == bytes;
}

bool write_output(const unsigned char* record, std::size_t bytes) noexcept {
  return semihost::write(out_fd, record, bytes);
}

void write_cost(std::uint32_t counts) noexcept {
  (void)semihost::write(cost_fd, &counts, 4);
}

void close() noexcept {
  semihost::close(in_fd);
  semihost::close(out_fd);
  semihost::close(cost_fd);
}

void print(const char* line) noexcept {
  semihost::print(line);
}

void start_clock() noexcept {
  reg(kSystCsr) = 0;
  reg(kSystRvr) = 0x00FFFFFFu;
  reg(kSystCvr) = 0;               // any write clears the counter; it reloads on the next clock
  reg(kSystCsr) = (1u << 2) | 1u;  // core clock, enabled, no interrupt
}

std::uint32_t now() noexcept {
  return reg(kSystCvr);
}

}  // namespace difflock_embedded::platform
