//! Fixed-size storage of one solver: iterates, directions, residuals,
//! scalings and the KKT factor.

use super::Float;

/// Storage for a problem with `N` variables, `M` rows, KKT dimension
/// `D = N + M` and `F` factor entries. Const-constructible, so a solver can
/// live in a `static`.
///
/// During a solve `x`, `s`, `z` hold the equilibrated iterate of the
/// homogeneous embedding; when [`solve`](super::solve) returns they hold the
/// solution in the caller's units (or the infeasibility certificate,
/// normalised by κ, as clarabel does).
pub struct Workspace<T, const N: usize, const M: usize, const D: usize, const F: usize> {
    /// Primal solution (unscaled).
    pub x: [T; N],
    /// Slacks (unscaled).
    pub s: [T; M],
    /// Duals (unscaled).
    pub z: [T; M],
    /// KKT factor storage.
    pub factor: [T; F],
    /// τ of the homogeneous embedding (1 after a successful solve's unscaling).
    pub(super) tau: T,
    /// κ of the homogeneous embedding.
    pub(super) kappa: T,
    /// Search direction (clarabel's `step_lhs`).
    pub(super) step: Dir<T, N, M>,
    /// Right-hand side of the Newton system (clarabel's `step_rhs`).
    pub(super) rhs: Dir<T, N, M>,
    /// Previous iterate, restored on insufficient progress.
    pub(super) prev: Dir<T, N, M>,
    /// Residuals of the current iterate.
    pub(super) res: Residuals<T, N, M>,
    /// Ruiz equilibration.
    pub(super) equil: Equilibration<T, N, M>,
    /// Nesterov–Todd scalings of the cones.
    pub(super) scaling: Scaling<T, M>,
    /// Vectors of the KKT solves.
    pub(super) kkt: KktWork<T, N, M, D>,
}

impl<T: Float, const N: usize, const M: usize, const D: usize, const F: usize> Workspace<T, N, M, D, F> {
    /// Zeroed storage.
    pub const fn new() -> Self {
        Self {
            x: [T::ZERO; N],
            s: [T::ZERO; M],
            z: [T::ZERO; M],
            factor: [T::ZERO; F],
            tau: T::ONE,
            kappa: T::ONE,
            step: Dir::new(),
            rhs: Dir::new(),
            prev: Dir::new(),
            res: Residuals::new(),
            equil: Equilibration::new(),
            scaling: Scaling::new(),
            kkt: KktWork::new(),
        }
    }
}

impl<T: Float, const N: usize, const M: usize, const D: usize, const F: usize> Default for Workspace<T, N, M, D, F> {
    fn default() -> Self {
        Self::new()
    }
}

/// A point or direction (x, s, z, τ, κ) of the embedding.
pub(super) struct Dir<T, const N: usize, const M: usize> {
    pub(super) x: [T; N],
    pub(super) s: [T; M],
    pub(super) z: [T; M],
    pub(super) tau: T,
    pub(super) kappa: T,
}

impl<T: Float, const N: usize, const M: usize> Dir<T, N, M> {
    const fn new() -> Self {
        Self {
            x: [T::ZERO; N],
            s: [T::ZERO; M],
            z: [T::ZERO; M],
            tau: T::ZERO,
            kappa: T::ZERO,
        }
    }
}

/// Residuals and inner products of the current iterate (clarabel's
/// `DefaultResiduals`), in the equilibrated problem.
pub(super) struct Residuals<T, const N: usize, const M: usize> {
    /// −Px − Aᵀz − qτ.
    pub(super) rx: [T; N],
    /// Ax + s − bτ.
    pub(super) rz: [T; M],
    /// qᵀx + bᵀz + κ + xᵀPx/τ.
    pub(super) rtau: T,
    /// −Aᵀz.
    pub(super) rx_inf: [T; N],
    /// Ax + s.
    pub(super) rz_inf: [T; M],
    /// Px.
    pub(super) px: [T; N],
    pub(super) dot_qx: T,
    pub(super) dot_bz: T,
    pub(super) dot_sz: T,
    pub(super) dot_xpx: T,
}

