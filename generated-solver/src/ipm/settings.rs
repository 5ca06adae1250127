//! Runtime settings, named like clarabel's `DefaultSettings`.

use super::Float;

/// Settings of a solve. [`Settings::default`] matches clarabel's defaults.
#[derive(Clone, Copy, Debug)]
pub struct Settings<T> {
    /// Iteration limit.
    pub max_iter: u32,
    /// Largest fraction of the step to the cone boundary.
    pub max_step_fraction: T,
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: T,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: T,
    /// Feasibility tolerance.
    pub tol_feas: T,
    /// Absolute infeasibility tolerance.
    pub tol_infeas_abs: T,
    /// Relative infeasibility tolerance.
    pub tol_infeas_rel: T,
    /// κ/τ tolerance.
    pub tol_ktratio: T,
    /// Reduced absolute gap tolerance (AlmostSolved).
    pub reduced_tol_gap_abs: T,
    /// Reduced relative gap tolerance.
    pub reduced_tol_gap_rel: T,
    /// Reduced feasibility tolerance.
    pub reduced_tol_feas: T,
    /// Reduced absolute infeasibility tolerance.
    pub reduced_tol_infeas_abs: T,
    /// Reduced relative infeasibility tolerance.
    pub reduced_tol_infeas_rel: T,
    /// Reduced κ/τ tolerance.
    pub reduced_tol_ktratio: T,
    /// Ruiz equilibration on.
    pub equilibrate_enable: bool,
    /// Ruiz passes.
    pub equilibrate_max_iter: u32,
    /// Smallest scaling factor.
    pub equilibrate_min_scaling: T,
    /// Largest scaling factor.
    pub equilibrate_max_scaling: T,
    /// Constant part of the static regularisation δ.
    pub static_regularization_constant: T,
    /// Part of δ proportional to the largest KKT diagonal.
    pub static_regularization_proportional: T,
    /// Pivot guard threshold.
    pub dynamic_regularization_eps: T,
    /// Pivot replacement value.
    pub dynamic_regularization_delta: T,
    /// Iterative refinement on.
    pub iterative_refinement_enable: bool,
    /// Refinement relative tolerance.
    pub iterative_refinement_reltol: T,
    /// Refinement absolute tolerance.
    pub iterative_refinement_abstol: T,
    /// Refinement passes.
    pub iterative_refinement_max_iter: u32,
    /// Stop refining when the residual falls by less than this ratio.
    pub iterative_refinement_stop_ratio: T,
}

/// Clarabel's defaults, written once for both scalar types.
macro_rules! clarabel_defaults {
    ($t:ty) => {
        impl Settings<$t> {
            /// Clarabel 0.11.1's default settings, usable in a `const`.
            pub const fn new() -> Self {
                Self {
                    max_iter: 200,
                    max_step_fraction: 0.99,
                    tol_gap_abs: 1e-8,
                    tol_gap_rel: 1e-8,
                    tol_feas: 1e-8,
                    tol_infeas_abs: 1e-8,
                    tol_infeas_rel: 1e-8,
                    tol_ktratio: 1e-6,
                    reduced_tol_gap_abs: 5e-5,
                    reduced_tol_gap_rel: 5e-5,
                    reduced_tol_feas: 1e-4,
                    reduced_tol_infeas_abs: 5e-12,
                    reduced_tol_infeas_rel: 5e-5,
                    reduced_tol_ktratio: 1e-4,
                    equilibrate_enable: true,
                    equilibrate_max_iter: 10,
                    equilibrate_min_scaling: 1e-4,
                    equilibrate_max_scaling: 1e4,
                    static_regularization_constant: 1e-8,
                    static_regularization_proportional: <$t>::EPSILON * <$t>::EPSILON,
                    dynamic_regularization_eps: 1e-13,
                    dynamic_regularization_delta: 2e-7,
                    iterative_refinement_enable: true,
                    iterative_refinement_reltol: 1e-13,
                    iterative_refinement_abstol: 1e-12,
                    iterative_refinement_max_iter: 10,
                    iterative_refinement_stop_ratio: 5.0,
                }
            }
        }
    };
}

clarabel_defaults!(f64);
clarabel_defaults!(f32);

impl<T: Float> Default for Settings<T> {
    /// Clarabel 0.11.1's defaults (`DefaultSettings::default()`).
    fn default() -> Self {
        let c = T::from_f64;
        Self {
            max_iter: 200,
            max_step_fraction: c(0.99),
            tol_gap_abs: c(1e-8),
            tol_gap_rel: c(1e-8),
            tol_feas: c(1e-8),
            tol_infeas_abs: c(1e-8),
            tol_infeas_rel: c(1e-8),
            tol_ktratio: c(1e-6),
            reduced_tol_gap_abs: c(5e-5),
            reduced_tol_gap_rel: c(5e-5),
            reduced_tol_feas: c(1e-4),
            reduced_tol_infeas_abs: c(5e-12),
            reduced_tol_infeas_rel: c(5e-5),
            reduced_tol_ktratio: c(1e-4),
            equilibrate_enable: true,
            equilibrate_max_iter: 10,
            equilibrate_min_scaling: c(1e-4),
            equilibrate_max_scaling: c(1e4),
            static_regularization_constant: c(1e-8),
            static_regularization_proportional: T::EPSILON * T::EPSILON,
            dynamic_regularization_eps: c(1e-13),
            dynamic_regularization_delta: c(2e-7),
            iterative_refinement_enable: true,
            iterative_refinement_reltol: c(1e-13),
            iterative_refinement_abstol: c(1e-12),
            iterative_refinement_max_iter: 10,
            iterative_refinement_stop_ratio: c(5.0),
        }
    }
}
