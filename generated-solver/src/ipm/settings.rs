//! Runtime settings, named like clarabel's `DefaultSettings`.

use super::{Float, Info};

/// Settings of a solve, named like clarabel's. [`Settings::default`] is
/// [`Settings::<f64>::new`] or [`Settings::<f32>::new`] by scalar type.
#[derive(Clone, Copy, Debug)]
pub struct Settings<T> {
    /// Iteration limit.
    pub max_iter: u32,
    /// Largest fraction of the step to the cone boundary.
    pub max_step_fraction: T,
    /// Centrality correctors (Gondzio) tried on each Mehrotra direction; 0
    /// (the default) takes the direction as clarabel does. One cuts
    /// landing_n150's median iterations from 24 to 20 (`cargo xtask verify
    /// SPEC --correctors 1`) but costs more time than it saves (`cargo
    /// xtask bench SPEC --correctors 1`). Only with the crate's
    /// `centrality-correctors` feature; f32 solvers take none (their
    /// solves run in the vector that would keep the direction).
    #[cfg(feature = "centrality-correctors")]
    pub max_centrality_correctors: u32,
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
    /// Iterative refinement on. Refinement is decided once per
    /// factorisation: the first solve after it, [x₂; z₂] = K⁻¹[−q; b], is
    /// checked against the unregularised K. If its residual is within
    /// `iterative_refinement_abstol` + 100·`tol_feas`·‖b‖∞, the regularised
    /// factorisation stands in for K in all of the iteration's solves (no
    /// residuals are formed); otherwise every solve of the iteration is
    /// refined to `iterative_refinement_abstol` +
    /// `iterative_refinement_reltol`·‖b‖∞, as clarabel refines every solve.
    /// Refining some solves of one Newton system and not others mixes
    /// solutions of two matrices and can derail the embedding, so the
    /// choice is per iteration.
    pub iterative_refinement_enable: bool,
    /// Relative tolerance of a refined solve (clarabel's, 1e-13 in f64).
    pub iterative_refinement_reltol: T,
    /// Absolute tolerance of a refined solve and of the per-iteration check.
    pub iterative_refinement_abstol: T,
    /// Refinement passes.
    pub iterative_refinement_max_iter: u32,
    /// Stop refining when the residual falls by less than this ratio.
    pub iterative_refinement_stop_ratio: T,
    /// Called with the solve's figures at every iteration, after the
    /// residuals and before the termination test (the rows of clarabel's
    /// `verbose` log; the solver has no I/O, so the caller prints them).
    /// `None`, the default, costs nothing.
    pub on_iteration: Option<fn(&Info<f64>)>,
}

impl Settings<f64> {
    /// The f64 defaults, usable in a `const`: clarabel 0.11.1's values
    /// (how refinement uses them differs: see
    /// [`iterative_refinement_enable`](Self::iterative_refinement_enable)).
    pub const fn new() -> Self {
        Self {
            max_iter: 200,
            max_step_fraction: 0.99,
            #[cfg(feature = "centrality-correctors")]
            max_centrality_correctors: 0,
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
            static_regularization_proportional: f64::EPSILON * f64::EPSILON,
            dynamic_regularization_eps: 1e-13,
            dynamic_regularization_delta: 2e-7,
            iterative_refinement_enable: true,
            iterative_refinement_reltol: 1e-13,
            iterative_refinement_abstol: 1e-12,
            iterative_refinement_max_iter: 10,
            iterative_refinement_stop_ratio: 5.0,
            on_iteration: None,
        }
    }
}

impl Settings<f32> {
    /// The f32 defaults, usable in a `const`: clarabel's, with what single
    /// precision (ε ≈ 1.2e-7) cannot meet relaxed: gap and feasibility
    /// tolerances 1e-6, infeasibility 1e-5, refinement to 1e-6. The
    /// regularisation is f64's (static 1e-8, pivot guard 1e-13 → 2e-7):
    /// the KKT factorisation runs in f64 ([`Float::Wide`](super::Float::Wide)),
    /// and a larger δ only leaves the refinement, in f32, more to mend
    /// (with the all-f32 solver's 1e-5 an f32 copy of landing_n150 ended
    /// `AlmostSolved` at 2.7 times the optimal propellant).
    pub const fn new() -> Self {
        Self {
            max_iter: 200,
            max_step_fraction: 0.99,
            #[cfg(feature = "centrality-correctors")]
            max_centrality_correctors: 0,
            tol_gap_abs: 1e-6,
            tol_gap_rel: 1e-6,
            tol_feas: 1e-6,
            tol_infeas_abs: 1e-5,
            tol_infeas_rel: 1e-5,
            tol_ktratio: 1e-4,
            reduced_tol_gap_abs: 1e-3,
            reduced_tol_gap_rel: 1e-3,
            reduced_tol_feas: 1e-3,
            reduced_tol_infeas_abs: 1e-6,
            reduced_tol_infeas_rel: 1e-3,
            reduced_tol_ktratio: 1e-2,
            equilibrate_enable: true,
            equilibrate_max_iter: 10,
            equilibrate_min_scaling: 1e-4,
            equilibrate_max_scaling: 1e4,
            static_regularization_constant: 1e-8,
            static_regularization_proportional: (f64::EPSILON * f64::EPSILON) as f32,
            dynamic_regularization_eps: 1e-13,
            dynamic_regularization_delta: 2e-7,
            iterative_refinement_enable: true,
            iterative_refinement_reltol: 1e-6,
            iterative_refinement_abstol: 1e-6,
            iterative_refinement_max_iter: 10,
            iterative_refinement_stop_ratio: 5.0,
            on_iteration: None,
        }
    }
}

