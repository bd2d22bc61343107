/* Memory layout of the target: QEMU's MPS2-AN386 (Cortex-M4F).
 *
 * The board has 4 MiB of code memory at 0x0000_0000 and 4 MiB of RAM at
 * 0x2000_0000; a real part is far smaller, so the firmware is budgeted as if
 * flash were 256 KiB and RAM 64 KiB. A model of n support vectors takes about
 * 20·n bytes of flash (the paper's 4476 SVs: ~90 KiB). To link a larger model,
 * set SVRL_FLASH_KIB at build time (build.rs rewrites the FLASH length).
 * The stack starts at the top of RAM and grows down towards .bss. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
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
