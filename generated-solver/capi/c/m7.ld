/* Link script of check.c on QEMU's mps2-an500 (see m7.c): the memory map
 * of firmware/qemu-controller/memory.x (CODE: 4 MiB at 0, RAM: 4 MiB at
 * 0x2000_0000), the vector table first in CODE. */
MEMORY
{
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rw)  : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset);

SECTIONS
{
  .vector_table ORIGIN(CODE) :
  {
    LONG(_stack_top);
    KEEP(*(.vector_table));
  } > CODE

  .text : ALIGN(4)
  {
    *(.text .text.*)
  } > CODE

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.*)
  } > CODE

  .data : ALIGN(8)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(8);
    _edata = .;
  } > RAM AT > CODE
  _sidata = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    _ebss = .;
  } > RAM

  /DISCARD/ :
  {
    *(.ARM.exidx .ARM.exidx.*)
    *(.ARM.extab .ARM.extab.*)
  }
}

_stack_top = ORIGIN(RAM) + LENGTH(RAM);
ASSERT(_stack_top - _ebss >= 256K, "check.c: less than 256 KiB left for the stack above .bss");
