//! The emulated controller of `main.rs` in single precision: the same
//! board loop ([`serve::serve`]) over the generated solver of
//! `spec/landing_f32_n150.toml` (landing_n150 with `scalar = "f32"`: its
//! data, iterates and scalings in f32, its KKT factorisation in f64),
//! [`firmware::guidance::GeneratedLandingF32`]. Landings only (cases B and
//! C: missions 0 and 1); a launch is answered as `InvalidParameters`.
//! `cargo xtask pil landing_f32_n150` flies it, `cargo xtask firmware`
//! measures it.
#![no_std]
#![no_main]

mod rt;
mod serve;
mod stack;
mod timer;
mod uart;
mod watchdog;

use firmware::guidance::GeneratedLandingF32;
use generated_solver::landing_f32_n150;

/// The f32 landing solver's storage (~0.35 MB: a static, in `.bss`).
static mut LANDING: landing_f32_n150::Solver = landing_f32_n150::Solver::new();

/// `size_of` of the landing solver (and of no launch solver), read back
/// from the ELF by `cargo xtask firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [size_of::<landing_f32_n150::Solver>() as u32, 0];

/// Called by the reset handler once RAM and the FPU are ready.
#[unsafe(no_mangle)]
pub extern "C" fn controller_main() -> ! {
    // SAFETY: `controller_main` runs once and never returns; no interrupt
    // handler touches the solver; this is its only borrow.
    let landing = unsafe { &mut *&raw mut LANDING };
    let mut planner = GeneratedLandingF32::new(landing);
    planner.settings.on_iteration = Some(watchdog::on_iteration);
    serve::serve(&mut planner)
}
