//! What a solve reports, named like clarabel's `DefaultInfo`.

use super::Float;

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Not solved yet.
    Unsolved,
    /// Converged to the requested tolerances.
    Solved,
    /// Converged to the reduced tolerances only.
    AlmostSolved,
    /// Certificate of primal infeasibility found.
    PrimalInfeasible,
    /// Certificate of primal infeasibility to the reduced tolerances.
    AlmostPrimalInfeasible,
    /// Certificate of dual infeasibility (unbounded primal) found.
    DualInfeasible,
    /// Certificate of dual infeasibility to the reduced tolerances.
    AlmostDualInfeasible,
    /// Iteration limit reached.
    MaxIterations,
    /// The step length collapsed or a factorisation broke down.
    NumericalError,
    /// Insufficient progress between iterations.
    InsufficientProgress,
    /// A parameter was NaN, infinite or outside its declared range, or a
    /// coefficient evaluated to NaN or infinity.
    InvalidParameters,
}

/// Figures of one solve.
#[derive(Clone, Copy, Debug)]
pub struct Info<T> {
    /// Outcome.
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Primal objective ½xᵀPx + qᵀx.
    pub cost_primal: T,
    /// Dual objective −½xᵀPx − bᵀz.
    pub cost_dual: T,
    /// Relative primal residual.
    pub res_primal: T,
    /// Relative dual residual.
    pub res_dual: T,
    /// Primal infeasibility residual.
    pub res_primal_inf: T,
    /// Dual infeasibility residual.
    pub res_dual_inf: T,
    /// Absolute duality gap.
    pub gap_abs: T,
    /// Relative duality gap.
    pub gap_rel: T,
    /// κ/τ of the homogeneous embedding.
    pub ktratio: T,
    /// Last step length.
    pub step_length: T,
    /// Complementarity μ.
    pub mu: T,
}

impl<T: Float> Info<T> {
    /// The same figures in f64 (what [`Settings::on_iteration`](super::Settings::on_iteration) sees).
    pub fn to_f64(&self) -> Info<f64> {
        Info {
            status: self.status,
            iterations: self.iterations,
            cost_primal: self.cost_primal.to_f64(),
            cost_dual: self.cost_dual.to_f64(),
            res_primal: self.res_primal.to_f64(),
            res_dual: self.res_dual.to_f64(),
            res_primal_inf: self.res_primal_inf.to_f64(),
            res_dual_inf: self.res_dual_inf.to_f64(),
            gap_abs: self.gap_abs.to_f64(),
            gap_rel: self.gap_rel.to_f64(),
            ktratio: self.ktratio.to_f64(),
            step_length: self.step_length.to_f64(),
            mu: self.mu.to_f64(),
        }
    }

    /// An `Info` with `status` and every figure zero.
    pub fn new(status: Status) -> Self {
        Self {
            status,
            iterations: 0,
            cost_primal: T::ZERO,
            cost_dual: T::ZERO,
            res_primal: T::ZERO,
            res_dual: T::ZERO,
            res_primal_inf: T::ZERO,
            res_dual_inf: T::ZERO,
            gap_abs: T::ZERO,
            gap_rel: T::ZERO,
            ktratio: T::ZERO,
            step_length: T::ZERO,
            mu: T::ZERO,
        }
    }
}
