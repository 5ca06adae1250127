//! A uniform interface to every generated solver, for host tools (`cargo
//! xtask verify`, `bench`, `solve --solver generated`) and tests that pick a
//! solver by spec name at run time. Values cross it as f64 whatever the
//! solver's scalar type. Only with the `std` feature.

use std::vec::Vec;

use crate::ipm::{Float, Info, Settings};

/// A generated solver behind a trait object.
pub trait DynSolver {
    /// The spec's name.
    fn name(&self) -> &'static str;
    /// (variables, constraint rows).
    fn dims(&self) -> (usize, usize);
    /// Solves with parameter values given in declaration order (stage-major
    /// within each parameter); missing trailing parameters keep their
    /// defaults, a value list of the wrong length gives `InvalidParameters`.
    fn solve_dyn(&mut self, params: &[&[f64]], settings: &Settings<f64>) -> Info<f64>;
    /// Primal solution of the last solve.
    fn primal_f64(&self) -> Vec<f64>;
    /// Slacks of the last solve.
    fn slacks_f64(&self) -> Vec<f64>;
    /// Duals of the last solve.
    fn duals_f64(&self) -> Vec<f64>;
}

/// `settings` in the solver's scalar type: [`Settings::from_f64`].
pub fn settings_from_f64<T: Float>(s: &Settings<f64>) -> Settings<T> {
    Settings::<T>::from_f64(s)
}

/// `info` in f64.
pub fn info_to_f64<T: Float>(i: &Info<T>) -> Info<f64> {
    Info {
        status: i.status,
        iterations: i.iterations,
        cost_primal: i.cost_primal.to_f64(),
        cost_dual: i.cost_dual.to_f64(),
        res_primal: i.res_primal.to_f64(),
        res_dual: i.res_dual.to_f64(),
        res_primal_inf: i.res_primal_inf.to_f64(),
        res_dual_inf: i.res_dual_inf.to_f64(),
        gap_abs: i.gap_abs.to_f64(),
        gap_rel: i.gap_rel.to_f64(),
        ktratio: i.ktratio.to_f64(),
        step_length: i.step_length.to_f64(),
        mu: i.mu.to_f64(),
    }
}
