/* QEMU mps2-an500 (ARM's AN500 FPGA image for the MPS2 board: Cortex-M7,
 * 25 MHz), memory map of QEMU's hw/arm/mps2.c, checked with `info mtree`
 * on QEMU 7.2:
 *   0x0000_0000  4 MiB  ZBT SSRAM1   (code: vector table at 0, VTOR = 0;
 *                                     mirrored at 0x0040_0000)
 *   0x2000_0000  4 MiB  ZBT SSRAM2/3 (data, bss, stack; mirrored above)
 *   0x6000_0000 16 MiB  PSRAM        (unused but for two words of src/watchdog.rs that outlive a reset)
 * All of it is plain RAM for QEMU; `-kernel ELF` loads CODE (and the
 * initial values of .data) before reset. The two generated solvers'
 * storage (~0.5 MiB each) sits in RAM; the rest is stack.
 */
MEMORY
{
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rw)  : ORIGIN = 0x20000000, LENGTH = 4M
}

/* Least stack left above .bss, or the link fails. */
_min_stack = 256K;