impl<T: Float, const N: usize, const M: usize> Residuals<T, N, M> {
    const fn new() -> Self {
        Self {
            rx: [T::ZERO; N],
            rz: [T::ZERO; M],
            rtau: T::ONE,
            rx_inf: [T::ZERO; N],
            rz_inf: [T::ZERO; M],
            px: [T::ZERO; N],
            dot_qx: T::ZERO,
            dot_bz: T::ZERO,
            dot_sz: T::ZERO,
            dot_xpx: T::ZERO,
        }
    }
}

/// Ruiz scalings: the solver works on (c·DPD, c·Dq, EAD, Eb).
pub(super) struct Equilibration<T, const N: usize, const M: usize> {
    pub(super) d: [T; N],
    pub(super) dinv: [T; N],
    pub(super) e: [T; M],
    pub(super) einv: [T; M],
    pub(super) c: T,
}

impl<T: Float, const N: usize, const M: usize> Equilibration<T, N, M> {
    const fn new() -> Self {
        Self {
            d: [T::ONE; N],
            dinv: [T::ONE; N],
            e: [T::ONE; M],
            einv: [T::ONE; M],
            c: T::ONE,
        }
    }
}

/// Nesterov–Todd scaling of every cone, stored by row: `w` (nonnegative:
/// √(s/z); second-order: the normalised scaling point w̄), `lambda` = Wz, and
/// `eta` (second-order only, at the cone's first row).
pub(super) struct Scaling<T, const M: usize> {
    pub(super) w: [T; M],
    pub(super) lambda: [T; M],
    pub(super) eta: [T; M],
}

impl<T: Float, const M: usize> Scaling<T, M> {
    const fn new() -> Self {
        Self {
            w: [T::ONE; M],
            lambda: [T::ZERO; M],
            eta: [T::ONE; M],
        }
    }
}

/// Vectors of the reduced KKT solves (clarabel's `DefaultKKTSystem` and
/// `DirectLDLKKTSolver` work vectors).
pub(super) struct KktWork<T, const N: usize, const M: usize, const D: usize> {
    pub(super) x1: [T; N],
    pub(super) z1: [T; M],
    pub(super) x2: [T; N],
    pub(super) z2: [T; M],
    pub(super) workx: [T; N],
    pub(super) workz: [T; M],
    pub(super) work_conic: [T; M],
    pub(super) lin: LinWork<T, D>,
}

impl<T: Float, const N: usize, const M: usize, const D: usize> KktWork<T, N, M, D> {
    const fn new() -> Self {
        Self {
            x1: [T::ZERO; N],
            z1: [T::ZERO; M],
            x2: [T::ZERO; N],
            z2: [T::ZERO; M],
            workx: [T::ZERO; N],
            workz: [T::ZERO; M],
            work_conic: [T::ZERO; M],
            lin: LinWork::new(),
        }
    }
}

/// Full-length (n + m) vectors of one linear solve with refinement, in KKT
/// order except `y`, which is in pivot order.
pub(super) struct LinWork<T, const D: usize> {
    /// Right-hand side.
    pub(super) b: [T; D],
    /// Solution.
    pub(super) x: [T; D],
    /// Refinement residual.
    pub(super) e: [T; D],
    /// Refinement candidate.
    pub(super) dx: [T; D],
    /// Permuted vector handed to the generated solve.
    pub(super) y: [T; D],
}

impl<T: Float, const D: usize> LinWork<T, D> {
    const fn new() -> Self {
        Self {
            b: [T::ZERO; D],
            x: [T::ZERO; D],
            e: [T::ZERO; D],
            dx: [T::ZERO; D],
            y: [T::ZERO; D],
        }
    }
}
