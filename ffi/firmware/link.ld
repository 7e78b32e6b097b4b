/* The C firmware of misalloc's C API on QEMU's mps2-an386 (Cortex-M4F):
   code in SSRAM1 at 0x0000_0000 (where the vector table is), data and stack
   in SSRAM2/3 at 0x2000_0000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset_handler)

_stack_top = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text .text.*) *(.rodata .rodata.*) } > FLASH
  .ARM.exidx : { *(.ARM.exidx .ARM.exidx.*) } > FLASH
  _data_load = LOADADDR(.data);
  .data : { _data_start = .; *(.data .data.*) . = ALIGN(8); _data_end = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { _bss_start = .; *(.bss .bss.* COMMON) . = ALIGN(8); _bss_end = .; } > RAM
  /* No heap: nothing may call malloc (newlib's would need _sbrk, which is not defined). */
}
