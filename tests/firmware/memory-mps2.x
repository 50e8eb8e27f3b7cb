/* QEMU mps2-an386 (Cortex-M4): code in ZBT SSRAM1 at 0x0, data in ZBT SSRAM2/3 at 0x20000000.
   The regions are the board's; the footprint that matters is what `lawer-firmware` uses of
   them (see docs/firmware.md). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
