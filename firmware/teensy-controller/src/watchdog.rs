//! The i.MX RT1062's WDOG1 on the controller board: started as the board
//! loop starts with its shortest time-out, [`TIMEOUT_MS`], fed on every
//! pass of the loop and at every solver iteration ([`on_iteration`], the
//! solvers' `Settings::on_iteration`). Guidance that stops for longer —
//! a hang, or a fault handler parking the core — resets the chip, which
//! boots the image again; the simulation board keeps flying its last
//! plan and resends the state, and the rebooted controller numbers its
//! frames on from that state's `rx_next` (`firmware::link::Sender::catch_up`)
//! and resumes the phase at the arrival time the plant flies
//! (`firmware::guidance::Mpc::resume`). `cargo xtask pil landing_n150
//! --hang-at N` tests the same path on the emulated controller (its
//! CMSDK watchdog, `firmware/qemu-controller/src/watchdog.rs`). Not yet
//! run on a board.
//!
//! The chip's other watchdog, RTWDOG (WDOG3), which runs out of reset
//! with a time-out of about 32 ms, is off before any of this:
//! `imxrt-rt`'s reset handler (0.1.8, `src/target.rs`) writes its unlock
//! key to CNT and clears CS\[EN\] as its first step, before the FlexRAM
//! setup and the copies to RAM. WDOG2 is never started.
//!
//! Registers (i.MX RT1060 reference manual, WDOG chapter; the field names
//! of `imxrt-ral`'s `wdog` module): WCR (control, 16 bits) at +0, WSR
//! (service) at +2, WMCR (power-down counter) at +8.

use core::mem::MaybeUninit;
use core::ptr::{read_volatile, write_volatile};

/// CCM_CCGR3, whose CG8 (bits 16–17) gates WDOG1's clock (on out of
/// reset; set again here, whatever the startup code did).
const CCM_CCGR3: usize = 0x400F_C074;
const CG8_ON: u32 = 0b11 << 16;

/// WDOG1's registers.
const BASE: usize = 0x400B_8000;
const WCR: usize = BASE;
const WSR: usize = BASE + 0x2;
const WMCR: usize = BASE + 0x8;

/// WCR: WDE (enable; write-once), SRS and WDA (1: no software reset, no
/// software WDOG_B assertion), WT (time-out (WT + 1) × 0.5 s) = 0. WDT
/// stays 0: the time-out resets the chip without driving the WDOG_B pad,
/// which the Teensy 4.1 does not wire.
const WCR_START: u16 = (1 << 2) | (1 << 4) | (1 << 5);

/// The time-out, ms: WDOG1's shortest. About one solver iteration is the
/// longest stretch between two feeds: at most 1.93 M instructions over
/// case B's flight on the emulated controller, 3.13 M over case D's (the
/// launch solver; `cargo xtask pil landing_n150 [--case d]`,
/// `target/pil/<case>-steps.csv`, 2026-12-24), 5.2 ms at 600 MHz and one
/// instruction per cycle, a 96th of the time-out.
pub const TIMEOUT_MS: u32 = 500;

fn write(addr: usize, value: u16) {
    // SAFETY: `addr` is one of WDOG1's 16-bit registers above; MMIO, so
    // volatile; one core, and only this module writes them.
    unsafe { write_volatile(addr as *mut u16, value) }
}

/// Starts WDOG1 (its clock gated on, and its power-down counter off,
/// which would otherwise assert WDOG_B 16 s after reset).
pub fn start() {
    // SAFETY: CCM_CCGR3 is a 32-bit CCM register; MMIO, so volatile; read
    // and written back with one more gate on, before any WDOG1 access.
    unsafe {
        let gates = read_volatile(CCM_CCGR3 as *const u32);
        write_volatile(CCM_CCGR3 as *mut u32, gates | CG8_ON);
    }
    write(WMCR, 0);
    write(WCR, WCR_START);
}

/// Restarts the time-out (the service sequence 0x5555, 0xAAAA).
pub fn feed() {
    write(WSR, 0x5555);
    write(WSR, 0xAAAA);
}

/// `Settings::on_iteration` of the controller's solvers: feeds WDOG1.
pub fn on_iteration(_: &generated_solver::ipm::Info<f64>) {
    feed();
}

/// Says that [`BOOTS`] holds a count (anything else: power-on garbage).
const BOOTS_MAGIC: u32 = 0xB007_C047;

/// The boot count and [`BOOTS_MAGIC`], in `.uninit` (OCRAM, after
/// `.bss`): neither the startup code nor a watchdog reset, which keeps
/// the chip powered, clears it; power-on leaves garbage there.
#[unsafe(link_section = ".uninit.boots")]
static mut BOOTS: MaybeUninit<[u32; 2]> = MaybeUninit::uninit();

/// Counts this boot; returns the boots since power-on, this one included
/// (1 unless a reset came before, or the count was lost), for the
/// heartbeats (`firmware::link::Heartbeat::boots`). Not yet run on a
/// board: if the boot ROM used that OCRAM, the count would read 1 after
/// every reset (the plant still sees a restart by the uptime and counts).
pub fn count_boot() -> u32 {
    let words = (&raw mut BOOTS).cast::<u32>();
    let (magic, count): (u32, u32);
    // SAFETY: two aligned u32 of this module's own static, touched only
    // here, once per boot, on one core. Read by inline assembly: the
    // words are whatever the last boot (or power-on) left, uninitialised
    // to Rust, and the loads' results are plain values whatever the bits.
    unsafe {
        core::arch::asm!(
            "ldr {m}, [{p}]",
            "ldr {c}, [{p}, #4]",
            m = out(reg) magic,
            c = out(reg) count,
            p = in(reg) words,
            options(nostack, preserves_flags, readonly),
        );
    }
    let boots = if magic == BOOTS_MAGIC {
        count.wrapping_add(1).max(1)
    } else {
        1
    };
    // SAFETY: as above; volatile, so the next boot finds them stored.
    unsafe {
        write_volatile(words, BOOTS_MAGIC);
        write_volatile(words.wrapping_add(1), boots);
    }
    boots
}
