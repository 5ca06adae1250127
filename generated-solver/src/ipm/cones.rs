//! The zero, nonnegative and second-order cones: Nesterov–Todd scaling,
//! Jordan-algebra products, step lengths and interior shifts, ported from
//! clarabel's `solver/core/cones/{zerocone, nonnegativecone, socone,
//! symmetric_common, compositecone}.rs`.
//!
//! Every per-iteration operation is one pass over the cones, by shape
//! ([`ConeGroups`]: one loop per shape, no dispatch per cone). Second-order
//! kernels are written once over slices and instantiated for dimensions 2,
//! 3 and 4 (fixed-size windows, where everything stays in registers) besides
//! the general one. A second-order cone's scaling is stored in its rows of
//! [`Scaling::w`] as (η, w̄₁): w̄₀ = √(1 + ‖w̄₁‖²) is recomputed where needed,
//! as clarabel computes it.

use core::ops::Range;

use super::linalg::{dot_seq as dot, fill, norm};
use super::workspace::{Scaling, SocAux};
use super::{Cone, ConeGroups, ConeKind, Float, window, window_mut};

/// Kind of a cone as the solver treats it: clarabel folds a one-row
/// second-order cone into the nonnegative orthant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// {0}.
    Zero,
    /// ℝ₊.
    Nonneg,
    /// Second-order cone of dimension ≥ 2.
    Soc,
}

/// One nonempty cone: its kind and rows.
#[derive(Clone, Copy, Debug)]
pub(super) struct Block {
    pub(super) kind: Kind,
    pub(super) off: usize,
    pub(super) dim: usize,
}

impl Block {
    /// Rows of the cone.
    #[inline]
    pub(super) fn range(&self) -> Range<usize> {
        self.off..self.off.saturating_add(self.dim)
    }
}

/// The cones of `cones`, in order; every one is nonempty (checked once per
/// solve by `validate::structure`, so no pass filters them).
#[inline]
pub(super) fn blocks(cones: &[Cone]) -> impl Iterator<Item = Block> + '_ {
    cones.iter().map(|c| {
        let dim = c.dim as usize;
        let kind = match c.kind {
            ConeKind::Zero => Kind::Zero,
            ConeKind::Nonneg => Kind::Nonneg,
            ConeKind::Soc if dim == 1 => Kind::Nonneg,
            ConeKind::Soc => Kind::Soc,
        };
        Block {
            kind,
            off: c.offset as usize,
            dim,
        }
    })
}

/// The list of [`ConeGroups`] a cone belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Group {
    /// `zero`.
    Zero,
    /// `nonneg` (one-row second-order cones too).
    Nonneg,
    /// `soc[k]`: second-order, dimension k + 2.
    Soc(usize),
    /// `soc_other`.
    SocOther,
}

/// One cone as [`ConeGroups`] lists it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Grouped {
    pub(super) group: Group,
    pub(super) off: u32,
    pub(super) dim: u32,
    /// Index of its first strictly upper pair in `soc_pos` (second-order
    /// cones; the count so far otherwise).
    pub(super) pair: u32,
}

/// The cones of `cones` in row order, each with the group it belongs to
/// and its first pair: the one rule `ConeGroups` is built by (`None` once
/// the pair count overflows).
pub(super) fn grouped(cones: &[Cone]) -> impl Iterator<Item = Option<Grouped>> + '_ {
    cones.iter().scan(Some(0u32), |pairs, c| {
        let pair = (*pairs)?;
        let group = match c.kind {
            ConeKind::Zero => Group::Zero,
            ConeKind::Nonneg => Group::Nonneg,
            ConeKind::Soc if c.dim <= 1 => Group::Nonneg,
            ConeKind::Soc if c.dim <= 4 => Group::Soc(c.dim as usize - 2),
            ConeKind::Soc => Group::SocOther,
        };
        if matches!(group, Group::Soc(_) | Group::SocOther) {
            let d = u32::from(c.dim);
            *pairs = d.checked_mul(d - 1).and_then(|p| pair.checked_add(p / 2));
        }
        Some(Some(Grouped {
            group,
            off: c.offset,
            dim: u32::from(c.dim),
            pair,
        }))
    })
}

/// Degree ν of K: rows of nonnegative cones plus one per second-order cone.
pub(super) fn degree(cones: &[Cone]) -> usize {
    blocks(cones).fold(0usize, |acc, b| {
        acc.saturating_add(match b.kind {
            Kind::Zero => 0,
            Kind::Nonneg => b.dim,
            Kind::Soc => 1,
        })
    })
}

/// Splits `v` into its first entry and the rest.
#[inline(always)]
fn head<T>(v: &[T]) -> Option<(&T, &[T])> {
    v.split_first()
}

/// (z₀ − ‖z₁‖)(z₀ + ‖z₁‖).
#[inline(always)]
fn soc_residual<T: Float>(z: &[T]) -> T {
    match head(z) {
        Some((&z0, z1)) => {
            let n = norm(z1);
            (z0 - n) * (z0 + n)
        }
        None => T::ZERO,
    }
}

/// √(soc_residual(z)) if positive, else 0.
#[inline(always)]
fn sqrt_soc_residual<T: Float>(z: &[T]) -> T {
    let r = soc_residual(z);
    if r > T::ZERO { r.sqrt() } else { T::ZERO }
}

/// (η, w̄₁) of a second-order cone from its rows of [`Scaling::w`]
/// (w̄₀ is in its [`SocAux`]).
#[inline(always)]
fn soc_w<T: Float>(w: &[T]) -> (T, &[T]) {
    match w.split_first() {
        Some((&eta, w1)) => (eta, w1),
        None => (T::ONE, &[]),
    }
}

/// The number of second-order cones in each group of `g`, in the order
/// every pass visits them: `g.soc[0..3]`, then `g.soc_other`.
#[inline(always)]
pub(super) fn soc_group_lens(g: &ConeGroups) -> [usize; 4] {
    [g.soc[0].len(), g.soc[1].len(), g.soc[2].len(), g.soc_other.len()]
}

