//! Stack high-water mark: the stack below the boot frame is painted with a
//! pattern before the guidance runs, and at the end of the flight the
//! lowest word that no longer holds it marks the deepest the stack (main
//! code and SysTick's exception frames, which share it) ever reached.
//!
//! A painted word the program happened to write with the pattern itself
//! would hide that part of the depth; with a 32-bit pattern that is not a
//! float, a small integer or an address of this image, that is unlikely,
//! and it could only lower the figure by the words below it that were
//! never touched either.

use core::ptr::{read_volatile, write_volatile};

unsafe extern "C" {
    /// End of `.bss` (link.x): the stack's lowest possible address.
    static _ebss: u32;
    /// Top of RAM (link.x): the initial stack pointer.
    static _stack_top: u32;
}

/// What an untouched stack word holds.
const PATTERN: u32 = 0xC5A5_5A5C;

/// Bytes left unpainted below the caller's stack pointer: the caller's own
/// frame and whatever `paint` itself pushes.
const GUARD: usize = 256;

/// The stack's extent: (lowest address, top).
fn bounds() -> (usize, usize) {
    (
        (&raw const _ebss) as usize,
        (&raw const _stack_top) as usize,
    )
}

/// The stack pointer now.
fn sp() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer into a register; no memory, no flags.
    unsafe {
        core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags));
    }
    sp
}

/// Paints every stack word from the end of `.bss` up to [`GUARD`] bytes
/// below the current stack pointer. Call it once, early, from a shallow
/// frame (`controller_main`'s start).
pub fn paint() {
    let (low, _) = bounds();
    let high = sp().saturating_sub(GUARD) & !3;
    let mut at = (low + 3) & !3;
    while at < high {
        // SAFETY: `at` is word-aligned and lies between the end of `.bss`
        // and below the live part of the stack (GUARD bytes below this
        // frame's stack pointer), RAM nothing else owns yet; volatile, so
        // the stores are not elided.
        unsafe { write_volatile(at as *mut u32, PATTERN) };
        at += 4;
    }
}

/// Peak stack use since [`paint`], in bytes: the top of RAM minus the
/// lowest word that lost the pattern.
pub fn peak() -> usize {
    let (low, top) = bounds();
    let mut at = (low + 3) & !3;
    while at < top {
        // SAFETY: a word-aligned address in RAM between the end of `.bss`
        // and the top of the stack; reading it disturbs nothing.
        if unsafe { read_volatile(at as *const u32) } != PATTERN {
            break;
        }
        at += 4;
    }
    top.saturating_sub(at)
}

/// `stack-peak N\n` and a NUL in `buf`, for the semihosting console
/// (`cargo xtask pil` reads it back).
pub fn line(peak: usize, buf: &mut [u8; 40]) -> &[u8] {
    let mut digits = [b'0'; 20];
    let mut len = 0;
    let mut v = peak;
    for slot in digits.iter_mut().rev() {
        *slot = b'0' + (v % 10) as u8;
        len += 1;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    let number = digits.get(digits.len().saturating_sub(len)..).unwrap_or(&[]);
    let text = b"stack-peak ".iter().chain(number).chain(b"\n\0");
    let mut n = 0;
    for (o, &b) in buf.iter_mut().zip(text) {
        *o = b;
        n += 1;
    }
    buf.get(..n).unwrap_or(&[])
}
