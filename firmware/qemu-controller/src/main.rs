//! Emulated controller for QEMU's `mps2-an500` (Cortex-M7 with FPU, 25 MHz,
//! CMSDK UART0): the controller board's guidance loop
//! ([`firmware::controller::Server`]: the MPC of the host simulations with
//! the generated landing and launch solvers, [`firmware::guidance::Generated`])
//! behind the framed board link on the serial port. Every guidance step and
//! every solve is timed in SysTick ticks, which under `-icount shift=0` are
//! instruction counts (× 40), and the counts travel in the step's `Answer`.
//!
//! Processor in the loop, phase 2: `cargo xtask pil` runs the plant on the
//! host and flies the case through this image. Missions (the upper nibble of
//! a BEGIN state's flags): 0 case B, 1 case C (landings), 2 case D, 3 case E
//! (launch, coast and landing; the BEGIN state's phase picks the leg), all
//! time-to-go, 1 s period, 95 % throttle, vacuum guidance — `cargo xtask
//! sim`'s defaults.
//! At boot the image sends a heartbeat, then one every 250 ms of
//! instruction time between steps, as the Teensy controller does (a plant
//! that restarted learns from it the sequence number to use); a heartbeat
//! from the host makes it answer with its final heartbeat and end QEMU
//! (semihosting). With
//! `profile=TICKS` on the semihosting command line (`cargo xtask pil
//! --profile`) SysTick also samples the program counter onto UART1. The
//! stack is painted at boot; each heartbeat carries its high-water mark.
#![no_std]
#![no_main]

mod rt;
mod serve;
mod stack;
mod timer;
mod uart;
mod watchdog;

use firmware::guidance::Generated;
use generated_solver::{landing_n150, launch_n150};

/// The landing solver's storage (~0.5 MB: a static, in `.bss`).
static mut LANDING: landing_n150::Solver = landing_n150::Solver::new();
/// The launch solver's storage (~0.65 MB; the emulated board's 4 MB of
/// RAM hold both).
static mut LAUNCH: launch_n150::Solver = launch_n150::Solver::new();

/// `size_of` of the landing and the launch solver, read back from the ELF
/// by `cargo xtask firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [
    size_of::<landing_n150::Solver>() as u32,
    size_of::<launch_n150::Solver>() as u32,
];

/// Called by the reset handler once RAM and the FPU are ready.
#[unsafe(no_mangle)]
pub extern "C" fn controller_main() -> ! {
    // SAFETY: `controller_main` runs once and never returns; no interrupt
    // handler touches the solvers; these are their only borrows.
    let (landing, launch) = unsafe { (&mut *&raw mut LANDING, &mut *&raw mut LAUNCH) };
    let mut planner = Generated::new(landing, launch);
    planner.landing_settings.on_iteration = Some(watchdog::on_iteration);
    planner.launch_settings.on_iteration = Some(watchdog::on_iteration);
    serve::serve(&mut planner)
}
