#pragma once
// What the replay program (main.cpp) needs from where it runs: the record files, a console
// line, the exit, and on the target a cycle-free instruction clock. platform_target.cpp
// (Cortex-M7 under QEMU: semihosting, SysTick) and platform_host.cpp (stdio) implement it.
#include <cstddef>
#include <cstdint>

namespace difflock_embedded::platform {

/// Opens the input records for reading and the output (and, on the target, the per-tick
/// cost) records for writing. The target uses fixed names in QEMU's working directory
/// (inputs.bin, outputs_target.bin, cost_target.bin); the host takes them from argv.
bool open(int argc, char** argv) noexcept;
/// One record of exactly `bytes`; false at the end of the input.
bool read_input(unsigned char* record, std::size_t bytes) noexcept;
bool write_output(const unsigned char* record, std::size_t bytes) noexcept;
/// The target's clock count around one tick (0 on the host); see platform_target.cpp.
void write_cost(std::uint32_t counts) noexcept;
void close() noexcept;
void print(const char* line) noexcept;

/// Starts the clock read by now() (target: SysTick free-running from the core clock).
void start_clock() noexcept;
/// A free-running down-counter of the clock (target: SysTick's 24 bits; host: 0).
std::uint32_t now() noexcept;

}  // namespace difflock_embedded::platform