/// `aux` cut into the [`SocAux`] of each group of second-order cones of
/// `g` ([`soc_group_lens`]; a group's slice is shorter than the group only
/// if `aux` is, which validation excludes).
#[inline(always)]
fn aux_groups<'a, A>(g: &ConeGroups, mut aux: &'a [A]) -> [&'a [A]; 4] {
    soc_group_lens(g).map(|n| {
        let (head, tail) = aux.split_at(n.min(aux.len()));
        aux = tail;
        head
    })
}

/// Mutable [`aux_groups`].
#[inline(always)]
fn aux_groups_mut<'a, A>(g: &ConeGroups, mut aux: &'a mut [A]) -> [&'a mut [A]; 4] {
    soc_group_lens(g).map(|n| {
        let rest = core::mem::take(&mut aux);
        let (head, tail) = rest.split_at_mut(n.min(rest.len()));
        aux = tail;
        head
    })
}

/// How [`scale_and_write_blocks`] sets the scaling.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum ScaleAt<'a, T> {
    /// W = I (the initial point).
    Identity,
    /// The Nesterov–Todd scaling at (s, z).
    Point(&'a [T], &'a [T]),
}

/// Sets the scaling of every cone and writes the blocks −WᵀW into the
/// factor storage: the diagonal of row i at `zdiag[i]`, the strictly upper
/// pairs of each second-order cone at `soc_pos` (from the first pair its
/// [`ConeGroups`] entry names), by shape. Returns the
/// ∞-norm of the blocks' diagonals (NaN if one is NaN), or `None` if some
/// second-order (s, z) or scaling point is not interior.
pub(super) fn scale_and_write_blocks<T: Float, const M: usize, const S: usize>(
    g: &ConeGroups,
    at: ScaleAt<'_, T>,
    sc: &mut Scaling<T, M, S>,
    factor: &mut [T::Wide],
    zdiag: &[u32],
    soc_pos: &[u32],
) -> Option<T> {
    let mut diag = DiagNorm {
        max: T::ZERO,
        nan: false,
    };
    let Scaling { w, lambda, soc } = sc;
    let [aux2, aux3, aux4, aux_other] = aux_groups_mut(g, soc);
    for &[off, dim] in g.nonneg {
        let r = span(off, dim);
        let (Some(w), Some(lam), Some(pos)) = (w.get_mut(r.clone()), lambda.get_mut(r.clone()), zdiag.get(r.clone()))
        else {
            return None;
        };
        match at {
            ScaleAt::Identity => fill(w, T::ONE),
            ScaleAt::Point(s, z) => {
                let (Some(s), Some(z)) = (s.get(r.clone()), z.get(r)) else {
                    return None;
                };
                for (((l, w), &s), &z) in lam.iter_mut().zip(w.iter_mut()).zip(s).zip(z) {
                    *l = (s * z).sqrt();
                    *w = *l / z;
                }
            }
        }
        for (&wi, &p) in w.iter().zip(pos) {
            let h = wi * wi;
            diag.see(h);
            put(factor, p, -h);
        }
    }
    macro_rules! fixed {
        ($k:literal, $list:expr, $aux:expr) => {
            for (&[off, first], a) in $list.iter().zip($aux.iter_mut()) {
                let o = off as usize;
                let (Some(w), Some(lam), Some(pos), Some(pairs)) = (
                    window_mut::<T, $k>(w, o),
                    window_mut::<T, $k>(lambda, o),
                    window::<u32, $k>(zdiag, o),
                    window::<u32, { $k * ($k - 1) / 2 }>(soc_pos, first as usize),
                ) else {
                    return None;
                };
                soc_scale_and_write(at, o, w, lam, a, pos, pairs, factor, &mut diag)?;
            }
        };
    }
    fixed!(2, g.soc[0], aux2);
    fixed!(3, g.soc[1], aux3);
    fixed!(4, g.soc[2], aux4);
    for (&[off, dim, first], a) in g.soc_other.iter().zip(aux_other.iter_mut()) {
        let r = span(off, dim);
        let npairs = (dim as usize).saturating_mul((dim as usize).saturating_sub(1)) / 2;
        let pr = (first as usize)..(first as usize).saturating_add(npairs);
        let (Some(w), Some(lam), Some(pos), Some(pairs)) = (
            w.get_mut(r.clone()),
            lambda.get_mut(r.clone()),
            zdiag.get(r.clone()),
            soc_pos.get(pr),
        ) else {
            return None;
        };
        soc_scale_and_write(at, off as usize, w, lam, a, pos, pairs, factor, &mut diag)?;
    }
    Some(if diag.nan { T::NAN } else { diag.max })
}

/// The ∞-norm of the blocks' diagonals as they are written, NaN flagged.
struct DiagNorm<T> {
    max: T,
    nan: bool,
}

impl<T: Float> DiagNorm<T> {
    #[inline(always)]
    fn see(&mut self, v: T) {
        self.nan |= v.is_nan();
        // a NaN is flagged above; a plain comparison keeps the chain of
        // dependent maxima one instruction per row
        let a = v.abs();
        if a > self.max {
            self.max = a;
        }
    }
}

/// Writes `v` at position `p` of the factor storage (if it is there), in
/// the factor's precision.
#[inline(always)]
fn put<T: Float>(factor: &mut [T::Wide], p: u32, v: T) {
    if let Some(f) = factor.get_mut(p as usize) {
        *f = v.widen();
    }
}

/// [`scale_and_write_blocks`] on the second-order cone at row `off`: its
/// scaling (`w`, `lam`, `aux`), then its block at `pos` and `pairs`;
/// `None` if (s, z) is not interior.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn soc_scale_and_write<T: Float>(
    at: ScaleAt<'_, T>,
    off: usize,
    w: &mut [T],
    lam: &mut [T],
    aux: &mut SocAux<T>,
    pos: &[u32],
    pairs: &[u32],
    factor: &mut [T::Wide],
    diag: &mut DiagNorm<T>,
) -> Option<()> {
    let (eta, w0) = match at {
        ScaleAt::Identity => {
            fill(w, T::ZERO);
            if let Some(w0) = w.first_mut() {
                *w0 = T::ONE;
            }
            // λ and z are not used at the identity (only products with W)
            *aux = SocAux {
                w0: T::ONE,
                c1: (T::ONE + T::ONE).recip(),
                ie: T::ONE,
                il0: T::ONE,
                resz: T::ONE,
            };
            (T::ONE, T::ONE)
        }
        ScaleAt::Point(s, z) => {
            let r = off..off.saturating_add(w.len());
            let (Some(s), Some(z)) = (s.get(r.clone()), z.get(r)) else {
                return None;
            };
            let (eta, w0) = soc_update_scaling(s, z, w, lam)?;
            *aux = SocAux {
                w0,
                c1: (T::ONE + w0).recip(),
                ie: eta.recip(),
                il0: lam.first().copied().unwrap_or(T::ONE).recip(),
                resz: soc_residual(z),
            };
            (eta, w0)
        }
    };
    let w1 = w.get(1..).unwrap_or(&[]);
    diag.see(soc_write_block(w0, w1, eta, pos, pairs, &mut |p, v| {
        put::<T>(factor, p, v)
    }));
    Some(())
}

