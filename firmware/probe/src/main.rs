//! Size probe for Cortex-M7 (thumbv7em-none-eabihf, `-C target-cpu=cortex-m7`):
//! the smallest binary that links one generated solver and calls it, so the
//! ELF's `.text`, `.rodata`, `.data` and `.bss` say what the solver costs on
//! a Teensy 4.1. Built and measured by `cargo xtask report SPEC` (and built by
//! `cargo xtask test`); the spec module is chosen by `PROBE_SPEC` (see
//! `build.rs`). Never run: there is no startup code, only the entry point.
//!
//! With `--features panic-check` the panic handler calls a symbol nothing
//! defines, so the link fails exactly when a panic path survives optimisation.
#![no_std]
#![no_main]

use core::hint::black_box;
use core::mem::size_of;

use generated_solver::ipm::Settings;

#[cfg(probe_baseline)]
mod baseline;

mod selected {
    include!(concat!(env!("OUT_DIR"), "/selected.rs"));
}

use selected::spec;

/// The solver, in a static so its storage shows in `.bss` (or `.data`).
static mut SOLVER: spec::Solver = spec::Solver::new();

/// `size_of` of the solver and of its parameters on this target, read back
/// from the ELF by `cargo xtask report`.
#[unsafe(no_mangle)]
pub static PROBE_SIZES: [u32; 2] = [size_of::<spec::Solver>() as u32, size_of::<spec::Params>() as u32];

/// Entry point (the link script's `ENTRY`): solves forever, as an MPC loop
/// would, with inputs the optimiser cannot see through.
#[unsafe(no_mangle)]
pub extern "C" fn probe_main() -> ! {
    black_box(&PROBE_SIZES);
    // SAFETY: `probe_main` is the only code that runs: one core, no
    // interrupts enabled, no other function touches `SOLVER`, and this is
    // its only borrow, taken once and never returned, so it is unique.
    let solver: &mut spec::Solver = unsafe { &mut *&raw mut SOLVER };
    // The scalar type is inferred from `solve`'s signature, so the probe
    // does not depend on the name of the module's scalar alias.
    let settings = black_box(Settings::default());
    loop {
        let params: &spec::Params = black_box(&spec::Params::DEFAULT);
        let info = solver.solve(params, black_box(&settings));
        black_box(info);
    }
}

#[cfg(not(feature = "panic-check"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(feature = "panic-check")]
unsafe extern "C" {
    /// Defined nowhere: a reference to it that survives optimisation is a
    /// panic path in the solver, and makes the link fail.
    fn solver_panic_path_present() -> !;
}

#[cfg(feature = "panic-check")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: never executed when the link succeeds (the symbol is undefined,
    // so the link succeeds only when no call to it remains).
    unsafe { solver_panic_path_present() }
}
