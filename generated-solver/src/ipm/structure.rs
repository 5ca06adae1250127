//! What a spec fixes: dimensions, cones, sparsity, the KKT layout and the
//! generated factorisation.

use super::Float;

/// Kind of one cone of K.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConeKind {
    /// {0}ⁿ: equality rows, s = 0.
    Zero,
    /// ℝ₊ⁿ: inequality rows.
    Nonneg,
    /// {(t, w) : ‖w‖ ≤ t}, t first.
    Soc,
}

/// One cone of K: rows `offset .. offset + dim` of A.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cone {
    /// Kind.
    pub kind: ConeKind,
    /// First row.
    pub offset: u32,
    /// Number of rows (16 bits: 8 bytes a cone in flash, not 12).
    pub dim: u16,
}

/// Parameters of the pivot guard used by the generated factorisation
/// (clarabel's dynamic regularisation).
#[derive(Clone, Copy, Debug)]
pub struct Pivot<T> {
    /// A pivot whose signed value is at most this is replaced.
    pub eps: T,
    /// Magnitude of the replacement.
    pub delta: T,
}

/// Checks one pivot of the quasi-definite factorisation: pivots of variable
/// columns must be positive, pivots of constraint rows negative. A pivot with
/// the wrong sign or too small is replaced by ±`delta` and counted.
#[inline(always)]
pub fn pivot<T: Float>(d: T, positive: bool, p: &Pivot<T>, count: &mut u32) -> T {
    let signed = if positive { d } else { -d };
    if signed > p.eps {
        d
    } else {
        *count += 1;
        if positive { p.delta } else { -p.delta }
    }
}

/// The `W` values of `f` from `base`, as an array, or `None` if `f` is too
/// short: how generated code takes one stage's window of a vector or of the
/// factor storage, so that its constant indices need no bounds checks.
#[inline]
pub fn window<T, const W: usize>(f: &[T], base: usize) -> Option<&[T; W]> {
    f.get(base..base.checked_add(W)?)?.try_into().ok()
}

/// Mutable [`window`].
#[inline]
pub fn window_mut<T, const W: usize>(f: &mut [T], base: usize) -> Option<&mut [T; W]> {
    f.get_mut(base..base.checked_add(W)?)?.try_into().ok()
}

/// The quasi-definite KKT matrix [P + δI, Aᵀ; A, −(WᵀW + δI)] of one spec,
/// factorised by generated code.
///
/// KKT index `j < n` is variable `j`, index `n + i` is row `i` of A. The
/// factor storage (`F` values) holds the permuted matrix column by column,
/// each column's diagonal first and then its strictly lower entries; the
/// generated `factor` overwrites it in place with D⁻¹ (the inverse pivots,
/// on the diagonals) and L (below). Positions below are indices into that
/// storage.
#[derive(Clone, Copy)]
pub struct KktLayout<T: Float + 'static> {
    /// Position of the diagonal of each KKT index (original order), `n + m`.
    pub diag: &'static [u32],
    /// Position of each entry of P (same order as [`Structure::p_row`]);
    /// diagonal entries of P map to the diagonal's position.
    pub p_pos: &'static [u32],
    /// Position of each entry of A (same order as [`Structure::a_row`]);
    /// empty when [`Structure::a_products`] stores A
    /// ([`AKernels::scatter`]).
    pub a_pos: &'static [u32],
    /// For each second-order cone in order, the positions of its block's
    /// strictly upper pairs (0,1), (0,2), …, (0,d−1), (1,2), …, (d−2,d−1).
    pub soc_pos: &'static [u32],
    /// In-place LDLᵀ of the assembled storage, leaving D⁻¹ on the diagonals
    /// and L below; returns how many pivots were replaced by [`pivot`], or
    /// `u32::MAX` if a pivot (after the guard) is not finite.
    pub factor: Factor<T::Wide>,
    /// Solves L D Lᵀ y = r in place from the factored storage, `y` in KKT
    /// order (length n + m): the generated solves fold the pivot order into
    /// their indices.
    pub solve: Solve<T::Wide>,
    /// `solve` for two right-hand sides in one pass over the factor, each
    /// result the same to the bit as `solve`'s; `None`: two calls of `solve`
    /// (always, for an f32 solver, whose solves go through the factor
    /// storage's f64 vector one at a time: see [`Workspace`](super::Workspace)).
    pub solve2: Option<Solve2<T::Wide>>,
    /// Adds δ to the variables' diagonals and subtracts it from the rows'
    /// in the factor storage, by generated code; `None`: through
    /// [`KktLayout::diag`].
    pub regularize: Option<Regularize<T::Wide>>,
}

/// [`KktLayout::factor`]: `(factor storage, pivot guard)`, in the factor's
/// scalar.
pub type Factor<T> = fn(&mut [T], &Pivot<T>) -> u32;

/// [`KktLayout::solve`]: `(factor, y)`, `y` solved in place.
pub type Solve<T> = fn(&[T], &mut [T]);

/// [`KktLayout::regularize`]: `(factor, δ)`.
pub type Regularize<T> = fn(&mut [T], T);