/// Writes −WᵀW of one second-order cone with scaling (η, w̄₀, w̄₁) (entries
/// rounded as clarabel's dense `get_Hs`): the diagonal at `pos`, the
/// strictly upper pairs at `pairs` in order (0,1), (0,2), …; returns the
/// ∞-norm of the diagonal (NaN if one is NaN).
#[inline(always)]
fn soc_write_block<T: Float>(w0: T, w1: &[T], eta: T, pos: &[u32], pairs: &[u32], put: &mut impl FnMut(u32, T)) -> T {
    let e2 = eta * eta;
    let mut maxd = T::ZERO;
    let mut nan = false;
    let d = pos.len().min(w1.len() + 1);
    let mut k = 0;
    for (r, &p) in pos.iter().enumerate().take(d) {
        let wr = soc_w_at(w0, w1, r);
        let h = soc_diag_entry(wr, r == 0, e2);
        nan |= h.is_nan();
        maxd = maxd.fmax(h.abs());
        put(p, -h);
        for c in r + 1..d {
            if let Some(&q) = pairs.get(k) {
                put(q, -soc_offdiag_entry(wr, soc_w_at(w0, w1, c), e2));
            }
            k += 1;
        }
    }
    if nan { T::NAN } else { maxd }
}

/// w̄ᵢ of a second-order cone's scaling point (w̄₀, w̄₁), by index: with
/// the dimension fixed ([`soc_fixed`]) the callers' loops unroll and the
/// lookup folds away, where a chain of iterators did not.
#[inline(always)]
fn soc_w_at<T: Float>(w0: T, w1: &[T], i: usize) -> T {
    if i == 0 {
        w0
    } else {
        w1.get(i - 1).copied().unwrap_or(T::ZERO)
    }
}

/// Diagonal entry r of WᵀW (scaling point entry `wr`, η² = `e2`), rounded
/// as clarabel's dense `get_Hs`: the one definition [`soc_write_block`] and
/// [`soc_hs_map_assembled`] share, so the product rounds as the assembly.
#[inline(always)]
fn soc_diag_entry<T: Float>(wr: T, first: bool, e2: T) -> T {
    if first {
        let s2 = T::from_f64(core::f64::consts::SQRT_2);
        ((s2 * wr - T::ONE) * (s2 * wr + T::ONE)) * e2
    } else {
        (T::from_f64(2.0) * wr * wr + T::ONE) * e2
    }
}

/// Off-diagonal entry of WᵀW from scaling point entries `a`, `b` (row
/// first for the upper triangle), as [`soc_diag_entry`].
#[inline(always)]
fn soc_offdiag_entry<T: Float>(a: T, b: T, e2: T) -> T {
    (T::from_f64(2.0) * a * b) * e2
}

/// Second-order NT scaling (clarabel `SecondOrderCone::update_scaling`):
/// writes λ and (η, w̄₁) into the cone's rows, returns (η, w̄₀). The scaling
/// point is normalised once, from w′ = zscale·s + sscale·Jz (clarabel's
/// s/sscale + Jz/zscale times sscale·zscale), which keeps the chain of
/// square roots and divisions short.
#[inline(always)]
fn soc_update_scaling<T: Float>(s: &[T], z: &[T], w: &mut [T], lam: &mut [T]) -> Option<(T, T)> {
    let half = T::from_f64(0.5);
    let two = T::from_f64(2.0);
    let zscale = sqrt_soc_residual(z);
    let sscale = sqrt_soc_residual(s);
    if zscale == T::ZERO || sscale == T::ZERO {
        return None;
    }
    let (&s0, s1) = head(s)?;
    let (&z0, z1) = head(z)?;
    {
        let (w0, w1) = w.split_first_mut()?;
        *w0 = zscale * s0 + sscale * z0;
        for ((wi, &si), &zi) in w1.iter_mut().zip(s1).zip(z1) {
            *wi = zscale * si - sscale * zi;
        }
    }
    let wscale = sqrt_soc_residual(w);
    if wscale == T::ZERO {
        return None;
    }
    let rw = wscale.recip();
    let (w0, w1) = w.split_first_mut()?;
    for wi in w1.iter_mut() {
        *wi *= rw;
    }
    let w0bar = (T::ONE + dot(w1, w1)).sqrt();

    let rs = sscale.recip();
    let rz = zscale.recip();
    let eta = (sscale * rz).sqrt();
    // √(sscale·zscale) = η·zscale; γ = ‖s/sscale + Jz/zscale‖_J / 2
    let root = eta * zscale;
    let gamma = half * (wscale * rs * rz);
    let s0n = s0 * rs;
    let z0n = z0 * rz;
    let (l0, l1) = lam.split_first_mut()?;
    *l0 = gamma * root;
    let f = (s0n + z0n + two * gamma).recip() * root;
    let a = (gamma + z0n) * rs * f;
    let b = (gamma + s0n) * rz * f;
    for ((li, &si), &zi) in l1.iter_mut().zip(s1).zip(z1) {
        *li = a * si + b * zi;
    }
    *w0 = eta;
    Some((eta, w0bar))
}

/// y_i ← f(y_i, (WᵀW x)_i) on one second-order cone with scaling
/// (η, w̄₀, w̄₁), by the rank-one form η²(2w̄(w̄ᵀx) − Jx).
#[inline(always)]
fn soc_hs_map<T: Float>(y: &mut [T], x: &[T], w0: T, w1: &[T], eta: T, f: &impl Fn(T, T) -> T) {
    let e2 = eta * eta;
    let (Some((y0, y1)), Some((&x0, x1))) = (y.split_first_mut(), head(x)) else {
        return;
    };
    let c = (w0 * x0 + dot(w1, x1)) * T::from_f64(2.0);
    *y0 = f(*y0, (c * w0 - x0) * e2);
    for ((yi, &wi), &xi) in y1.iter_mut().zip(w1).zip(x1) {
        *yi = f(*yi, (c * wi + xi) * e2);
    }
}

