/* `PROBE_MEMORY=unbounded`: regions no solver overflows, so a probe that does
 * not fit the Teensy 4.1 still links and can be measured. Same addresses as
 * memory-teensy41.x; never a real board.
 */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x60000000, LENGTH = 256M
  RAM (rw)   : ORIGIN = 0x20000000, LENGTH = 256M
}
