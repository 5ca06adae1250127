//! The generated solvers' C interface as one static library,
//! `libsocp_capi.a`: every spec's `extern "C"` functions (named
//! `<spec>_solve`, `<spec>_default_params`, …, declared by
//! `generated-solver/include/<spec>.h`) and nothing else. `#![no_std]`, no
//! allocator, no I/O: it links into a hosted C program and into bare-metal
//! firmware alike. `cargo xtask capi` builds it and checks it from C.
#![no_std]

// The functions are `#[unsafe(no_mangle)]` items of the generated modules;
// naming the crate links them in.
pub use generated_solver as solvers;

/// Never reached: the generated solvers have no panic path (`cargo xtask
/// report` links each one for the Cortex-M7 with a panic handler that does
/// not exist, so a surviving bounds check fails that link). Should one
/// appear, the call spins here rather than unwind into C.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