/// y_i ← f(y_i, (WᵀW x)_i) on one second-order cone with the block's
/// entries rounded exactly as [`soc_write_block`] assembles them, so that
/// refinement converges to the solution of the factored matrix (less δ):
/// the rank-one form rounds differently, and near the cone's boundary that
/// difference stalls the refinement.
#[inline(always)]
fn soc_hs_map_assembled<T: Float>(y: &mut [T], x: &[T], w0: T, w1: &[T], eta: T, f: &impl Fn(T, T) -> T) {
    let e2 = eta * eta;
    let d = w1.len() + 1;
    for (r, yr) in y.iter_mut().enumerate().take(d) {
        let wr = soc_w_at(w0, w1, r);
        let mut acc = T::ZERO;
        for (c, &xc) in x.iter().enumerate().take(d) {
            let wc = soc_w_at(w0, w1, c);
            let h = if r == c {
                soc_diag_entry(wr, r == 0, e2)
            } else if r < c {
                soc_offdiag_entry(wr, wc, e2)
            } else {
                soc_offdiag_entry(wc, wr, e2)
            };
            acc += h * xc;
        }
        *yr = f(*yr, acc);
    }
}

/// y_i ← f(y_i, (WᵀW x)_i) on every row (the zero cone's block is 0): with
/// the blocks rounded as they are assembled into the factor storage if
/// `ASSEMBLED` (the refinement residual's product), else by the cheaper
/// rank-one form (good to rounding, enough to decide whether to refine).
pub(super) fn hs_map<T: Float, const M: usize, const S: usize, const ASSEMBLED: bool>(
    g: &ConeGroups,
    sc: &Scaling<T, M, S>,
    y: &mut [T],
    x: &[T],
    f: impl Fn(T, T) -> T,
) {
    for &[off, dim] in g.nonneg {
        let r = span(off, dim);
        let (Some(y), Some(x), Some(w)) = (y.get_mut(r.clone()), x.get(r.clone()), sc.w.get(r)) else {
            continue;
        };
        for ((yi, &wi), &xi) in y.iter_mut().zip(w).zip(x) {
            *yi = f(*yi, (wi * wi) * xi);
        }
    }
    let [aux2, aux3, aux4, aux_other] = aux_groups(g, &sc.soc);
    let soc = |y: &mut [T], x: &[T], w: &[T], a: &SocAux<T>| {
        let (eta, w1) = soc_w(w);
        let w0 = a.w0;
        if ASSEMBLED {
            soc_hs_map_assembled(y, x, w0, w1, eta, &f);
        } else {
            soc_hs_map(y, x, w0, w1, eta, &f);
        }
    };
    macro_rules! fixed {
        ($k:literal, $list:expr, $aux:expr) => {
            for (&[off, _], a) in $list.iter().zip($aux) {
                let o = off as usize;
                if let (Some(y), Some(x), Some(w)) = (
                    window_mut::<T, $k>(y, o),
                    window::<T, $k>(x, o),
                    window::<T, $k>(&sc.w, o),
                ) {
                    soc(y, x, w, a);
                }
            }
        };
    }
    fixed!(2, g.soc[0], aux2);
    fixed!(3, g.soc[1], aux3);
    fixed!(4, g.soc[2], aux4);
    for (&[off, dim, _], a) in g.soc_other.iter().zip(aux_other) {
        let r = span(off, dim);
        if let (Some(y), Some(x), Some(w)) = (y.get_mut(r.clone()), x.get(r.clone()), sc.w.get(r)) {
            soc(y, x, w, a);
        }
    }
}

/// y ← W x (`inverse`: W⁻¹ x) on one second-order cone with scaling
/// (η, w̄₀, w̄₁); `c1` = 1/(1 + w̄₀), `ie` = 1/η.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn soc_mul_w<T: Float>(inverse: bool, y: &mut [T], x: &[T], w0: T, w1: &[T], eta: T, c1: T, ie: T) {
    let (Some((y0, y1)), Some((&x0, x1))) = (y.split_first_mut(), head(x)) else {
        return;
    };
    let zeta = dot(w1, x1);
    if inverse {
        let c = -x0 + zeta * c1;
        *y0 = ie * (w0 * x0 - zeta);
        for ((yi, &wi), &xi) in y1.iter_mut().zip(w1).zip(x1) {
            let t = (ie * c) * wi;
            *yi = ie * xi + t;
        }
    } else {
        let c = x0 + zeta * c1;
        *y0 = eta * (w0 * x0 + zeta);
        for ((yi, &wi), &xi) in y1.iter_mut().zip(w1).zip(x1) {
            let t = (eta * c) * wi;
            *yi = eta * xi + t;
        }
    }
}

/// y ← y ∘ z on one second-order cone (the arithmetic of [`soc_circ`]).
#[inline(always)]
fn soc_circ_into<T: Float>(y: &mut [T], z: &[T]) {
    let d = dot(y, z);
    let (Some((y0, y1)), Some((&z0, z1))) = (y.split_first_mut(), head(z)) else {
        return;
    };
    let y0v = *y0;
    *y0 = d;
    for (yi, &zi) in y1.iter_mut().zip(z1) {
        *yi = y0v * zi + z0 * *yi;
    }
}

/// x ← y ∘ z on one second-order cone.
#[inline(always)]
fn soc_circ<T: Float>(x: &mut [T], y: &[T], z: &[T]) {
    let d = dot(y, z);
    let (Some((x0, x1)), Some((&y0, y1)), Some((&z0, z1))) = (x.split_first_mut(), head(y), head(z)) else {
        return;
    };
    *x0 = d;
    for ((xi, &yi), &zi) in x1.iter_mut().zip(y1).zip(z1) {
        *xi = y0 * zi + z0 * yi;
    }
}

