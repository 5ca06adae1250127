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
use core::sync::atomic::{AtomicBool, Ordering};
use firmware::cases;
use firmware::controller::{Controller, Server};
use firmware::guidance::{GeneratedLandingF32, Phase};
use generated_solver::landing_f32_n150;

mod board;
mod clock;
/// The stack high-water mark, shared with the emulated controller.
#[path = "../../qemu-controller/src/stack.rs"]
mod stack;

/// `size_of` of the landing solver (and 0: no launch solver), read back
/// from the ELF by `cargo xtask firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [size_of::<landing_f32_n150::Solver>() as u32, 0];

/// The f32 landing solver's storage (about 340 KiB): zero, so it lands in
/// `.bss` (OCRAM).
static mut LANDING: landing_f32_n150::Solver = landing_f32_n150::Solver::new();
static LANDING_TAKEN: AtomicBool = AtomicBool::new(false);

/// The landing solver, once: a second call spins forever (a broken
/// contract of this file's single caller, `main`, not a runtime condition).
fn landing() -> &'static mut landing_f32_n150::Solver {
    if LANDING_TAKEN.swap(true, Ordering::SeqCst) {
        board::halt()
    }
    // SAFETY: the flag above lets exactly one caller through, once, and no
    // other code names `LANDING`, so this is the only reference ever made.
    unsafe { &mut *&raw mut LANDING }
}

#[entry]
fn main() -> ! {
    let planner = GeneratedLandingF32::new(landing());
    board::serve(server(), planner)
}

/// The server of case B's landing (as `main.rs`'s). Never inlined: the
/// scenario and the controller it builds the server from are temporaries
/// of this frame, gone before the guidance runs.
#[inline(never)]
fn server() -> Server {
    let guidance = cases::Guidance::DEFAULT;
    let leg = cases::find("b").and_then(|c| c.scenario(&guidance, true).landing);
    let Some(leg) = leg else {
        // the cases are compiled in: case B always has a landing
        board::halt()
    };
    Server::new(Controller::new(Phase::Landing, leg), board::TIMEOUT_US)
}
