//! Minimal Cortex-M7 runtime: the vector table, the reset handler (FPU on,
//! `.data` copied, `.bss` zeroed, then [`crate::controller_main`]) and the
//! exception handlers. Hand-rolled like `cortex-m-rt`'s, without its
//! dependencies, so the Debian toolchain builds it with `-Zbuild-std=core`.

use core::sync::atomic::{AtomicU32, Ordering};

/// One entry of the vector table after the initial stack pointer.
#[derive(Clone, Copy)]
#[repr(C)]
pub union Vector {
    handler: unsafe extern "C" fn() -> !,
    tick: extern "C" fn(),
    reserved: u32,
}

unsafe extern "C" {
    /// The reset handler, in the assembly below.
    fn reset() -> !;
}

/// Exceptions 1–15 (the stack pointer, entry 0, is the link script's
/// `LONG(_stack_top)`): reset, NMI, the faults, SVCall, PendSV, SysTick.
/// Every fault parks the core in [`fault`].
#[unsafe(link_section = ".vector_table")]
#[unsafe(no_mangle)]
pub static VECTORS: [Vector; 15] = [
    Vector { handler: reset },
    Vector { handler: fault }, // NMI
    Vector { handler: fault }, // HardFault
    Vector { handler: fault }, // MemManage
    Vector { handler: fault }, // BusFault
    Vector { handler: fault }, // UsageFault
    Vector { reserved: 0 },
    Vector { reserved: 0 },
    Vector { reserved: 0 },
    Vector { reserved: 0 },
    Vector { handler: fault }, // SVCall
    Vector { handler: fault }, // DebugMonitor
    Vector { reserved: 0 },
    Vector { handler: fault }, // PendSV
    Vector { tick: sys_tick },
];

// Reset: runs before any Rust code, so it may not touch the FPU until
// CPACR grants it (code built for the hard-float ABI uses d0–d15 for any
// f64, and even memcpy may use them).
core::arch::global_asm!(
    ".section .text.reset, \"ax\", %progbits",
    ".global reset",
    ".type reset, %function",
    ".thumb_func",
    "reset:",
    // CPACR (0xE000ED88): CP10 and CP11 full access (bits 20–23).
    "    ldr r0, =0xE000ED88",
    "    ldr r1, [r0]",
    "    orr r1, r1, #0x00F00000",
    "    str r1, [r0]",
    "    dsb",
    "    isb",
    // .data: copy the initial values from CODE.
    "    ldr r0, =_sdata",
    "    ldr r1, =_edata",
    "    ldr r2, =_sidata",
    "1:  cmp r0, r1",
    "    bhs 2f",
    "    ldr r3, [r2], #4",
    "    str r3, [r0], #4",
    "    b 1b",
    // .bss: zero it.
    "2:  ldr r0, =_sbss",
    "    ldr r1, =_ebss",
    "    movs r2, #0",
    "3:  cmp r0, r1",
    "    bhs 4f",
    "    str r2, [r0], #4",
    "    b 3b",
    "4:  bl controller_main",
    "5:  b 5b",
    ".ltorg",
    ".size reset, . - reset",
);

/// NMI, faults and unexpected exceptions: park the core (QEMU then runs
/// until the host's timeout stops it).
unsafe extern "C" fn fault() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// SysTick wraps since [`crate::timer::start`] (one per 2²⁴ ticks).
pub static SYSTICK_WRAPS: AtomicU32 = AtomicU32::new(0);

/// SysTick exception: counts a wrap of the 24-bit counter.
extern "C" fn sys_tick() {
    SYSTICK_WRAPS.fetch_add(1, Ordering::Relaxed);
}
