//! Fixed-size storage of one solver: iterates, direction, residuals,
//! scalings and the KKT factor.
//!
//! Every array is zero in [`Workspace::new`] (so a `static` solver lands in
//! `.bss`); a solve sets whatever it needs before reading it. Nothing is
//! kept that a solve can recompute cheaply: the previous iterate is
//! restored by undoing the last step, the Newton right-hand sides are formed
//! on the fly from the residuals, the inverse equilibration scalings are
//! reciprocals taken where needed, and one linear solve with refinement
//! lives in two vectors of length n + m: `kkt.e` and the vector at the end
//! of the factor storage.

use super::Float;

/// Storage for a problem with `N` variables, `M` rows, KKT dimension
/// `D = N + M`, `F` values of factor storage (the factor's entries and
/// `D` more: see [`Workspace::factor`]) and at most `S`
/// second-order cones.
/// Const-constructible, so a solver can live in a `static`.
///
/// During a solve `x`, `s`, `z` hold the equilibrated iterate of the
/// homogeneous embedding; when [`solve`](super::solve) returns they hold the
/// solution in the caller's units (or the infeasibility certificate,
/// normalised by κ, as clarabel does).
pub struct Workspace<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize> {
    /// Primal solution (unscaled).
    pub x: [T; N],
    /// Slacks (unscaled).
    pub s: [T; M],
    /// Duals (unscaled).
    pub z: [T; M],
    /// KKT factor storage, in the factor's precision ([`Float::Wide`]):
    /// the generated factorisation leaves L below the diagonals and D⁻¹
    /// (the inverse pivots) on them. The storage ends with one more KKT
    /// vector (`D` values): the correction of a refinement round; an f32
    /// solver's triangular solves run there in f64, and its copy of the
    /// previous iterate's z is kept there ([`Float::KEEPS_ITERATE`]); an
    /// f64 solver's unrefined solves run in place on its vectors.
    pub factor: [T::Wide; F],
    /// τ of the homogeneous embedding (1 after a successful solve's unscaling).
    pub(super) tau: T,
    /// κ of the homogeneous embedding.
    pub(super) kappa: T,
    /// Search direction (clarabel's `step_lhs`).
    pub(super) step: Step<T, M, D>,
    /// Residuals of the current iterate.
    pub(super) res: Residuals<T, N, M>,
    /// Ruiz equilibration.
    pub(super) equil: Equilibration<T, N, M>,
    /// Nesterov–Todd scalings of the cones.
    pub(super) scaling: Scaling<T, M, S>,
    /// Vectors of the KKT solves.
    pub(super) kkt: KktWork<T, D>,
}

impl<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>
    Workspace<T, N, M, D, F, S>
{
    /// All-zero storage.
    pub const fn new() -> Self {
        Self {
            x: [T::ZERO; N],
            s: [T::ZERO; M],
            z: [T::ZERO; M],
            factor: [<T::Wide as Float>::ZERO; F],
            tau: T::ZERO,
            kappa: T::ZERO,
            step: Step::new(),
            res: Residuals::new(),
            equil: Equilibration::new(),
            scaling: Scaling::new(),
            kkt: KktWork::new(),
        }
    }
}

impl<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize> Default
    for Workspace<T, N, M, D, F, S>
{
    fn default() -> Self {
        Self::new()
    }
}

/// A direction (Δx, Δz, Δs, Δτ, Δκ) of the embedding; Δx and Δz are kept
/// together in KKT order, as the linear solve produces them.
pub(super) struct Step<T, const M: usize, const D: usize> {
    /// [Δx; Δz].
    pub(super) xz: [T; D],
    /// Δs; before a step solve, the conic offset of its right-hand side.
    pub(super) s: [T; M],
    pub(super) tau: T,
    pub(super) kappa: T,
}

impl<T: Float, const M: usize, const D: usize> Step<T, M, D> {
    const fn new() -> Self {
        Self {
            xz: [T::ZERO; D],
            s: [T::ZERO; M],
            tau: T::ZERO,
            kappa: T::ZERO,
        }
    }
}

/// Residuals and inner products of the current iterate (clarabel's
/// `DefaultResiduals`), in the equilibrated problem, with the norms the
/// termination tests need (taken in the caller's units).
pub(super) struct Residuals<T, const N: usize, const M: usize> {
    /// −Px − Aᵀz − qτ.
    pub(super) rx: [T; N],
    /// Ax + s − bτ.
    pub(super) rz: [T; M],
    /// qᵀx + bᵀz + κ + xᵀPx/τ.
    pub(super) rtau: T,
    pub(super) dot_qx: T,
    pub(super) dot_bz: T,
    pub(super) dot_sz: T,
    pub(super) dot_xpx: T,
    /// ‖D⁻¹Aᵀz‖ (clarabel's `rx_inf`, unscaled).
    pub(super) norm_rx_inf: T,
    /// ‖D⁻¹Px‖.
    pub(super) norm_px: T,
    /// ‖E⁻¹(Ax + s)‖ (clarabel's `rz_inf`, unscaled).
    pub(super) norm_rz_inf: T,
    /// ‖D⁻¹rx‖.
    pub(super) norm_rx: T,
    /// ‖E⁻¹rz‖.
    pub(super) norm_rz: T,
    /// ‖Dx‖.
    pub(super) norm_x: T,
    /// ‖Ez‖.
    pub(super) norm_z: T,
    /// ‖E⁻¹s‖.
    pub(super) norm_s: T,
}

