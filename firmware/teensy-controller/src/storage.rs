//! The board's large state, in statics (the stack is 64 KiB; the landing
//! solver is 512 KiB), handed out once as `&'static mut`.

use core::sync::atomic::{AtomicBool, Ordering};

use generated_solver::landing_n150;

/// The landing solver's storage: zero, so it lands in `.bss` (OCRAM).
static mut LANDING: landing_n150::Solver = landing_n150::Solver::new();
static LANDING_TAKEN: AtomicBool = AtomicBool::new(false);

/// The landing solver, once: a second call spins forever (a broken
/// contract of this file's single caller, `main`, not a runtime condition).
pub fn landing() -> &'static mut landing_n150::Solver {
    if LANDING_TAKEN.swap(true, Ordering::SeqCst) {
        loop {
            core::hint::spin_loop();
        }
    }
    // SAFETY: the flag above lets exactly one caller through, once, and no
    // other code names `LANDING`, so this is the only reference ever made.
    unsafe { &mut *&raw mut LANDING }
}