/// The combined step's conic offset on one second-order cone:
/// `ds` ← Wᵀ(λ \ (λ∘λ + W⁻¹Δs ∘ WΔz − σμe)), Δs in `ds`, Δz in `dz`
/// (overwritten), `t1` scratch.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn soc_combined_offset<T: Float>(
    ds: &mut [T],
    dz: &mut [T],
    z: &[T],
    w: &[T],
    lam: &[T],
    a: &SocAux<T>,
    t1: &mut [T],
    sigma_mu: T,
) {
    let (eta, w1) = soc_w(w);
    let (w0, c1) = (a.w0, a.c1);
    soc_mul_w(false, t1, dz, w0, w1, eta, c1, a.ie);
    // dz ← W⁻¹Δs (Δz is in t1 as WΔz now), then
    // dz ← W⁻¹Δs ∘ WΔz − σμe + λ∘λ
    soc_mul_w(true, dz, ds, w0, w1, eta, c1, a.ie);
    soc_circ_into(dz, t1);
    soc_circ(t1, lam, lam);
    let mut first = true;
    for (d, &l) in dz.iter_mut().zip(t1.iter()) {
        if first {
            *d += -sigma_mu;
            first = false;
        }
        *d += l;
    }
    soc_ds_from_dz_offset(ds, dz, z, w1, lam, eta, a);
}

/// out ← Wᵀ(λ \ ds) on one second-order cone (clarabel
/// `SecondOrderCone::Δs_from_Δz_offset`), with c₁, 1/λ₀ and the residual
/// of z from `a`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn soc_ds_from_dz_offset<T: Float>(out: &mut [T], ds: &[T], z: &[T], w1: &[T], lam: &[T], eta: T, a: &SocAux<T>) {
    let (resz, c1, il0) = (a.resz, a.c1, a.il0);
    let (Some((&ds0, ds1)), Some((&z0, z1)), Some((&l0, l1)), Some((o0, o1))) =
        (head(ds), head(z), head(lam), out.split_first_mut())
    else {
        return;
    };
    let l1ds1 = dot(l1, ds1);
    let w1ds1 = dot(w1, ds1);
    let f = (l0 * ds0 - l1ds1) / resz;
    *o0 = (z0 * f + eta * w1ds1) * il0;
    let g = w1ds1 * c1;
    for (((oi, &zi), &dsi), &wi) in o1.iter_mut().zip(z1).zip(ds1).zip(w1) {
        *oi = (-zi * f + eta * (dsi + g * wi)) * il0;
    }
}

/// The conic offset of the combined step, cone by cone (by shape):
/// `ds` ← Wᵀ(λ \ (λ∘λ + W⁻¹Δs ∘ WΔz − σμe)) from the affine step (Δz in
/// `dz`, Δs in `ds`); `dz` and `t1` (at least as long as the largest
/// cone) are overwritten (scratch).
#[allow(clippy::too_many_arguments)]
pub(super) fn combined_offset<T: Float, const M: usize, const S: usize>(
    g: &ConeGroups,
    sc: &Scaling<T, M, S>,
    z: &[T],
    dz: &mut [T],
    ds: &mut [T],
    t1: &mut [T],
    sigma_mu: T,
) {
    for &[off, dim] in g.zero {
        if let Some(ds) = ds.get_mut(span(off, dim)) {
            fill(ds, T::ZERO);
        }
    }
    let [aux2, aux3, aux4, aux_other] = aux_groups(g, &sc.soc);
    for &[off, dim] in g.nonneg {
        let r = span(off, dim);
        let (Some(ds), Some(dz), Some(z), Some(lam)) = (
            ds.get_mut(r.clone()),
            dz.get(r.clone()),
            z.get(r.clone()),
            sc.lambda.get(r),
        ) else {
            continue;
        };
        // (W⁻¹Δs)(WΔz) = ΔsΔz on ℝ₊
        for (((dsi, &dzi), &zi), &li) in ds.iter_mut().zip(dz.iter()).zip(z).zip(lam) {
            let shift = *dsi * dzi + (-sigma_mu);
            *dsi = (shift + li * li) / zi;
        }
    }
    macro_rules! fixed {
        ($k:literal, $list:expr, $aux:expr) => {
            for (&[off, _], a) in $list.iter().zip($aux) {
                let o = off as usize;
                let (Some(ds), Some(dz), Some(z), Some(w), Some(lam)) = (
                    window_mut::<T, $k>(ds, o),
                    window_mut::<T, $k>(dz, o),
                    window::<T, $k>(z, o),
                    window::<T, $k>(&sc.w, o),
                    window::<T, $k>(&sc.lambda, o),
                ) else {
                    continue;
                };
                let mut t1 = [T::ZERO; $k];
                soc_combined_offset(ds, dz, z, w, lam, a, &mut t1, sigma_mu);
            }
        };
    }
    fixed!(2, g.soc[0], aux2);
    fixed!(3, g.soc[1], aux3);
    fixed!(4, g.soc[2], aux4);
    for (&[off, dim, _], a) in g.soc_other.iter().zip(aux_other) {
        let r = span(off, dim);
        let (Some(ds), Some(dz), Some(z), Some(w), Some(lam), Some(t1)) = (
            ds.get_mut(r.clone()),
            dz.get_mut(r.clone()),
            z.get(r.clone()),
            sc.w.get(r.clone()),
            sc.lambda.get(r),
            t1.get_mut(..dim as usize),
        ) else {
            continue;
        };
        soc_combined_offset(ds, dz, z, w, lam, a, t1, sigma_mu);
    }
}

#[cfg(feature = "centrality-correctors")]
/// Bounds of a centrality corrector's target (Gondzio): each eigenvalue of
/// the trial complementarity is moved into [`lo`, `hi`], by at most `hi`
/// downwards.
#[derive(Clone, Copy)]
pub(super) struct Target<T> {
    /// Least eigenvalue wanted (β_min σμ).
    pub(super) lo: T,
    /// Greatest eigenvalue wanted (β_max σμ).
    pub(super) hi: T,
}

#[cfg(feature = "centrality-correctors")]
impl<T: Float> Target<T> {
    /// The change that moves eigenvalue `v` into the target.
    #[inline(always)]
    pub(super) fn shift(&self, v: T) -> T {
        if v < self.lo {
            self.lo - v
        } else if v > self.hi {
            (self.hi - v).fmax(-self.hi)
        } else {
            T::ZERO
        }
    }
}

