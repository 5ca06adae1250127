/* Link script of the QEMU controller (embassy-style board crate: memory.x
 * holds the regions). Vector table first in CODE: the initial stack
 * pointer, then the handlers of src/rt.rs. The reset handler copies .data
 * from CODE and zeroes .bss with the symbols defined here.
 */
INCLUDE memory.x

ENTRY(reset);
EXTERN(VECTORS);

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

  /* panic = "abort": no unwinding tables. */
  /DISCARD/ :
  {
    *(.ARM.exidx .ARM.exidx.*)
    *(.ARM.extab .ARM.extab.*)
  }
}

_stack_top = ORIGIN(RAM) + LENGTH(RAM);
ASSERT(_stack_top - _ebss >= _min_stack, "qemu-controller: less than _min_stack (memory.x) left for the stack above .bss");
