//! `PROBE_SPEC=none`: a spec module with the generated modules' interface and
//! no solver in it. The probe built with it is the baseline whose sizes
//! `cargo xtask report` subtracts, so what remains is the solver's own share
//! (ipm runtime, generated code, libm).

use generated_solver::ipm::{Info, Settings, Status};

/// Scalar type.
pub type Real = f64;

/// No parameters.
pub struct Params;

impl Params {
    /// The only value.
    pub const DEFAULT: Params = Params;
}

/// No storage.
pub struct Solver;

impl Solver {
    /// The only value.
    pub const fn new() -> Self {
        Self
    }

    /// Does nothing.
    pub fn solve(&mut self, _params: &Params, _settings: &Settings<Real>) -> Info<Real> {
        Info::new(Status::Unsolved)
    }
}