/// [`KktLayout::solve2`]: `(factor, y, y2)`, each of `y` and `y2` solved in
/// place.
pub type Solve2<T> = fn(&[T], &mut [T], &mut [T]);

/// Both products with A in one pass over its values `a` (order of
/// [`Structure::a_row`]): `yc ← yc − Aᵀ xr` and `yr ← yr + A xc` (the `add`
/// kernel) or `yr ← yr − A xc` (`sub`). Entries whose vectors are too short
/// are skipped.
pub type AProducts<T> = fn(a: &[T], yc: &mut [T], xr: &[T], yr: &mut [T], xc: &[T]);

/// One pass of equilibration over A's values `a`: each value v of row r and
/// column c becomes v·ew[r]·dw[c] (in the `scale` kernel; the `norms`
/// kernel leaves it), and |v| goes into the maxima `enorm[r]` and
/// `dnorm[c]`. Arguments: `(a, dw, ew, dnorm, enorm)`.
pub type AScaleNorms<T> = fn(a: &mut [T], dw: &[T], ew: &[T], dnorm: &mut [T], enorm: &mut [T]);

/// A's rows rescaled in place: each value v of row r becomes v·ew[r].
/// Arguments: `(a, ew)`.
pub type AScaleRows<T> = fn(a: &mut [T], ew: &[T]);

/// A's values `a` (order of [`Structure::a_row`]) stored at their
/// positions in the factor storage `factor`, which the generated kernel
/// has as constants (so the spec emits no [`KktLayout::a_pos`]).
/// Arguments: `(a, factor)`.
pub type AScatter<T> = fn(a: &[T], factor: &mut [<T as Float>::Wide]);

/// A spec's generated kernels over A, its triplets unrolled stage by stage:
/// with them a spec needs A's pattern nowhere else, so it emits empty
/// [`Structure::a_row`] and [`Structure::a_col`] (on the Cortex-M7, 8 bytes
/// of flash per entry of A saved).
#[derive(Clone, Copy)]
pub struct AKernels<T: Float + 'static> {
    /// Stored entries of A, the length of the values the kernels take
    /// (the pattern's length when the spec emits one).
    pub nnz: usize,
    /// Both products, `[add, sub]`.
    pub both: [AProducts<T>; 2],
    /// Equilibration passes, `[norms, scale]`.
    pub scale_norms: [AScaleNorms<T>; 2],
    /// The rows' rescaling that gives each second-order cone one scaling.
    pub scale_rows: AScaleRows<T>,
    /// A into the KKT factor storage, every iteration's assembly.
    pub scatter: AScatter<T>,
}

/// The cones of a spec sorted by shape: a pass whose result does not
/// depend on the order of the cones runs one loop per shape, the dimension
/// a constant, instead of dispatching on every cone. Each list keeps row
/// order. `cargo xtask gen` emits it beside [`Structure::cones`].
#[derive(Clone, Copy, Debug)]
pub struct ConeGroups {
    /// (offset, dimension) of each zero cone.
    pub zero: &'static [[u32; 2]],
    /// (offset, dimension) of each nonnegative cone (one-row second-order
    /// cones included, as the solver treats them).
    pub nonneg: &'static [[u32; 2]],
    /// (offset, index of the cone's first pair in [`KktLayout::soc_pos`])
    /// of each second-order cone of dimension 2, 3 and 4.
    pub soc: [&'static [[u32; 2]]; 3],
    /// (offset, dimension, first pair) of each larger second-order cone.
    pub soc_other: &'static [[u32; 3]],
}

/// Everything a spec fixes about its problem family.
#[derive(Clone, Copy)]
pub struct Structure<T: Float + 'static> {
    /// Number of variables.
    pub n: usize,
    /// Number of rows of A.
    pub m: usize,
    /// Cones of K, in row order, covering rows 0..m.
    pub cones: &'static [Cone],
    /// Row of each stored entry of P (upper triangle: row ≤ column).
    pub p_row: &'static [u32],
    /// Column of each stored entry of P.
    pub p_col: &'static [u32],
    /// Row of each stored entry of A; empty when [`Structure::a_products`]
    /// has A's pattern as constants.
    pub a_row: &'static [u32],
    /// Column of each stored entry of A; empty with `a_row`.
    pub a_col: &'static [u32],
    /// Generated kernels over A's values; `None` takes them from the
    /// triplets.
    pub a_products: Option<AKernels<T>>,
    /// [`Structure::cones`] by shape.
    pub cone_groups: ConeGroups,
    /// KKT layout and the generated factorisation.
    pub kkt: KktLayout<T>,
}

/// Values of one problem instance, as evaluated from the parameters. The
/// runtime may scale them in place (equilibration); they are re-evaluated
/// before every solve.
pub struct Data<'a, T> {
    /// Values of P's entries (order of [`Structure::p_row`]).
    pub p: &'a mut [T],
    /// Linear cost, n.
    pub q: &'a mut [T],
    /// Values of A's entries (order of [`Structure::a_row`]).
    pub a: &'a mut [T],
    /// Right-hand side, m.
    pub b: &'a mut [T],
}
