// The replay program: the ECU core (difflock::ecu) with the image's calibration
// (embedded_calibration.hpp), fed the recorded inputs one tick at a time; it writes every
// tick's outputs and diagnostics (embedded/pil_record.hpp) and, on the target, the clock
// count of each Ecu::tick and the tick's stack depth. The same source runs on the
// Cortex-M7 under QEMU and on the host (platform.hpp); scripts/embedded.sh compares them.
//
// Stack depth (target only): before each tick the 8 KiB below the caller's stack pointer
// are painted with a pattern; after it, the lowest overwritten word gives the depth the tick
// reached (the tick and everything it calls; nothing else runs: no interrupt is enabled).
#include <cstddef>
#include <cstdint>
#include <new>

#include "difflock/control/ecu.hpp"
#include "embedded_calibration.hpp"
#include "pil_record.hpp"
#include "platform.hpp"

namespace {

namespace dc = difflock::control;
namespace pil = difflock::pil;
namespace platform = difflock_embedded::platform;

// The ECU lives here for the life of the program (static storage, never destroyed).
alignas(dc::Ecu) unsigned char ecu_storage[sizeof(dc::Ecu)];

// The Calibration is built on the start-up stack and copied into the Ecu (which keeps its
// own copy); noinline, so that its frame is gone before the ticks are measured.
[[gnu::noinline]] dc::Ecu* construct_ecu() noexcept {
  dc::Calibration calibration;
  difflock_embedded::load_calibration(calibration);
  return new (ecu_storage) dc::Ecu(calibration);
}

/// A console line built without printf (newlib's stdio would bring its allocator).
class Line {
 public:
  Line& text(const char* s) noexcept {
    while (*s != '\0' && n_ + 1 < sizeof buf_)
      buf_[n_++] = *s++;
    buf_[n_] = '\0';
    return *this;
  }
  Line& number(std::uint32_t x) noexcept {
    char digits[12];
    int k = 0;
    do {
      digits[k++] = static_cast<char>('0' + x % 10);
      x /= 10;
    } while (x != 0);
    while (k > 0 && n_ + 1 < sizeof buf_)
      buf_[n_++] = digits[--k];
    buf_[n_] = '\0';
    return *this;
  }
  const char* str() const noexcept { return buf_; }

 private:
  char buf_[160] = {};
  std::size_t n_ = 0;
};

#ifdef DIFFLOCK_EMBEDDED_TARGET
extern "C" std::uint32_t __stack_limit[];
constexpr std::uint32_t kPaint = 0x5AA5C33Cu;
constexpr std::size_t kPaintWords = 2048;  // 8 KiB

[[gnu::always_inline]] inline std::uintptr_t stack_pointer() noexcept {
  std::uintptr_t sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  dc::Ecu& ecu = *construct_ecu();
  if (!platform::open(argc, argv)) {
    platform::print("difflock-ecu: cannot open the record files\n");
    return 2;
  }
  ecu.reset();  // as the simulator does before its first tick
  platform::start_clock();
  // The cost of the two clock reads themselves, subtracted by the script.
  const std::uint32_t c0 = platform::now();
  const std::uint32_t c1 = platform::now();
  const std::uint32_t clock_overhead = (c0 - c1) & 0x00FFFFFFu;
  // A loop of a known instruction count (2 + 2 x 1000), timed like a tick: the script
  // checks the clock's counts per instruction against it.
  std::uint32_t clock_check = 0;
#ifdef DIFFLOCK_EMBEDDED_TARGET
  {
    const std::uint32_t k0 = platform::now();
    std::uint32_t n;
    asm volatile(
        "movs %0, #250\n\tlsls %0, %0, #2\n"  // 1000, in two instructions
        "1:\n\tsubs %0, %0, #1\n\tbne 1b"
        : "=&l"(n)
        :
        : "cc");
    const std::uint32_t k1 = platform::now();
    clock_check = (k0 - k1) & 0x00FFFFFFu;
  }
#endif

  unsigned char irec[pil::kInputBytes];
  unsigned char orec[pil::kOutputBytes];
  std::uint32_t ticks = 0;
  std::uint32_t max_stack_bytes = 0;
  while (platform::read_input(irec, sizeof irec)) {
    const dc::EcuInput in = pil::decode_input(irec);
    dc::EcuOutput out;
#ifdef DIFFLOCK_EMBEDDED_TARGET
    volatile std::uint32_t* const low =
        reinterpret_cast<volatile std::uint32_t*>(stack_pointer()) - kPaintWords;
    if (low < __stack_limit) {
      platform::print("difflock-ecu: the paint window leaves the stack region\n");
      return 3;
    }
    for (std::size_t k = 0; k < kPaintWords; ++k)
      low[k] = kPaint;
#endif
    const std::uint32_t t0 = platform::now();
    ecu.tick(in, out);
    const std::uint32_t t1 = platform::now();
#ifdef DIFFLOCK_EMBEDDED_TARGET
    std::size_t untouched = 0;
    while (untouched < kPaintWords && low[untouched] == kPaint)
      ++untouched;
    if (untouched == 0) {
      platform::print("difflock-ecu: the tick used the whole 8 KiB paint window\n");
      return 3;
    }
    const auto depth = static_cast<std::uint32_t>((kPaintWords - untouched) * 4);
    if (depth > max_stack_bytes) max_stack_bytes = depth;
#endif
    platform::write_cost((t0 - t1) & 0x00FFFFFFu);
    pil::encode_output(out, ecu.diagnostics(), orec);
    if (!platform::write_output(orec, sizeof orec)) {
      platform::print("difflock-ecu: cannot write the outputs\n");
      return 2;
    }
    ++ticks;
  }
  platform::close();
  Line line;
  line.text("difflock-ecu: ")
      .text(difflock_embedded::calibration_name())
      .text(": ticks ")
      .number(ticks)
      .text(" stack_bytes ")
      .number(max_stack_bytes)
      .text(" clock_overhead ")
      .number(clock_overhead)
      .text(" clock_check_2002_instructions ")
      .number(clock_check)
      .text("\n");
  platform::print(line.str());
  return 0;
}