#[cfg(feature = "centrality-correctors")]
/// The largest second-order cone [`corrector_offset`] corrects.
const CORRECTED_DIM: usize = 16;

#[cfg(feature = "centrality-correctors")]
/// One second-order cone of [`corrector_offset`]; `t1`, `t2` and `r` are
/// scratch of the cone's dimension.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn soc_corrector_offset<T: Float>(
    ds: &mut [T],
    dz: &[T],
    z: &[T],
    w: &[T],
    lam: &[T],
    a: &SocAux<T>,
    alpha: T,
    target: &Target<T>,
    t1: &mut [T],
    t2: &mut [T],
    r: &mut [T],
) {
    let (eta, w1) = soc_w(w);
    let (w0, c1) = (a.w0, a.c1);
    let half = T::from_f64(0.5);
    // WΔz (t1) and W⁻¹Δs (t2); r the product of the trial scaled iterates
    // λ + αW⁻¹Δs and λ + αWΔz
    soc_mul_w(false, t1, dz, w0, w1, eta, c1, a.ie);
    soc_mul_w(true, t2, ds, w0, w1, eta, c1, a.ie);
    if let (Some((r0, r1)), Some((&l0, l1)), Some((&u0, u1)), Some((&v0, v1))) =
        (r.split_first_mut(), head(lam), head(t1), head(t2))
    {
        let (p0, q0) = (l0 + alpha * v0, l0 + alpha * u0);
        let mut d = p0 * q0;
        for (((ri, &li), &ui), &vi) in r1.iter_mut().zip(l1).zip(u1).zip(v1) {
            let (pi, qi) = (li + alpha * vi, li + alpha * ui);
            d += pi * qi;
            *ri = p0 * qi + q0 * pi;
        }
        *r0 = d;
    }
    // r ← its change to the target, eigenvalue by eigenvalue
    if let Some((r0, r1)) = r.split_first_mut() {
        let n1 = norm(r1);
        let up = target.shift(*r0 + n1);
        let down = target.shift(*r0 - n1);
        *r0 = half * (up + down);
        let f = if n1 > T::ZERO { half * (up - down) / n1 } else { T::ZERO };
        for ri in r1.iter_mut() {
            *ri *= f;
        }
    }
    // ds ← −Δs − WᵀWΔz − Wᵀ(λ \ r): the offset of the corrected direction
    soc_mul_w(false, t2, t1, w0, w1, eta, c1, a.ie);
    soc_ds_from_dz_offset(t1, r, z, w1, lam, eta, a);
    for ((d, &h), &c) in ds.iter_mut().zip(t2.iter()).zip(t1.iter()) {
        *d = -*d - h - c;
    }
}

#[cfg(feature = "centrality-correctors")]
/// [`corrector_offset`]'s vectors on some rows: Δs, Δz, z, w, λ.
type CorrectorRows<'a, T> = (&'a mut [T], &'a [T], &'a [T], &'a [T], &'a [T]);

#[cfg(feature = "centrality-correctors")]
/// The rows `r` of [`corrector_offset`]'s vectors.
#[inline(always)]
fn corrector_rows<'a, T, const M: usize, const S: usize>(
    r: Range<usize>,
    ds: &'a mut [T],
    dz: &'a [T],
    z: &'a [T],
    sc: &'a Scaling<T, M, S>,
) -> Option<CorrectorRows<'a, T>> {
    Some((
        ds.get_mut(r.clone())?,
        dz.get(r.clone())?,
        z.get(r.clone())?,
        sc.w.get(r.clone())?,
        sc.lambda.get(r)?,
    ))
}

#[cfg(feature = "centrality-correctors")]
/// The conic offset of a centrality-corrected direction (Gondzio's
/// corrector, on the Jordan algebra of each cone): from a finished
/// direction (Δz in `dz`, Δs in `ds`), the product of the NT-scaled trial
/// iterates λ + αWΔz and λ + αW⁻¹Δs has its eigenvalues moved into
/// `target`, and `ds` becomes the conic offset whose direction also makes
/// that change: Wᵀ(λ \ (d − r)) for the direction's own complementarity
/// right-hand side d and the change r. Since the direction satisfies its
/// linearised complementarity exactly, Wᵀ(λ \ d) = −Δs − WᵀWΔz, and no
/// earlier vector is needed.
#[allow(clippy::too_many_arguments)]
pub(super) fn corrector_offset<T: Float, const M: usize, const S: usize>(
    g: &ConeGroups,
    sc: &Scaling<T, M, S>,
    z: &[T],
    dz: &[T],
    ds: &mut [T],
    alpha: T,
    target: &Target<T>,
) {
    for &[off, dim] in g.zero {
        if let Some(ds) = ds.get_mut(span(off, dim)) {
            fill(ds, T::ZERO);
        }
    }
    let [aux2, aux3, aux4, aux_other] = aux_groups(g, &sc.soc);
    for &[off, dim] in g.nonneg {
        let Some((ds, dz, z, w, lam)) = corrector_rows(span(off, dim), ds, dz, z, sc) else {
            continue;
        };
        for ((((dsi, &dzi), &zi), &wi), &li) in ds.iter_mut().zip(dz).zip(z).zip(w).zip(lam) {
            let v = (li + alpha * (wi * dzi)) * (li + alpha * (*dsi / wi));
            let shift = target.shift(v);
            *dsi = -*dsi - wi * (wi * dzi) - shift / zi;
        }
    }
    macro_rules! fixed {
        ($k:literal, $list:expr, $aux:expr) => {
            for (&[off, _], a) in $list.iter().zip($aux) {
                let o = off as usize;
                let (Some(ds), Some(dz), Some(z), Some(w), Some(lam)) = (
                    window_mut::<T, $k>(ds, o),
                    window::<T, $k>(dz, o),
                    window::<T, $k>(z, o),
                    window::<T, $k>(&sc.w, o),
                    window::<T, $k>(&sc.lambda, o),
                ) else {
                    continue;
                };
                let (mut t1, mut t2, mut r) = ([T::ZERO; $k], [T::ZERO; $k], [T::ZERO; $k]);
                soc_corrector_offset(ds, dz, z, w, lam, a, alpha, target, &mut t1, &mut t2, &mut r);
            }
        };
    }
    fixed!(2, g.soc[0], aux2);
    fixed!(3, g.soc[1], aux3);
    fixed!(4, g.soc[2], aux4);
    for (&[off, dim, _], a) in g.soc_other.iter().zip(aux_other) {
        let Some((ds, dz, z, w, lam)) = corrector_rows(span(off, dim), ds, dz, z, sc) else {
            continue;
        };
        // cones up to CORRECTED_DIM rows are corrected in scratch on the
        // stack; larger ones keep their direction's offset
        let d = dim as usize;
        let (mut t1, mut t2, mut rr) = (
            [T::ZERO; CORRECTED_DIM],
            [T::ZERO; CORRECTED_DIM],
            [T::ZERO; CORRECTED_DIM],
        );
        if let (Some(t1), Some(t2), Some(rr)) = (t1.get_mut(..d), t2.get_mut(..d), rr.get_mut(..d)) {
            soc_corrector_offset(ds, dz, z, w, lam, a, alpha, target, t1, t2, rr);
        } else {
            let (eta, w1) = soc_w(w);
            soc_hs_map(ds, dz, a.w0, w1, eta, &|d, h| -d - h);
        }
    }
}