impl<T: Float, const N: usize, const M: usize> Residuals<T, N, M> {
    const fn new() -> Self {
        Self {
            rx: [T::ZERO; N],
            rz: [T::ZERO; M],
            rtau: T::ZERO,
            dot_qx: T::ZERO,
            dot_bz: T::ZERO,
            dot_sz: T::ZERO,
            dot_xpx: T::ZERO,
            norm_rx_inf: T::ZERO,
            norm_px: T::ZERO,
            norm_rz_inf: T::ZERO,
            norm_rx: T::ZERO,
            norm_rz: T::ZERO,
            norm_x: T::ZERO,
            norm_z: T::ZERO,
            norm_s: T::ZERO,
        }
    }
}

/// Ruiz scalings: the solver works on (c·DPD, c·Dq, EAD, Eb).
pub(super) struct Equilibration<T, const N: usize, const M: usize> {
    pub(super) d: [T; N],
    pub(super) e: [T; M],
    pub(super) c: T,
}

impl<T: Float, const N: usize, const M: usize> Equilibration<T, N, M> {
    const fn new() -> Self {
        Self {
            d: [T::ZERO; N],
            e: [T::ZERO; M],
            c: T::ZERO,
        }
    }
}

/// Nesterov–Todd scaling of every cone, stored by row: `w` (nonnegative:
/// √(s/z); second-order: η, then w̄₁ of the normalised scaling point w̄)
/// and `lambda` = Wz; and for each second-order cone, in the order of
/// [`ConeGroups`](super::ConeGroups) (by shape, then row), the values of
/// its scaling that the passes over the cones share ([`SocAux`]). `S` is
/// at least the number of second-order cones.
pub(super) struct Scaling<T, const M: usize, const S: usize> {
    pub(super) w: [T; M],
    pub(super) lambda: [T; M],
    pub(super) soc: [SocAux<T>; S],
}

impl<T: Float, const M: usize, const S: usize> Scaling<T, M, S> {
    const fn new() -> Self {
        Self {
            w: [T::ZERO; M],
            lambda: [T::ZERO; M],
            soc: [SocAux::ZERO; S],
        }
    }
}

/// What every pass over one second-order cone needs of its scaling and
/// of the iterate it was set at, computed once when the scaling is set
/// (each by the expression its users evaluated before: the same bits),
/// instead of a square root or a division per cone in each pass.
#[derive(Clone, Copy)]
pub(super) struct SocAux<T> {
    /// w̄₀ = √(1 + ‖w̄₁‖²).
    pub(super) w0: T,
    /// 1/(1 + w̄₀).
    pub(super) c1: T,
    /// 1/η.
    pub(super) ie: T,
    /// 1/λ₀.
    pub(super) il0: T,
    /// (z₀ − ‖z₁‖)(z₀ + ‖z₁‖) of the z the scaling was set at.
    pub(super) resz: T,
}

impl<T: Float> SocAux<T> {
    /// All zero (a solver's storage before its first solve).
    pub(super) const ZERO: Self = Self {
        w0: T::ZERO,
        c1: T::ZERO,
        ie: T::ZERO,
        il0: T::ZERO,
        resz: T::ZERO,
    };
}

/// Vectors of the KKT solves (clarabel's `DefaultKKTSystem` and
/// `DirectLDLKKTSolver` work vectors, cut to what one refined solve needs).
pub(super) struct KktWork<T, const D: usize> {
    /// Solution [x₂; z₂] of K[x₂; z₂] = [−q; b] at the current scaling.
    pub(super) xz2: [T; D],
    /// Right-hand side, then refinement residual, in KKT order (the
    /// correction is at the end of the factor storage); scratch outside
    /// the solves.
    pub(super) e: [T; D],
    /// Whether the step solves of this factorisation refine.
    pub(super) refine_steps: bool,
    /// (qᵀx₂, bᵀz₂, x₂ᵀPx₂) of the current [x₂; z₂], shared by the
    /// iteration's two step solves.
    pub(super) dots2: [T; 3],
    /// ‖[−q; b]‖∞ of the equilibrated data: the size of the right-hand
    /// side of every iteration's [x₂; z₂] solve, taken once per solve.
    pub(super) norm_qb: T,
    /// (τ, κ) of the previous iterate, when the scalar keeps it
    /// ([`Float::KEEPS_ITERATE`](super::Float::KEEPS_ITERATE)); its x and
    /// s are in `e` then, its z at the end of the factor storage.
    pub(super) prev_tau_kappa: [T; 2],
}

impl<T: Float, const D: usize> KktWork<T, D> {
    const fn new() -> Self {
        Self {
            xz2: [T::ZERO; D],
            e: [T::ZERO; D],
            refine_steps: false,
            dots2: [T::ZERO; 3],
            norm_qb: T::ZERO,
            prev_tau_kappa: [T::ZERO; 2],
        }
    }
}
