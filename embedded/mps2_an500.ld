/* Linker script of the ECU image for the Arm MPS2 board with the AN500 FPGA image
 * (Cortex-M7), as QEMU's mps2-an500 machine maps it (`info mtree` of qemu-system-arm 7.2):
 *   0x00000000..0x003fffff  ZBT SSRAM1, 4 MiB: the code memory. The board loads the image
 *                           there; this script treats it as the ECU's flash (read-only:
 *                           .text, .rodata, the initial values of .data).
 *   0x20000000..0x203fffff  ZBT SSRAM2&3, 4 MiB: the data memory (.data, .bss, the stack).
 * The vector table is at 0 (VTOR's reset value); the core reads the initial stack pointer
 * and the reset handler from it. Footprint (scripts/embedded.sh): flash = .text + .rodata
 * (+ .data's initial values), RAM = .data + .bss; the stack is the separate .stack region.
 */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The stack: one region below the top of the data area. 160 KiB holds the start-up (the
 * Calibration is built on it: about 8.4 KiB for the thesis controllers, about 90 KiB since
 * the Calibration carries mpc_act's fixed 20-tick horizon storage, issue 16) and the tick
 * (measured by stack painting). */
__stack_size = 160K;

ENTRY(Reset_Handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text .text.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    KEEP(*(.init))
    KEEP(*(.fini))
  } > FLASH

  .rodata :
  {
    . = ALIGN(8);
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  /* Unwind tables: the core is built without exceptions, but libgcc's helpers carry them. */
  .ARM.exidx :
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .data :
  {
    . = ALIGN(8);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(8);
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_limit = .;
    . = . + __stack_size;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM
}
