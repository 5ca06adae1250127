//! Teensy 4.1 controller board for landings in single precision: the board
//! loop of the landing controller (`main.rs`, [`board::serve`]) over the
//! generated solver of `spec/landing_f32_n150.toml` (landing_n150 with
//! `scalar = "f32"`: its data, iterates and scalings in f32, its KKT
//! factorisation and solves in f64),
//! [`firmware::guidance::GeneratedLandingF32`]: the image that fits issue
//! 5's 384 KiB of RAM, where the f64 solver alone is 512 KiB. Case B's
//! landing, as `main.rs`. Its link script reserves the stack its static
//! bound needs (`build.rs`), not the f64 images' 64 KiB. Built by `cargo
//! xtask firmware`, flashed by `cargo xtask flash controller-f32`;
//! `cargo xtask pil landing_f32_n150` flies its emulated twin.
#![no_std]
#![no_main]

use teensy4_bsp as bsp;

use bsp::rt::entry;
use firmware::guidance::GeneratedLandingF32;
use generated_solver::landing_f32_n150;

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
pub static CONTROLLER_SIZES: [u32; 2] = [size_of::<landing_f32_n150::Solver>() as u32, 0];

storage::once!(
    /// The f32 landing solver's storage (about 340 KiB).
    landing: landing_f32_n150::Solver
);

#[entry]
fn main() -> ! {
    let mut planner = GeneratedLandingF32::new(landing());
    planner.settings.on_iteration = Some(watchdog::on_iteration);
    board::serve(landing::server(), planner)
}
