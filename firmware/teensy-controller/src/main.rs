//! Teensy 4.1 controller board (thesis §4.2): the guidance of the host
//! simulations — case B's landing, time-to-go horizon, the generated
//! landing_n150 solver — flown on the i.MX RT1062's Cortex-M7 at 600 MHz.
//!
//! Pins 1 (TX) and 0 (RX) are LPUART6, the link to the simulation board
//! (`firmware::link` frames at [`board::BAUD`]): each accepted `State` is
//! one guidance step ([`firmware::controller::Server`]), acknowledged at
//! once and answered with the plan's remaining thrust accelerations
//! (`Plan` frames) and an `Answer` carrying the decision, the solve's
//! status, iterations and DWT cycle counts; a heartbeat goes out four
//! times a second. The LED (pin 13) is lit while the guidance runs. Built
//! by `cargo xtask firmware`, flashed by `cargo xtask flash controller`.
//! Whole flights (launch and landing) are another image's, `flight.rs`;
//! landings with the f32 solver, within 384 KiB of RAM, a third's, `f32.rs`.
#![no_std]
#![no_main]

use teensy4_bsp as bsp;

use bsp::rt::entry;
use firmware::guidance::GeneratedLanding;

mod board;
mod clock;
mod landing;
/// The stack high-water mark, shared with the emulated controller.
#[path = "../../qemu-controller/src/stack.rs"]
mod stack;
mod storage;
mod watchdog;

/// `size_of` of the landing solver (and 0: no launch solver), read back
/// from the ELF by `cargo xtask firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [size_of::<generated_solver::landing_n150::Solver>() as u32, 0];

storage::once!(
    /// The landing solver's storage.
    landing: generated_solver::landing_n150::Solver
);

#[entry]
fn main() -> ! {
    let mut planner = GeneratedLanding::new(landing());
    planner.settings.on_iteration = Some(watchdog::on_iteration);
    board::serve(landing::server(), planner)
}