/// Largest α ≤ `amax` keeping x + αy in the second-order cone
/// (clarabel `_step_length_soc_component`). When x + `amax`·y is clearly
/// interior the segment is (the cone is convex and x interior), and the
/// roots are not computed.
#[inline(always)]
fn soc_step_length<T: Float>(x: &[T], y: &[T], amax: T) -> T {
    let (Some((&x0, x1)), Some((&y0, y1))) = (head(x), head(y)) else {
        return amax;
    };
    let p0 = x0 + amax * y0;
    if p0 > T::ZERO {
        let p1sq = x1.iter().zip(y1).fold(T::ZERO, |acc, (&a, &b)| {
            let p = a + amax * b;
            acc + p * p
        });
        if p1sq < (p0 * p0) * T::from_f64(1.0 - 1e-6) {
            return amax;
        }
    }
    soc_step_length_roots(x, y, amax)
}

/// The roots of [`soc_step_length`], out of line: few cones need them.
#[inline(never)]
fn soc_step_length_roots<T: Float>(x: &[T], y: &[T], amax: T) -> T {
    let (Some((&x0, x1)), Some((&y0, y1))) = (head(x), head(y)) else {
        return amax;
    };
    let mut amax = amax;
    if x0 >= T::ZERO && y0 < T::ZERO {
        amax = amax.fmin(-x0 / y0);
    }
    let two = T::from_f64(2.0);
    let four = T::from_f64(4.0);
    let a = soc_residual(y);
    let b = two * (x0 * y0 - dot(x1, y1));
    let c = T::ZERO.fmax(soc_residual(x));
    let d = b * b - four * a * c;

    // all roots negative or complex, or a single root on the boundary:
    // unbounded step
    if (a > T::ZERO && b > T::ZERO) || d < T::ZERO || a == T::ZERO {
        return amax;
    } else if c == T::ZERO {
        return if a >= T::ZERO { amax } else { T::ZERO };
    }
    let t = if b >= T::ZERO { -b - d.sqrt() } else { -b + d.sqrt() };
    let r1 = (two * c) / t;
    let r2 = t / (two * a);
    let r1 = if r1 < T::ZERO { T::INFINITY } else { r1 };
    let r2 = if r2 < T::ZERO { T::INFINITY } else { r2 };
    amax.fmin(r1.fmin(r2))
}

/// min(α, −vᵢ/dvᵢ over dvᵢ < 0); a row with vᵢ + α·dvᵢ > 0 cannot lower α
/// and is skipped without a division.
#[inline(always)]
fn nonneg_step_length<T: Float>(v: &[T], dv: &[T], alpha: T) -> T {
    let mut a = alpha;
    for (&vi, &di) in v.iter().zip(dv) {
        if di < T::ZERO && vi + a * di <= T::ZERO {
            a = a.fmin(-vi / di);
        }
    }
    a
}

/// Finishes a step direction and measures it: Δs ← −(`ds` + WᵀWΔz) (`ds`
/// holding the conic offset), then the largest α ≤ `amax` keeping
/// z + αΔz and s + αΔs in K. The cones are visited by shape
/// ([`ConeGroups`]), each from the running minimum; the minimum does not
/// depend on the order, except through the rounding of a cone's roots when
/// its step is cut short (`soc_step_length`).
#[allow(clippy::too_many_arguments)]
pub(super) fn finish_step<T: Float, const M: usize, const S: usize>(
    g: &ConeGroups,
    sc: &Scaling<T, M, S>,
    dz: &[T],
    ds: &mut [T],
    z: &[T],
    s: &[T],
    amax: T,
) -> T {
    let mut alpha = amax;
    let neg = |off: T, h: T| -off - h;
    for &[off, dim] in g.zero {
        let r = span(off, dim);
        if let Some(ds) = ds.get_mut(r) {
            for d in ds.iter_mut() {
                *d = neg(*d, T::ZERO);
            }
        }
    }
    for &[off, dim] in g.nonneg {
        let Some((dz, ds, z, s, w)) = step_rows(span(off, dim), dz, ds, z, s, &sc.w) else {
            continue;
        };
        for ((di, &wi), &xi) in ds.iter_mut().zip(w).zip(dz) {
            *di = neg(*di, wi * (wi * xi));
        }
        let az = nonneg_step_length(z, dz, alpha);
        let as_ = nonneg_step_length(s, ds, alpha);
        alpha = alpha.fmin(az.fmin(as_));
    }
    let [soc2, soc3, soc4] = g.soc;
    let [aux2, aux3, aux4, aux_other] = aux_groups(g, &sc.soc);
    alpha = soc_finish_fixed::<T, M, 2>(soc2, &sc.w, aux2, dz, ds, z, s, alpha);
    alpha = soc_finish_fixed::<T, M, 3>(soc3, &sc.w, aux3, dz, ds, z, s, alpha);
    alpha = soc_finish_fixed::<T, M, 4>(soc4, &sc.w, aux4, dz, ds, z, s, alpha);
    for (&[off, dim, _], a) in g.soc_other.iter().zip(aux_other) {
        let Some((dz, ds, z, s, w)) = step_rows(span(off, dim), dz, ds, z, s, &sc.w) else {
            continue;
        };
        alpha = soc_finish_one(dz, ds, z, s, w, a.w0, alpha);
    }
    alpha
}

