//! A uniform interface to every generated solver, for host tools (`cargo
//! xtask verify`, `bench`, `solve --solver generated`) and tests that pick a
//! solver by spec name at run time.

use crate::ipm::{Info, Settings};

/// A generated solver behind a trait object.
pub trait DynSolver {
    /// The spec's name.
    fn name(&self) -> &'static str;
    /// (variables, constraint rows).
    fn dims(&self) -> (usize, usize);
    /// Solves with parameter values given in declaration order (stage-major
    /// within each parameter); missing trailing parameters keep their defaults.
    fn solve_dyn(&mut self, params: &[&[f64]], settings: &Settings<f64>) -> Info<f64>;
    /// Primal solution of the last solve.
    fn primal_f64(&self) -> &[f64];
    /// Slacks of the last solve.
    fn slacks_f64(&self) -> &[f64];
    /// Duals of the last solve.
    fn duals_f64(&self) -> &[f64];
}
