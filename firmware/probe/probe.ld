/* Link script of the size probe.
 *
 * The probe is measured, never run, so there is no boot header or vector
 * table: code and constants go to flash, the solver's storage to RAM. The
 * regions come from memory.x, which build.rs copies from memory-teensy41.x
 * (default) or memory-unbounded.x (`PROBE_MEMORY`).
 */
INCLUDE memory.x

ENTRY(probe_main)

SECTIONS
{
  .text : ALIGN(4)
  {
    *(.text .text.*)
  } > FLASH

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.*)
  } > FLASH

  .data : ALIGN(8)
  {
    *(.data .data.*)
  } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(8)
  {
    *(.bss .bss.*)
    *(COMMON)
  } > RAM

  /* panic = "abort": no unwinding tables. */
  /DISCARD/ :
  {
    *(.ARM.exidx .ARM.exidx.*)
    *(.ARM.extab .ARM.extab.*)
  }
}
