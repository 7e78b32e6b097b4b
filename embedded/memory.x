/* QEMU mps2-an386 (ARM MPS2 FPGA board, AN386 image, Cortex-M4):
   code memory (ZBT SSRAM1) 4 MiB at 0x0000_0000, where the vector table is;
   SRAM (ZBT SSRAM2/3) 4 MiB at 0x2000_0000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
