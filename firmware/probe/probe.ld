/* Link script of the size probe: Teensy 4.1 (i.MX RT1062) memory.
 *
 * The probe is measured, never run, so there is no boot header or vector
 * table: code and constants go to the QSPI flash, the solver's storage to
 * DTCM (FlexRAM configured all-DTCM: 512 KiB). A solver whose storage does not
 * fit fails to link with "section '.bss' will not fit in region 'DTCM'".
 */
MEMORY
{
  /* 8 MiB chip, the last 64 KiB hold the Teensy's restore program. */
  FLASH (rx) : ORIGIN = 0x60000000, LENGTH = 7936K
  DTCM (rw)  : ORIGIN = 0x20000000, LENGTH = 512K
}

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
  } > DTCM AT > FLASH

  .bss (NOLOAD) : ALIGN(8)
  {
    *(.bss .bss.*)
    *(COMMON)
  } > DTCM

  /* panic = "abort": no unwinding tables. */
  /DISCARD/ :
  {
    *(.ARM.exidx .ARM.exidx.*)
    *(.ARM.extab .ARM.extab.*)
  }
}
