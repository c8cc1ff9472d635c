// Semihosting calls (semihost.hpp). No newlib I/O: nothing here reaches malloc or a file
// table.
#include "semihost.hpp"

#include <cstdint>
#include <cstring>

namespace difflock_embedded::semihost {

namespace {

// Operation numbers of the semihosting specification.
constexpr int kSysOpen = 0x01;
constexpr int kSysClose = 0x02;
constexpr int kSysWrite0 = 0x04;
constexpr int kSysWrite = 0x05;
constexpr int kSysRead = 0x06;
constexpr int kSysExit = 0x18;
constexpr int kSysExitExtended = 0x20;
constexpr std::uintptr_t kApplicationExit = 0x20026;  // ADP_Stopped_ApplicationExit
// fopen-style modes of SYS_OPEN: 1 = "rb", 5 = "wb".
constexpr std::uintptr_t kModeReadBinary = 1;
constexpr std::uintptr_t kModeWriteBinary = 5;

std::uintptr_t call(int operation, const void* argument) noexcept {
  register std::uintptr_t r0 asm("r0") = static_cast<std::uintptr_t>(operation);
  register const void* r1 asm("r1") = argument;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

std::uintptr_t word(const void* p) noexcept {
  return reinterpret_cast<std::uintptr_t>(p);
}

}  // namespace

int open(const char* path, bool write) noexcept {
  const std::uintptr_t block[3] = {word(path), write ? kModeWriteBinary : kModeReadBinary,
                                   std::strlen(path)};
  return static_cast<int>(call(kSysOpen, block));
}

std::size_t read(int fd, void* buffer, std::size_t bytes) noexcept {
  const std::uintptr_t block[3] = {static_cast<std::uintptr_t>(fd), word(buffer), bytes};
  const std::uintptr_t not_read = call(kSysRead, block);  // the count NOT read
  return not_read <= bytes ? bytes - not_read : 0;
}

bool write(int fd, const void* buffer, std::size_t bytes) noexcept {
  const std::uintptr_t block[3] = {static_cast<std::uintptr_t>(fd), word(buffer), bytes};
  return call(kSysWrite, block) == 0;  // the count NOT written
}

void close(int fd) noexcept {
  const std::uintptr_t block[1] = {static_cast<std::uintptr_t>(fd)};
  (void)call(kSysClose, block);
}

void print(const char* text) noexcept {
  (void)call(kSysWrite0, text);
}

void exit(int status) noexcept {
  const std::uintptr_t block[2] = {kApplicationExit, static_cast<std::uintptr_t>(status)};
  (void)call(kSysExitExtended, block);
  // A host without the extended call: the plain exit (status 0 for an application exit).
  (void)call(kSysExit, reinterpret_cast<const void*>(kApplicationExit));
  for (;;) {
  }
}

}  // namespace difflock_embedded::semihost
