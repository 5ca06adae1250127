//! Time on the emulated core: SysTick on the core clock (the DWT cycle
//! counter is started too, but QEMU reads it as zero).
//!
//! Under QEMU's `-icount shift=0` every instruction advances virtual time by
//! 1 ns and SysTick's core clock (25 MHz on mps2-an500) ticks once per 40 ns,
//! so ticks × 40 counts instructions with 40-instruction resolution
//! (DESIGN.md, "Toolchain facts"). That is an instruction count, not board
//! time: a real Cortex-M7 runs at a CPI that depends on the caches and the
//! dual-issue pairing.

use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicU32, Ordering};

use crate::rt::SYSTICK_WRAPS;

/// SysTick's reload value: ticks per wrap minus one.
static RELOAD: AtomicU32 = AtomicU32::new(WRAP_RELOAD);
/// The reload when nothing is sampled: the 24-bit counter's full range.
pub const WRAP_RELOAD: u32 = 0x00FF_FFFF;

const SYST_CSR: usize = 0xE000_E010;
const SYST_RVR: usize = 0xE000_E014;
const SYST_CVR: usize = 0xE000_E018;
const DEMCR: usize = 0xE000_EDFC;
const DWT_CTRL: usize = 0xE000_1000;
const DWT_CYCCNT: usize = 0xE000_1004;

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the System Control Space registers named
    // above (always present on a Cortex-M7, QEMU models SysTick and reads
    // the DWT as zero); MMIO, so volatile.
    unsafe { read_volatile(addr as *const u32) }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`; one core, and only this module writes them.
    unsafe { write_volatile(addr as *mut u32, value) }
}

/// Starts SysTick counting down from `reload` (at most 2²⁴ − 1, the
/// default [`WRAP_RELOAD`]; a smaller one makes its interrupt a sampling
/// clock) on the core clock, with its interrupt counting wraps, and tries to
/// start the DWT cycle counter.
pub fn start(reload: u32) {
    let reload = reload.clamp(1, WRAP_RELOAD);
    RELOAD.store(reload, Ordering::Relaxed);
    write(SYST_CSR, 0);
    write(SYST_RVR, reload);
    write(SYST_CVR, 0);
    // ENABLE | TICKINT | CLKSOURCE (core clock).
    write(SYST_CSR, 0b111);
    // TRCENA, then CYCCNTENA.
    write(DEMCR, read(DEMCR) | (1 << 24));
    write(DWT_CYCCNT, 0);
    write(DWT_CTRL, read(DWT_CTRL) | 1);
}

/// SysTick ticks since [`start`] (wraps included).
pub fn ticks() -> u64 {
    loop {
        let reload = RELOAD.load(Ordering::Relaxed);
        let before = SYSTICK_WRAPS.load(Ordering::Relaxed);
        let cvr = read(SYST_CVR) & WRAP_RELOAD;
        let after = SYSTICK_WRAPS.load(Ordering::Relaxed);
        if before == after {
            return u64::from(before) * (u64::from(reload) + 1) + u64::from(reload.saturating_sub(cvr));
        }
    }
}

/// The semihosting command line (`SYS_GET_CMDLINE`: QEMU's
/// `-semihosting-config arg=…`) in `buf`; its length, 0 without one.
pub fn command_line(buf: &mut [u8]) -> usize {
    let mut block = [buf.as_mut_ptr() as u32, buf.len().saturating_sub(1) as u32];
    let status: i32;
    // SAFETY: `bkpt 0xab` with r0 = SYS_GET_CMDLINE (0x15): QEMU writes at
    // most block[1] bytes and a NUL into `buf` (one byte is kept for the
    // NUL) and the length into block[1]; both outlive the call.
    unsafe {
        core::arch::asm!("bkpt 0xab", inout("r0") 0x15_u32 => status, in("r1") block.as_mut_ptr(), options(nostack));
    }
    if status == 0 {
        (block[1] as usize).min(buf.len())
    } else {
        0
    }
}

/// Ends QEMU with `code` through semihosting (`SYS_EXIT_EXTENDED`), which
/// `cargo xtask pil` enables (`-semihosting-config enable=on`).
pub fn exit(code: u32) -> ! {
    // ADP_Stopped_ApplicationExit and the exit code.
    let block = [0x2_0026_u32, code];
    // SAFETY: `bkpt 0xab` is the semihosting call; QEMU reads the two words
    // of `block`, which outlives the call, and ends the emulation.
    unsafe {
        core::arch::asm!("bkpt 0xab", in("r0") 0x20_u32, in("r1") block.as_ptr(), options(nostack));
    }
    loop {
        core::hint::spin_loop();
    }
}
