//! The zero, nonnegative and second-order cones: Nesterov–Todd scaling,
//! Jordan-algebra products, step lengths and interior shifts, ported from
//! clarabel's `solver/core/cones/{zerocone, nonnegativecone, socone,
//! symmetric_common, compositecone}.rs`.
//!
//! Every per-iteration operation is one pass over the cones. Second-order
//! kernels are written once over slices and instantiated for dimensions 2,
//! 3 and 4 (where everything stays in registers) besides the general one
//! ([`soc_fixed`]). A second-order cone's scaling is stored in its rows of
//! [`Scaling::w`] as (η, w̄₁): w̄₀ = √(1 + ‖w̄₁‖²) is recomputed where needed,
//! as clarabel computes it.

use core::ops::Range;

use super::linalg::{dot_seq as dot, fill, norm};
use super::workspace::Scaling;
use super::{Cone, ConeKind, Float};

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

/// Runs `$call` with the slices `$m` (mutable) and `$s` shadowed by
/// fixed-length views when `$dim` is 2, 3 or 4, so that an inlined
/// slice kernel is unrolled; `$t` name scratch vectors of length `$dim`,
/// local arrays in the fixed cases and prefixes of the given slices
/// otherwise (a unit `$call` is skipped if they are too short).
macro_rules! soc_fixed {
    ($dim:expr; mut [$($m:ident),*]; [$($s:ident),*]; scratch [$($t:ident),+]; $call:expr) => {
        match $dim {
            2 => soc_fixed!(@k 2; [$($m),*]; [$($s),*]; [$($t),+]; $call),
            3 => soc_fixed!(@k 3; [$($m),*]; [$($s),*]; [$($t),+]; $call),
            4 => soc_fixed!(@k 4; [$($m),*]; [$($s),*]; [$($t),+]; $call),
            d => {
                if let ($(Some($t),)+) = ($($t.get_mut(..d),)+) {
                    $call
                }
            }
        }
    };
    ($dim:expr; mut [$($m:ident),*]; [$($s:ident),*]; $call:expr) => {
        match $dim {
            2 => soc_fixed!(@k 2; [$($m),*]; [$($s),*]; []; $call),
            3 => soc_fixed!(@k 3; [$($m),*]; [$($s),*]; []; $call),
            4 => soc_fixed!(@k 4; [$($m),*]; [$($s),*]; []; $call),
            _ => $call,
        }
    };
    (@k $k:literal; [$($m:ident),*]; [$($s:ident),*]; [$($t:ident),*]; $call:expr) => {
        if let ($(Some($m),)* $(Some($s),)*) = ($($m.first_chunk_mut::<$k>(),)* $($s.first_chunk::<$k>(),)*) {
            $(let $m: &mut [_] = $m;)*
            $(let $s: &[_] = $s;)*
            $(let mut $t = [T::ZERO; $k]; let $t: &mut [T] = &mut $t;)*
            $call
        } else {
            $call
        }
    };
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

/// (η, w̄₀, w̄₁) of a second-order cone from its rows of [`Scaling::w`].
#[inline(always)]
fn soc_w<T: Float>(w: &[T]) -> (T, T, &[T]) {
    match w.split_first() {
        Some((&eta, w1)) => (eta, (T::ONE + dot(w1, w1)).sqrt(), w1),
        None => (T::ONE, T::ONE, &[]),
    }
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
/// pairs of each second-order cone at `soc_pos` (in order). Returns the
/// ∞-norm of the blocks' diagonals (NaN if one is NaN), or `None` if some
/// second-order (s, z) or scaling point is not interior.
pub(super) fn scale_and_write_blocks<T: Float, const M: usize>(
    cones: &[Cone],
    at: ScaleAt<'_, T>,
    sc: &mut Scaling<T, M>,
    factor: &mut [T],
    zdiag: &[u32],
    soc_pos: &[u32],
) -> Option<T> {
    let mut maxdiag = T::ZERO;
    let mut nan = false;
    let mut see = |v: T| {
        nan |= v.is_nan();
        // a NaN is flagged above; a plain comparison keeps the chain of
        // dependent maxima one instruction per row
        let a = v.abs();
        if a > maxdiag {
            maxdiag = a;
        }
    };
    let mut put = |p: u32, v: T| {
        if let Some(f) = factor.get_mut(p as usize) {
            *f = v;
        }
    };
    // the diagonal's ∞-norm, NaN-propagating
    let mut soc_pos = soc_pos;
    let Scaling { w, lambda } = sc;
    for b in blocks(cones) {
        let r = b.range();
        let (Some(w), Some(lam), Some(pos)) = (w.get_mut(r.clone()), lambda.get_mut(r.clone()), zdiag.get(r.clone()))
        else {
            return None;
        };
        match b.kind {
            Kind::Zero => {}
            Kind::Nonneg => {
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
                    see(h);
                    put(p, -h);
                }
            }
            Kind::Soc => {
                let (eta, w0) = match at {
                    ScaleAt::Identity => {
                        fill(w, T::ZERO);
                        if let Some(w0) = w.first_mut() {
                            *w0 = T::ONE;
                        }
                        (T::ONE, T::ONE)
                    }
                    ScaleAt::Point(s, z) => {
                        let (Some(s), Some(z)) = (s.get(r.clone()), z.get(r)) else {
                            return None;
                        };
                        soc_fixed!(b.dim; mut [w, lam]; [s, z]; soc_update_scaling(s, z, w, lam))?
                    }
                };
                let npairs = b.dim.saturating_mul(b.dim.saturating_sub(1)) / 2;
                let (pairs, rest) = soc_pos.split_at_checked(npairs)?;
                soc_pos = rest;
                let w1 = w.get(1..).unwrap_or(&[]);
                let d = soc_fixed!(b.dim; mut []; [pos]; soc_write_block(w0, w1, eta, pos, pairs, &mut put));
                see(d);
            }
        }
    }
    Some(if nan { T::NAN } else { maxdiag })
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
pub(super) fn hs_map<T: Float, const M: usize, const ASSEMBLED: bool>(
    cones: &[Cone],
    sc: &Scaling<T, M>,
    y: &mut [T],
    x: &[T],
    f: impl Fn(T, T) -> T,
) {
    for b in blocks(cones) {
        let r = b.range();
        let (Some(y), Some(x), Some(w)) = (y.get_mut(r.clone()), x.get(r.clone()), sc.w.get(r)) else {
            continue;
        };
        match b.kind {
            Kind::Zero => {}
            Kind::Nonneg => {
                for ((yi, &wi), &xi) in y.iter_mut().zip(w).zip(x) {
                    *yi = f(*yi, (wi * wi) * xi);
                }
            }
            Kind::Soc => {
                soc_fixed!(b.dim; mut [y]; [x, w]; {
                    let (eta, w0, w1) = soc_w(w);
                    if ASSEMBLED {
                        soc_hs_map_assembled(y, x, w0, w1, eta, &f);
                    } else {
                        soc_hs_map(y, x, w0, w1, eta, &f);
                    }
                });
            }
        }
    }
}

/// y ← W x (`inverse`: W⁻¹ x) on one second-order cone with scaling
/// (η, w̄₀, w̄₁); `c1` = 1/(1 + w̄₀).
#[inline(always)]
fn soc_mul_w<T: Float>(inverse: bool, y: &mut [T], x: &[T], w0: T, w1: &[T], eta: T, c1: T) {
    let (Some((y0, y1)), Some((&x0, x1))) = (y.split_first_mut(), head(x)) else {
        return;
    };
    let zeta = dot(w1, x1);
    if inverse {
        let c = -x0 + zeta * c1;
        let ie = eta.recip();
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
/// (overwritten), `t1`, `t2` scratch.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn soc_combined_offset<T: Float>(
    ds: &mut [T],
    dz: &mut [T],
    z: &[T],
    w: &[T],
    lam: &[T],
    t1: &mut [T],
    t2: &mut [T],
    sigma_mu: T,
) {
    let (eta, w0, w1) = soc_w(w);
    let c1 = (T::ONE + w0).recip();
    soc_mul_w(false, t1, dz, w0, w1, eta, c1);
    soc_mul_w(true, t2, ds, w0, w1, eta, c1);
    // dz ← W⁻¹Δs ∘ WΔz − σμe + λ∘λ
    soc_circ(dz, t2, t1);
    soc_circ(t1, lam, lam);
    let mut first = true;
    for (d, &l) in dz.iter_mut().zip(t1.iter()) {
        if first {
            *d += -sigma_mu;
            first = false;
        }
        *d += l;
    }
    soc_ds_from_dz_offset(ds, dz, z, w1, lam, eta, c1);
}

/// out ← Wᵀ(λ \ ds) on one second-order cone (clarabel
/// `SecondOrderCone::Δs_from_Δz_offset`).
#[inline(always)]
fn soc_ds_from_dz_offset<T: Float>(out: &mut [T], ds: &[T], z: &[T], w1: &[T], lam: &[T], eta: T, c1: T) {
    let resz = soc_residual(z);
    let (Some((&ds0, ds1)), Some((&z0, z1)), Some((&l0, l1)), Some((o0, o1))) =
        (head(ds), head(z), head(lam), out.split_first_mut())
    else {
        return;
    };
    let l1ds1 = dot(l1, ds1);
    let w1ds1 = dot(w1, ds1);
    let il0 = l0.recip();
    let f = (l0 * ds0 - l1ds1) / resz;
    *o0 = (z0 * f + eta * w1ds1) * il0;
    let g = w1ds1 * c1;
    for (((oi, &zi), &dsi), &wi) in o1.iter_mut().zip(z1).zip(ds1).zip(w1) {
        *oi = (-zi * f + eta * (dsi + g * wi)) * il0;
    }
}

/// The conic offset of the combined step, cone by cone:
/// `ds` ← Wᵀ(λ \ (λ∘λ + W⁻¹Δs ∘ WΔz − σμe)) from the affine step (Δz in
/// `dz`, Δs in `ds`); `dz`, `t1` and `t2` are overwritten (scratch).
#[allow(clippy::too_many_arguments)]
pub(super) fn combined_offset<T: Float, const M: usize>(
    cones: &[Cone],
    sc: &Scaling<T, M>,
    z: &[T],
    dz: &mut [T],
    ds: &mut [T],
    t1: &mut [T],
    t2: &mut [T],
    sigma_mu: T,
) {
    for b in blocks(cones) {
        let r = b.range();
        let Some(ds) = ds.get_mut(r.clone()) else {
            continue;
        };
        if b.kind == Kind::Zero {
            fill(ds, T::ZERO);
            continue;
        }
        let (Some(dz), Some(z), Some(lam)) = (dz.get_mut(r.clone()), z.get(r.clone()), sc.lambda.get(r.clone())) else {
            continue;
        };
        if b.kind == Kind::Nonneg {
            // (W⁻¹Δs)(WΔz) = ΔsΔz on ℝ₊
            for (((dsi, &dzi), &zi), &li) in ds.iter_mut().zip(dz.iter()).zip(z).zip(lam) {
                let shift = *dsi * dzi + (-sigma_mu);
                *dsi = (shift + li * li) / zi;
            }
            continue;
        }
        let Some(w) = sc.w.get(r) else {
            continue;
        };
        let (t1, t2) = (&mut *t1, &mut *t2);
        soc_fixed!(b.dim; mut [ds, dz]; [z, w, lam]; scratch [t1, t2];
            soc_combined_offset(ds, dz, z, w, lam, t1, t2, sigma_mu));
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
/// z + αΔz and s + αΔs in K (the cones are visited in order, each starting
/// from the running minimum).
#[allow(clippy::too_many_arguments)]
pub(super) fn finish_step<T: Float, const M: usize>(
    cones: &[Cone],
    sc: &Scaling<T, M>,
    dz: &[T],
    ds: &mut [T],
    z: &[T],
    s: &[T],
    amax: T,
) -> T {
    let mut alpha = amax;
    let neg = |off: T, h: T| -off - h;
    for b in blocks(cones) {
        let r = b.range();
        let (Some(dz), Some(ds), Some(z), Some(s), Some(w)) = (
            dz.get(r.clone()),
            ds.get_mut(r.clone()),
            z.get(r.clone()),
            s.get(r.clone()),
            sc.w.get(r),
        ) else {
            continue;
        };
        match b.kind {
            Kind::Zero => {
                for d in ds.iter_mut() {
                    *d = neg(*d, T::ZERO);
                }
            }
            Kind::Nonneg => {
                for ((di, &wi), &xi) in ds.iter_mut().zip(w).zip(dz) {
                    *di = neg(*di, wi * (wi * xi));
                }
                let az = nonneg_step_length(z, dz, alpha);
                let as_ = nonneg_step_length(s, ds, alpha);
                alpha = alpha.fmin(az.fmin(as_));
            }
            Kind::Soc => {
                let ds: &mut [T] = ds;
                soc_fixed!(b.dim; mut [ds]; [dz, w, z, s]; {
                    let (eta, w0, w1) = soc_w(w);
                    soc_hs_map(ds, dz, w0, w1, eta, &neg);
                    let az = soc_step_length(z, dz, alpha);
                    let as_ = soc_step_length(s, ds, alpha);
                    alpha = alpha.fmin(az.fmin(as_));
                });
            }
        }
    }
    alpha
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
