// Start-up code of the ECU image on the Cortex-M7 (MPS2-AN500, mps2_an500.ld): the vector
// table, the reset handler (FPU on, .data copied from flash, .bss zeroed, static
// constructors) and the fault handlers. No C library start-up (-nostartfiles): nothing runs
// before Reset_Handler.
#include <cstdint>

#include "semihost.hpp"

extern "C" {
// From the linker script.
extern std::uint32_t __data_load[], __data_start[], __data_end[];
extern std::uint32_t __bss_start[], __bss_end[];
extern std::uint32_t __stack_top[];
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

int main(int argc, char** argv);
[[noreturn]] void Reset_Handler();
[[noreturn]] void Fault_Handler();
}

namespace {

using Handler = void (*)();

/// The Cortex-M7's system exceptions; no interrupt is enabled, so none follow. NMI,
/// HardFault, MemManage, BusFault, UsageFault and the unexpected ones end the program.
__attribute__((section(".isr_vector"), used)) const Handler kVectors[16] = {
    reinterpret_cast<Handler>(__stack_top),  // initial main stack pointer
    Reset_Handler,
    Fault_Handler,  // NMI
    Fault_Handler,  // HardFault
    Fault_Handler,  // MemManage
    Fault_Handler,  // BusFault
    Fault_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,        // reserved
    Fault_Handler,  // SVCall
    Fault_Handler,  // DebugMonitor
    nullptr,        // reserved
    Fault_Handler,  // PendSV
    Fault_Handler,  // SysTick (its interrupt stays disabled: the counter is only read)
};

}  // namespace

extern "C" void Reset_Handler() {
  // CP10 and CP11 (the FPU) full access in CPACR before any floating-point instruction;
  // the barriers make the change visible to the instructions that follow.
  volatile std::uint32_t* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  asm volatile("dsb\n\tisb" ::: "memory");

  // Word loops through volatile pointers: the compiler must not turn them into calls of
  // memcpy/memset before .data and .bss exist.
  volatile std::uint32_t* src = __data_load;
  for (volatile std::uint32_t* dst = __data_start; dst < __data_end;)
    *dst++ = *src++;
  for (volatile std::uint32_t* dst = __bss_start; dst < __bss_end;)
    *dst++ = 0;
  for (auto* ctor = __init_array_start; ctor < __init_array_end; ++ctor)
    (*ctor)();

    // ISO C++ forbids calling main; a C run-time's start-up does exactly this, so the
    // pedantic warning is silenced for this one call.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
  const int status = main(0, nullptr);
#pragma GCC diagnostic pop
  difflock_embedded::semihost::exit(status);
}

extern "C" void Fault_Handler() {
  difflock_embedded::semihost::print("difflock-ecu: fault exception\n");
  difflock_embedded::semihost::exit(3);
}
