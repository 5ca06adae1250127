//! The CMSDK APB watchdog of mps2-an500 (QEMU's `cmsdk-apb-watchdog` at
//! 0x4000_8000, clocked by the 25 MHz system clock): started at boot with a
//! [`TIMEOUT_MS`] period, fed while the controller waits for bytes and at
//! every solver iteration ([`feed`], the solvers' `Settings::on_iteration`).
//! Code that stops feeding it for one period raises its interrupt; for a
//! second one, it resets the system, and the image boots again (QEMU's
//! default watchdog action is a system reset). The board link sees a
//! controller that restarted: a boot heartbeat (uptime and counters from
//! 0), then answers numbered on from the `rx_next` of the plant's resent
//! state (`link::Sender::catch_up`), from a controller that resumed the
//! phase at the plant's arrival time (`guidance::Mpc::resume`).
//!
//! `hang=N` on the semihosting command line (`cargo xtask pil --hang-at N`)
//! stops the core inside the N-th solver iteration since power-on, once: a
//! test of this path. A word in the board's PSRAM, which neither the image
//! nor a reset touches, remembers that it hung, so the image that boots
//! after the reset flies on.

use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicU32, Ordering};

/// The watchdog's registers.
const BASE: usize = 0x4000_8000;
const LOAD: usize = BASE;
const CONTROL: usize = BASE + 0x008;
const INTCLR: usize = BASE + 0x00C;
const LOCK: usize = BASE + 0xC00;
/// `CONTROL`: interrupt enable (the first expiry) and reset enable (the
/// second).
const INTEN_RESEN: u32 = 0b11;
/// Written to `LOCK`, opens the other registers to writes; anything else
/// closes them.
const UNLOCK: u32 = 0x1ACC_E551;

/// The watchdog clock, Hz (mps2's system clock).
const CLOCK_HZ: u32 = 25_000_000;
/// One watchdog period, ms of QEMU's virtual time (under `-icount
/// shift=0`, 10⁸ instructions): the interrupt after one period without a
/// feed, the reset after two. The longest stretch between two feeds is
/// about one solver iteration: a guidance step of one solve took at most
/// 1.93 M instructions per iteration, setup included, over case B's
/// flight, 3.13 M over case D's (the launch solver; `cargo xtask pil
/// landing_n150 [--case d]`, `target/pil/<case>-steps.csv`, 2026-12-24),
/// a 32nd of the period.
pub const TIMEOUT_MS: u32 = 100;

/// PSRAM word that says the `hang=` test has hung once (a value the
/// PSRAM does not hold at power-on: QEMU starts it zeroed).
const HUNG_FLAG: usize = 0x6000_0000;
const HUNG: u32 = 0x4855_4E47;
/// PSRAM word that counts the boots since power-on (zero at power-on,
/// kept by a reset): [`count_boot`].
const BOOTS: usize = 0x6000_0004;

/// The solver iteration `hang=` names (0: none).
static HANG_AT: AtomicU32 = AtomicU32::new(0);
/// Solver iterations since boot.
static ITERATIONS: AtomicU32 = AtomicU32::new(0);

fn write(addr: usize, value: u32) {
    // SAFETY: `addr` is one of the watchdog's registers above, or the
    // PSRAM words `HUNG_FLAG` and `BOOTS` (plain RAM outside every section
    // of the image); MMIO and RAM shared with the next boot, so volatile; one
    // core, and only this module writes them.
    unsafe { write_volatile(addr as *mut u32, value) }
}

fn read(addr: usize) -> u32 {
    // SAFETY: as in `write`.
    unsafe { read_volatile(addr as *const u32) }
}

/// Starts the watchdog (and arms the `hang=N` test when `hang_at` is not
/// 0 and the image has not hung before).
pub fn start(hang_at: u32) {
    if read(HUNG_FLAG) != HUNG {
        HANG_AT.store(hang_at, Ordering::Relaxed);
    }
    write(LOCK, UNLOCK);
    write(LOAD, CLOCK_HZ / 1000 * TIMEOUT_MS);
    write(CONTROL, INTEN_RESEN);
    write(LOCK, 0);
}

/// Counts this boot in PSRAM; returns the boots since power-on, this one
/// included (1 unless a reset came before), for the heartbeats
/// (`link::Heartbeat::boots`).
pub fn count_boot() -> u32 {
    let boots = read(BOOTS).wrapping_add(1);
    write(BOOTS, boots);
    boots
}

/// Restarts the watchdog's period.
pub fn feed() {
    write(LOCK, UNLOCK);
    // clears the interrupt and reloads the counter
    write(INTCLR, 1);
    write(LOCK, 0);
}

/// `Settings::on_iteration` of the controller's solvers: feeds the
/// watchdog, and under the `hang=N` test stops the core at the N-th
/// iteration (once).
pub fn on_iteration(_: &generated_solver::ipm::Info<f64>) {
    feed();
    let k = ITERATIONS.fetch_add(1, Ordering::Relaxed).wrapping_add(1);
    if k == HANG_AT.load(Ordering::Relaxed) {
        write(HUNG_FLAG, HUNG);
        // A branch to itself, as a hung loop is: QEMU chains it at full
        // speed (`spin_loop`'s YIELD leaves QEMU's execution loop on every
        // pass, 65 s of wall time for the two periods).
        loop {
            core::sync::atomic::compiler_fence(Ordering::SeqCst);
        }
    }
}
