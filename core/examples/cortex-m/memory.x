/* Memory of the target. QEMU's MPS2-AN386 has 4 MiB of code memory at 0 and
 * 4 MiB of RAM at 0x2000_0000; budgeted here as a real part: 256 KiB flash,
 * 64 KiB RAM. Put your part's figures here (its datasheet or its HAL's
 * memory.x). The model takes about 20 bytes of flash per support vector. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
