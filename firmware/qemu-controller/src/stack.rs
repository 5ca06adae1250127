//! Stack high-water mark, for the controller boards (this file is the
//! emulated controller's; `teensy-controller` includes it by path): the
//! stack below the boot frame is painted with a pattern before the
//! guidance runs, and the lowest word that no longer holds it marks the
//! deepest the stack (main code and the exception frames, which share it)
//! has reached. The boards send it in their heartbeats
//! (`link::Heartbeat::stack_peak`).
//!
//! A painted word the program happened to write with the pattern itself
//! would hide that part of the depth; with a 32-bit pattern that is not a
//! float, a small integer or an address of these images, that is unlikely,
//! and it could only lower the figure by the words below it that were
//! never touched either.

use core::ptr::{read_volatile, write_volatile};

/// What an untouched stack word holds.
const PATTERN: u32 = 0xC5A5_5A5C;

/// Bytes left unpainted below the caller's stack pointer: the caller's own
/// frame and whatever `paint` itself pushes.
const GUARD: usize = 256;

/// The stack pointer now.
fn sp() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer into a register; no memory, no flags.
    unsafe {
        core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags));
    }
    sp
}

/// Paints every stack word from `low`, the stack's lowest address, up to
/// [`GUARD`] bytes below the current stack pointer. Call it once, early,
/// from a shallow frame (the board's entry point).
pub fn paint(low: usize) {
    let high = sp().saturating_sub(GUARD) & !3;
    let mut at = low.saturating_add(3) & !3;
    while at < high {
        // SAFETY: `at` is word-aligned and lies between the stack's lowest
        // address and GUARD bytes below this frame's stack pointer: stack
        // RAM no frame uses yet; volatile, so the stores are not elided.
        unsafe { write_volatile(at as *mut u32, PATTERN) };
        at += 4;
    }
}

/// Peak use since [`paint`] of the stack from `low` to `top` (its initial
/// stack pointer), bytes: `top` minus the lowest word that lost the
/// pattern.
pub fn peak(low: usize, top: usize) -> u32 {
    let mut at = low.saturating_add(3) & !3;
    while at < top {
        // SAFETY: a word-aligned address of the stack's RAM, between its
        // lowest address and its top; reading it disturbs nothing.
        if unsafe { read_volatile(at as *const u32) } != PATTERN {
            break;
        }
        at += 4;
    }
    u32::try_from(top.saturating_sub(at)).unwrap_or(u32::MAX)
}
