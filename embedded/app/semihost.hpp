#pragma once
// Arm semihosting (the debugger's, here QEMU's, console and files for the target program):
// the few operations the replay needs, each one `bkpt 0xab` with the operation in r0 and
// its argument block in r1 (Arm's "Semihosting for AArch32 and AArch64", version 2).
// QEMU serves them with -semihosting-config enable=on,target=native: paths are relative to
// QEMU's working directory.
#include <cstddef>

namespace difflock_embedded::semihost {

/// Opens `path` for binary reading (write = false) or writing (truncating); -1 on failure.
int open(const char* path, bool write) noexcept;
/// Reads up to `bytes`; returns how many were read (0 at the end of the file or on error).
std::size_t read(int fd, void* buffer, std::size_t bytes) noexcept;
/// Writes all `bytes`; false on failure.
bool write(int fd, const void* buffer, std::size_t bytes) noexcept;
void close(int fd) noexcept;
/// A NUL-terminated text to the console.
void print(const char* text) noexcept;
/// Ends the program (QEMU exits with `status`).
[[noreturn]] void exit(int status) noexcept;

}  // namespace difflock_embedded::semihost
