/* Memory layout of QEMU's `microbit` machine: an nRF51822 (Cortex-M0,
 * ARMv6-M), 256 KiB of flash at 0x0000_0000 and 16 KiB of SRAM at
 * 0x2000_0000 (QEMU 7.2's `info mtree -f`). build.rs uses this file instead
 * of memory.x when building for thumbv6m-none-eabi. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 16K
}

/* The embedded model file gets its own output section in flash, right after
 * .rodata, so that `llvm-size -A` reports code (.text + .rodata) and model
 * (.svrl_model) separately. */
SECTIONS
{
  .svrl_model : ALIGN(4)
  {
    KEEP(*(.svrl_model .svrl_model.*));
  } > FLASH
} INSERT AFTER .rodata;
