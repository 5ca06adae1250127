//! Minimal Cortex-M7 runtime: the vector table, the reset handler (FPU on,
//! `.data` copied, `.bss` zeroed, then [`crate::controller_main`]) and the
//! exception handlers. Hand-rolled like `cortex-m-rt`'s, without its
//! dependencies, so the Debian toolchain builds it with `-Zbuild-std=core`.

use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// One entry of the vector table after the initial stack pointer.
#[derive(Clone, Copy)]
#[repr(C)]
pub union Vector {
    handler: unsafe extern "C" fn() -> !,
    tick: unsafe extern "C" fn(),
    reserved: u32,
}

unsafe extern "C" {
    /// The reset handler, in the assembly below.
    fn reset() -> !;
    /// SysTick's entry, in the assembly below: hands [`sys_tick`] the
    /// exception frame.
    fn sys_tick_entry();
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
    Vector { tick: sys_tick_entry },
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

// SysTick: on entry sp points at the frame the core stacked (r0–r3, r12,
// lr, pc, xPSR, then the FP registers if they were live), since nothing has
// been pushed yet; pass it on.
core::arch::global_asm!(
    ".section .text.sys_tick_entry, \"ax\", %progbits",
    ".global sys_tick_entry",
    ".type sys_tick_entry, %function",
    ".thumb_func",
    "sys_tick_entry:",
    "    mov r0, sp",
    "    b {handler}",
    ".size sys_tick_entry, . - sys_tick_entry",
    handler = sym sys_tick,
);

/// NMI (the watchdog's first expiry), faults and unexpected exceptions:
/// park the core, unfed, until the watchdog's second expiry resets it
/// (`watchdog.rs`). Asleep (WFI: nothing else can preempt these handlers,
/// so nothing wakes it) rather than spinning: QEMU then lets the virtual
/// clock run on to the reset instead of emulating a loop for it, and
/// `spin_loop`'s YIELD would leave QEMU's execution loop on every pass.
unsafe extern "C" fn fault() -> ! {
    loop {
        wait_for_interrupt();
    }
}

/// Wait for interrupt.
fn wait_for_interrupt() {
    // SAFETY: WFI only halts the core until an interrupt or event is
    // pending; it touches no memory or register the program sees.
    unsafe { core::arch::asm!("wfi", options(nomem, nostack, preserves_flags)) }
}

/// SysTick wraps since [`crate::timer::start`] (one per reload + 1 ticks).
pub static SYSTICK_WRAPS: AtomicU32 = AtomicU32::new(0);

/// Whether each SysTick wrap sends the interrupted program counter on UART1
/// (`cargo xtask pil --profile`).
pub static SAMPLING: AtomicBool = AtomicBool::new(false);

/// SysTick exception: counts a wrap, and when [`SAMPLING`] sends the
/// program counter the core stacked in `frame` (its 7th word) on UART1,
/// little-endian: a statistical profile in instruction time.
extern "C" fn sys_tick(frame: *const u32) {
    SYSTICK_WRAPS.fetch_add(1, Ordering::Relaxed);
    if SAMPLING.load(Ordering::Relaxed) {
        // SAFETY: `frame` is the exception frame on the main stack
        // (`sys_tick_entry`), at least 8 words, word-aligned.
        let pc = unsafe { frame.add(6).read_volatile() };
        // SAFETY: UART1 is driven only here once sampling is on (main.rs
        // initialises it before setting SAMPLING and never touches it again).
        let mut uart = unsafe { crate::uart::Uart::new(crate::uart::UART1) };
        pc.to_le_bytes().iter().for_each(|&b| uart.write_byte(b));
    }
}
