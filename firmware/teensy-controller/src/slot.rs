//! One region of RAM for the two generated solvers of a whole flight: the
//! launch solver (about 652 KiB) and the landing solver (about 512 KiB) do
//! not both fit the board's on-chip RAM, and they never run at once (the
//! launch ends before the coast, the landing begins after it). [`Shared`]
//! hands the region to whichever solver the problem's phase needs, clearing
//! it to a fresh solver when the phase changes.

use core::mem::ManuallyDrop;
use core::sync::atomic::{AtomicBool, Ordering};

use firmware::guidance::{GeneratedLanding, GeneratedLaunch, Phase, Plan, Planner, Problem, Report};
use generated_solver::ipm::Status;
use generated_solver::{landing_n150, launch_n150};

/// The region: either solver, never both.
#[repr(C)]
union Solvers {
    landing: ManuallyDrop<landing_n150::Solver>,
    launch: ManuallyDrop<launch_n150::Solver>,
}

/// `size_of` the region (the larger solver's), for the ELF's readers.
pub const SIZE: usize = size_of::<Solvers>();

/// The storage: zero (a fresh launch solver, the larger of the two, so every
/// byte is defined), so it lands in `.bss` (OCRAM).
static mut SOLVERS: Solvers = Solvers {
    launch: ManuallyDrop::new(launch_n150::Solver::new()),
};
static TAKEN: AtomicBool = AtomicBool::new(false);

/// The two solvers' planner over the one region.
pub struct Shared {
    solvers: &'static mut Solvers,
    /// Which solver the region holds.
    holds: Phase,
}

impl Shared {
    /// The planner over the region, once: a second call spins forever (a
    /// broken contract of this file's single caller, `main`, not a runtime
    /// condition).
    pub fn take() -> Self {
        if TAKEN.swap(true, Ordering::SeqCst) {
            loop {
                core::hint::spin_loop();
            }
        }
        // SAFETY: the flag above lets exactly one caller through, once, and
        // no other code names `SOLVERS`, so this is the only reference ever
        // made.
        let solvers = unsafe { &mut *&raw mut SOLVERS };
        Self {
            solvers,
            holds: Phase::Launch,
        }
    }

    /// Makes the region a fresh solver when it holds the other one: zero
    /// bytes over all of it. Every field of both generated solvers is an
    /// `f64`, a `u32` or a `bool`, or an array or struct of them, for which
    /// all-zero bits are a valid value (0.0, 0, false) and exactly what
    /// `Solver::new()` holds; so after the write the region is a fresh
    /// solver of either kind.
    fn hold(&mut self, phase: Phase) {
        if self.holds != phase {
            let bytes = core::ptr::from_mut(self.solvers).cast::<u8>();
            // SAFETY: `bytes` is the start of the region, which is `SIZE`
            // bytes, exclusively borrowed through `self.solvers`; writing
            // bytes needs no alignment; the result is valid for both
            // fields (see above), and neither needs dropping.
            unsafe { core::ptr::write_bytes(bytes, 0, SIZE) };
            self.holds = phase;
        }
    }
}

impl Planner for Shared {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        match problem.phase {
            Phase::Landing => {
                self.hold(Phase::Landing);
                // SAFETY: `hold` made the region a landing solver.
                let landing = unsafe { &mut self.solvers.landing };
                let mut planner = GeneratedLanding::new(landing);
                planner.settings.on_iteration = Some(crate::watchdog::on_iteration);
                planner.solve(problem, t0, plan)
            }
            Phase::Launch => {
                self.hold(Phase::Launch);
                // SAFETY: `hold` made the region a launch solver (or it has
                // been one since the start).
                let launch = unsafe { &mut self.solvers.launch };
                let mut planner = GeneratedLaunch::new(launch);
                planner.settings.on_iteration = Some(crate::watchdog::on_iteration);
                planner.solve(problem, t0, plan)
            }
            Phase::Coast => Report::rejected(Status::InvalidParameters),
        }
    }
}
