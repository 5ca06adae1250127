//! The interior-point method shared by every generated solver.
//!
//! The algorithm is written once, here; what `cargo xtask gen` emits per spec
//! is the data (pattern of P and A, cones, KKT layout), the evaluation of the
//! coefficients from the parameters, and the unrolled LDLᵀ factorisation and
//! triangular solves of that spec's KKT matrix. A generated module hands this
//! runtime a [`Structure`] (static), a [`Data`] (values for one parameter set)
//! and a [`Workspace`] (fixed-size storage it owns), and gets an [`Info`].
//!
//! Canonical form, as clarabel's: minimise ½xᵀPx + qᵀx subject to
//! Ax + s = b, s ∈ K, K a product of zero, nonnegative and second-order cones.

mod cones;
#[cfg(feature = "centrality-correctors")]
mod corrector;
mod equilibrate;
mod float;
mod info;
mod kkt;
mod linalg;
mod problem;
mod residuals;
mod settings;
mod solver;
mod sqrt;
mod step;
mod structure;
mod termination;
mod validate;
mod workspace;

#[cfg(test)]
mod tests;

pub use float::Float;
pub use info::{Info, Status};
pub use settings::Settings;
pub use structure::{
    AKernels, AProducts, AScaleNorms, AScatter, Cone, ConeGroups, ConeKind, Data, Factor, KktLayout, Pivot, Regularize,
    Solve, Solve2, Structure, pivot, window, window_mut,
};
pub use workspace::Workspace;

/// Solves the problem `data` of shape `st`, using `ws` for every intermediate
/// value; the solution (unscaled, in the caller's units) stays in `ws`.
///
/// The method is clarabel 0.11.1's for symmetric cones: homogeneous
/// self-dual embedding, Nesterov–Todd scaling, Mehrotra predictor-corrector,
/// Ruiz equilibration (which scales `data` in place), static and dynamic
/// regularisation with iterative refinement, and clarabel's termination
/// tests and statuses. A `st` that does not fit the workspace sizes or has
/// an empty cone, or a coefficient that is NaN or infinite, gives
/// [`Status::NumericalError`] without iterating.
pub fn solve<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    st: &Structure<T>,
    mut data: Data<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    settings: &Settings<T>,
) -> Info<T> {
    if !validate::structure::<T, N, M, D, F, S>(st, &data) || !validate::finite(&data) {
        return Info::new(Status::NumericalError);
    }
    let normq = linalg::norm_inf(data.q);
    let normb = linalg::norm_inf(data.b);
    // KKT vectors as scratch: the solve sets them before reading them
    equilibrate::equilibrate(st, &mut data, &mut ws.equil, &mut ws.kkt.e, &mut ws.kkt.xz2, settings);
    // as `norm_inf` of [−q; b] itself
    ws.kkt.norm_qb = linalg::norm_inf(data.q).max_nan(linalg::norm_inf(data.b));
    let prob = problem::Problem::new(st, &data);
    solver::run(&prob, ws, settings, normq, normb)
}