/// [`finish_step`] on the second-order cones of dimension `K` at
/// the offsets `cones`, from the running minimum `alpha`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn soc_finish_fixed<T: Float, const M: usize, const K: usize>(
    cones: &[[u32; 2]],
    w: &[T; M],
    aux: &[SocAux<T>],
    dz: &[T],
    ds: &mut [T],
    z: &[T],
    s: &[T],
    mut alpha: T,
) -> T {
    for (&[off, _], a) in cones.iter().zip(aux) {
        let o = off as usize;
        let (Some(dz), Some(ds), Some(z), Some(s), Some(w)) = (
            window::<T, K>(dz, o),
            window_mut::<T, K>(ds, o),
            window::<T, K>(z, o),
            window::<T, K>(s, o),
            window::<T, K>(w, o),
        ) else {
            continue;
        };
        alpha = soc_finish_one(dz, ds, z, s, w, a.w0, alpha);
    }
    alpha
}

/// [`finish_step`]'s vectors on some rows: Δz, Δs, z, s, w.
type StepRows<'a, T> = (&'a [T], &'a mut [T], &'a [T], &'a [T], &'a [T]);

/// The rows `r` of [`finish_step`]'s vectors.
#[inline(always)]
fn step_rows<'a, T>(
    r: Range<usize>,
    dz: &'a [T],
    ds: &'a mut [T],
    z: &'a [T],
    s: &'a [T],
    w: &'a [T],
) -> Option<StepRows<'a, T>> {
    Some((
        dz.get(r.clone())?,
        ds.get_mut(r.clone())?,
        z.get(r.clone())?,
        s.get(r.clone())?,
        w.get(r)?,
    ))
}

/// One second-order cone of [`finish_step`]: Δs ← −(`ds` + WᵀWΔz), then
/// α lowered to keep z + αΔz and s + αΔs in the cone.
#[inline(always)]
fn soc_finish_one<T: Float>(dz: &[T], ds: &mut [T], z: &[T], s: &[T], w: &[T], w0: T, alpha: T) -> T {
    let neg = |off: T, h: T| -off - h;
    let (eta, w1) = soc_w(w);
    soc_hs_map(ds, dz, w0, w1, eta, &neg);
    let az = soc_step_length(z, dz, alpha);
    let as_ = soc_step_length(s, ds, alpha);
    alpha.fmin(az.fmin(as_))
}

/// Rows `off..off + dim`.
#[inline(always)]
fn span(off: u32, dim: u32) -> Range<usize> {
    let off = off as usize;
    off..off.saturating_add(dim as usize)
}

/// (smallest margin, sum of positive margins) of `v` w.r.t. K.
pub(super) fn margins<T: Float>(cones: &[Cone], v: &[T]) -> (T, T) {
    let mut alpha = T::MAX;
    let mut beta = T::ZERO;
    for b in blocks(cones) {
        let Some(v) = v.get(b.range()) else {
            continue;
        };
        let (ai, bi) = match b.kind {
            Kind::Zero => (T::MAX, T::ZERO),
            Kind::Nonneg => {
                let a = v.iter().fold(T::INFINITY, |r, &x| r.fmin(x));
                let s = v.iter().fold(T::ZERO, |acc, &x| acc + x.fmax(T::ZERO));
                (a, s)
            }
            Kind::Soc => {
                let a = match head(v) {
                    Some((&v0, v1)) => v0 - norm(v1),
                    None => T::ZERO,
                };
                (a, T::ZERO.fmax(a))
            }
        };
        alpha = alpha.fmin(ai);
        beta += bi;
    }
    (alpha, beta)
}

/// v ← v + αe on one cone; on the zero cone the primal vector is zeroed and
/// the dual one left alone.
fn unit_shift<T: Float>(kind: Kind, v: &mut [T], alpha: T, primal: bool) {
    match kind {
        Kind::Zero => {
            if primal {
                fill(v, T::ZERO);
            }
        }
        Kind::Nonneg => {
            for vi in v.iter_mut() {
                *vi += alpha;
            }
        }
        Kind::Soc => {
            if let Some(v0) = v.first_mut() {
                *v0 += alpha;
            }
        }
    }
}

/// v ← v + αe on all of K.
pub(super) fn scaled_unit_shift<T: Float>(cones: &[Cone], v: &mut [T], alpha: T, primal: bool) {
    for b in blocks(cones) {
        if let Some(v) = v.get_mut(b.range()) {
            unit_shift(b.kind, v, alpha, primal);
        }
    }
}

/// Shifts `v` into the interior of K (clarabel `_shift_to_cone_interior`).
pub(super) fn shift_to_interior<T: Float>(cones: &[Cone], v: &mut [T], primal: bool) {
    let (min_margin, pos_margin) = margins(cones, v);
    let deg = T::from_f64(degree(cones) as f64);
    let target = T::ONE.fmax((pos_margin * T::from_f64(0.1)) / deg);
    if min_margin <= T::ZERO {
        scaled_unit_shift(cones, v, -min_margin, primal);
        scaled_unit_shift(cones, v, target, primal);
    } else if min_margin < target {
        scaled_unit_shift(cones, v, target - min_margin, primal);
    } else {
        scaled_unit_shift(cones, v, T::ZERO, primal);
    }
}

/// Replaces, on every second-order cone, the row scalings `e` by their mean
/// (δ = mean(e)/e; 1 elsewhere); true if any cone was rectified.
pub(super) fn rectify_equilibration<T: Float>(cones: &[Cone], delta: &mut [T], e: &[T]) -> bool {
    fill(delta, T::ONE);
    let mut any = false;
    for b in blocks(cones) {
        if b.kind != Kind::Soc {
            continue;
        }
        let r = b.range();
        let (Some(d), Some(e)) = (delta.get_mut(r.clone()), e.get(r)) else {
            continue;
        };
        let mean = e.iter().fold(T::ZERO, |acc, &x| acc + x) / T::from_f64(e.len() as f64);
        for (di, &ei) in d.iter_mut().zip(e) {
            *di = ei.recip() * mean;
        }
        any = true;
    }
    any
}