impl<T: Float> Default for Settings<T> {
    /// [`Settings::<f64>::new`] or [`Settings::<f32>::new`].
    fn default() -> Self {
        T::default_settings()
    }
}

impl<T: Float> Settings<T> {
    /// `s` in the scalar type T, where a field left at its f64 default
    /// takes T's default instead (so f32 solvers get f32 defaults) and any
    /// other value is converted (rounded for f32).
    pub fn from_f64(s: &Settings<f64>) -> Self {
        let d64 = Settings::<f64>::new();
        let d = Self::default();
        let c = |v: f64, v64: f64, dt: T| if v == v64 { dt } else { T::from_f64(v) };
        Self {
            max_iter: s.max_iter,
            max_step_fraction: c(s.max_step_fraction, d64.max_step_fraction, d.max_step_fraction),
            #[cfg(feature = "centrality-correctors")]
            max_centrality_correctors: s.max_centrality_correctors,
            tol_gap_abs: c(s.tol_gap_abs, d64.tol_gap_abs, d.tol_gap_abs),
            tol_gap_rel: c(s.tol_gap_rel, d64.tol_gap_rel, d.tol_gap_rel),
            tol_feas: c(s.tol_feas, d64.tol_feas, d.tol_feas),
            tol_infeas_abs: c(s.tol_infeas_abs, d64.tol_infeas_abs, d.tol_infeas_abs),
            tol_infeas_rel: c(s.tol_infeas_rel, d64.tol_infeas_rel, d.tol_infeas_rel),
            tol_ktratio: c(s.tol_ktratio, d64.tol_ktratio, d.tol_ktratio),
            reduced_tol_gap_abs: c(s.reduced_tol_gap_abs, d64.reduced_tol_gap_abs, d.reduced_tol_gap_abs),
            reduced_tol_gap_rel: c(s.reduced_tol_gap_rel, d64.reduced_tol_gap_rel, d.reduced_tol_gap_rel),
            reduced_tol_feas: c(s.reduced_tol_feas, d64.reduced_tol_feas, d.reduced_tol_feas),
            reduced_tol_infeas_abs: c(
                s.reduced_tol_infeas_abs,
                d64.reduced_tol_infeas_abs,
                d.reduced_tol_infeas_abs,
            ),
            reduced_tol_infeas_rel: c(
                s.reduced_tol_infeas_rel,
                d64.reduced_tol_infeas_rel,
                d.reduced_tol_infeas_rel,
            ),
            reduced_tol_ktratio: c(s.reduced_tol_ktratio, d64.reduced_tol_ktratio, d.reduced_tol_ktratio),
            equilibrate_enable: s.equilibrate_enable,
            equilibrate_max_iter: s.equilibrate_max_iter,
            equilibrate_min_scaling: c(
                s.equilibrate_min_scaling,
                d64.equilibrate_min_scaling,
                d.equilibrate_min_scaling,
            ),
            equilibrate_max_scaling: c(
                s.equilibrate_max_scaling,
                d64.equilibrate_max_scaling,
                d.equilibrate_max_scaling,
            ),
            static_regularization_constant: c(
                s.static_regularization_constant,
                d64.static_regularization_constant,
                d.static_regularization_constant,
            ),
            static_regularization_proportional: c(
                s.static_regularization_proportional,
                d64.static_regularization_proportional,
                d.static_regularization_proportional,
            ),
            dynamic_regularization_eps: c(
                s.dynamic_regularization_eps,
                d64.dynamic_regularization_eps,
                d.dynamic_regularization_eps,
            ),
            dynamic_regularization_delta: c(
                s.dynamic_regularization_delta,
                d64.dynamic_regularization_delta,
                d.dynamic_regularization_delta,
            ),
            iterative_refinement_enable: s.iterative_refinement_enable,
            iterative_refinement_reltol: c(
                s.iterative_refinement_reltol,
                d64.iterative_refinement_reltol,
                d.iterative_refinement_reltol,
            ),
            iterative_refinement_abstol: c(
                s.iterative_refinement_abstol,
                d64.iterative_refinement_abstol,
                d.iterative_refinement_abstol,
            ),
            iterative_refinement_max_iter: s.iterative_refinement_max_iter,
            iterative_refinement_stop_ratio: c(
                s.iterative_refinement_stop_ratio,
                d64.iterative_refinement_stop_ratio,
                d.iterative_refinement_stop_ratio,
            ),
            on_iteration: s.on_iteration,
        }
    }
}
