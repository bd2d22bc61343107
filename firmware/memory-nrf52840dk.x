/* Memory layout of the nRF52840-DK's nRF52840 (Cortex-M4F, probe-rs chip
 * `nRF52840_xxAA`): 1 MiB of flash at 0x0000_0000 and 256 KiB of RAM at
 * 0x2000_0000 (nRF52840 Product Specification, memory map), without a
 * SoftDevice (the image starts at 0; with one, move FLASH and RAM past it).
 * The stack starts at the top of RAM and grows down towards .bss. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 256K
}

/* The embedded model file in its own output section (see memory-mps2.x). */
SECTIONS
{
  .svrl_model : ALIGN(4)
  {
    KEEP(*(.svrl_model .svrl_model.*));
  } > FLASH
} INSERT AFTER .rodata;
