/* Teensy 4.1 (i.MX RT1062) memory for the size probe (`PROBE_MEMORY=teensy41`,
 * the default). The solver's storage goes to DTCM, FlexRAM configured
 * all-DTCM: 512 KiB, the largest single RAM region on the chip (OCRAM2 is
 * another 512 KiB). A solver that does not fit fails to link with
 * "section '.data' (or '.bss') will not fit in region 'RAM'".
 */
MEMORY
{
  /* 8 MiB chip; the last 64 KiB hold the Teensy's restore program. */
  FLASH (rx) : ORIGIN = 0x60000000, LENGTH = 7936K
  RAM (rw)   : ORIGIN = 0x20000000, LENGTH = 512K
}
