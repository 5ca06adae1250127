//! The zero, nonnegative and second-order cones: Nesterov–Todd scaling,
//! Jordan-algebra products, step lengths and interior shifts, ported from
//! clarabel's `solver/core/cones/{zerocone, nonnegativecone, socone,
//! symmetric_common, compositecone}.rs`.

use core::ops::Range;

use super::linalg::{dot, fill, norm, scale};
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

/// The nonempty cones of `cones`, in order.
pub(super) fn blocks(cones: &[Cone]) -> impl Iterator<Item = Block> + '_ {
    cones.iter().filter(|c| c.dim > 0).map(|c| {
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
#[inline]
fn head<T>(v: &[T]) -> Option<(&T, &[T])> {
    v.split_first()
}

/// (z₀ − ‖z₁‖)(z₀ + ‖z₁‖).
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
fn sqrt_soc_residual<T: Float>(z: &[T]) -> T {
    let r = soc_residual(z);
    if r > T::ZERO { r.sqrt() } else { T::ZERO }
}

/// Identity scaling: W = I on nonnegative and second-order cones.
pub(super) fn set_identity_scaling<T: Float, const M: usize>(cones: &[Cone], sc: &mut Scaling<T, M>) {
    for b in blocks(cones) {
        let (Some(w), Some(eta)) = (sc.w.get_mut(b.range()), sc.eta.get_mut(b.off)) else {
            continue;
        };
        match b.kind {
            Kind::Zero => {}
            Kind::Nonneg => fill(w, T::ONE),
            Kind::Soc => {
                fill(w, T::ZERO);
                if let Some(w0) = w.first_mut() {
                    *w0 = T::ONE;
                }
                *eta = T::ONE;
            }
        }
    }
}

/// Nesterov–Todd scaling at (s, z); false if some second-order (s, z) or
/// scaling point is not interior.
pub(super) fn update_scaling<T: Float, const M: usize>(
    cones: &[Cone],
    s: &[T],
    z: &[T],
    sc: &mut Scaling<T, M>,
) -> bool {
    for b in blocks(cones) {
        let r = b.range();
        let (Some(s), Some(z), Some(w), Some(lam)) = (
            s.get(r.clone()),
            z.get(r.clone()),
            sc.w.get_mut(r.clone()),
            sc.lambda.get_mut(r),
        ) else {
            return false;
        };
        match b.kind {
            Kind::Zero => {}
            Kind::Nonneg => {
                for (((l, w), &s), &z) in lam.iter_mut().zip(w.iter_mut()).zip(s).zip(z) {
                    *l = (s * z).sqrt();
                    *w = (s / z).sqrt();
                }
            }
            Kind::Soc => match soc_update_scaling(s, z, w, lam) {
                Some(eta) => {
                    if let Some(e) = sc.eta.get_mut(b.off) {
                        *e = eta;
                    }
                }
                None => return false,
            },
        }
    }
    true
}

/// Second-order NT scaling (clarabel `SecondOrderCone::update_scaling`);
/// returns η.
fn soc_update_scaling<T: Float>(s: &[T], z: &[T], w: &mut [T], lam: &mut [T]) -> Option<T> {
    let half = T::from_f64(0.5);
    let two = T::from_f64(2.0);
    let zscale = sqrt_soc_residual(z);
    let sscale = sqrt_soc_residual(s);
    if zscale == T::ZERO || sscale == T::ZERO {
        return None;
    }
    let eta = (sscale / zscale).sqrt();

    let (&s0, s1) = head(s)?;
    let (&z0, z1) = head(z)?;
    let rs = sscale.recip();
    let rz = zscale.recip();
    for (wi, &si) in w.iter_mut().zip(s) {
        *wi = si * rs;
    }
    {
        let (w0, w1) = w.split_first_mut()?;
        *w0 += z0 / zscale;
        for (wi, &zi) in w1.iter_mut().zip(z1) {
            *wi = (-rz) * zi + T::ONE * *wi;
        }
    }
    let wscale = sqrt_soc_residual(w);
    if wscale == T::ZERO {
        return None;
    }
    scale(w, wscale.recip());
    let (w0, w1) = w.split_first_mut()?;
    let w1sq = dot(w1, w1);
    *w0 = (T::ONE + w1sq).sqrt();

    let gamma = half * wscale;
    let (l0, l1) = lam.split_first_mut()?;
    *l0 = gamma;
    let a = (gamma + z0 / zscale) / sscale;
    let b = (gamma + s0 / sscale) / zscale;
    for ((li, &si), &zi) in l1.iter_mut().zip(s1).zip(z1) {
        *li = a * si + b * zi;
    }
    scale(l1, (s0 / sscale + z0 / zscale + two * gamma).recip());
    scale(lam, (sscale * zscale).sqrt());
    Some(eta)
}

/// Entry (r, c) of the second-order block WᵀW = η²(2w̄w̄ᵀ − J), rounded as
/// clarabel's dense `get_Hs`.
#[inline]
pub(super) fn soc_hs_entry<T: Float>(w: &[T], eta: T, r: usize, c: usize) -> T {
    let wr = w.get(r).copied().unwrap_or(T::ZERO);
    let wc = w.get(c).copied().unwrap_or(T::ZERO);
    let e2 = eta * eta;
    if r == 0 && c == 0 {
        let s2 = T::from_f64(core::f64::consts::SQRT_2);
        ((s2 * wr - T::ONE) * (s2 * wr + T::ONE)) * e2
    } else if r == c {
        (T::from_f64(2.0) * wr * wc + T::ONE) * e2
    } else {
        (T::from_f64(2.0) * wr * wc) * e2
    }
}

/// y ← WᵀW x (the zero cone's block is 0).
pub(super) fn mul_hs<T: Float, const M: usize>(cones: &[Cone], sc: &Scaling<T, M>, y: &mut [T], x: &[T]) {
    for b in blocks(cones) {
        let r = b.range();
        let (Some(y), Some(x), Some(w)) = (y.get_mut(r.clone()), x.get(r.clone()), sc.w.get(r)) else {
            continue;
        };
        match b.kind {
            Kind::Zero => fill(y, T::ZERO),
            Kind::Nonneg => {
                for ((yi, &wi), &xi) in y.iter_mut().zip(w).zip(x) {
                    *yi = wi * (wi * xi);
                }
            }
            Kind::Soc => {
                let eta = sc.eta.get(b.off).copied().unwrap_or(T::ONE);
                let c = dot(w, x) * T::from_f64(2.0);
                for (yi, &xi) in y.iter_mut().zip(x) {
                    *yi = xi;
                }
                if let (Some(y0), Some(&x0)) = (y.first_mut(), x.first()) {
                    *y0 = -x0;
                }
                for (yi, &wi) in y.iter_mut().zip(w) {
                    *yi = c * wi + T::ONE * *yi;
                }
                scale(y, eta * eta);
            }
        }
    }
}

/// Jordan product x = y ∘ z on one cone of `kind`.
fn circ_op<T: Float>(kind: Kind, x: &mut [T], y: &[T], z: &[T]) {
    match kind {
        Kind::Zero => fill(x, T::ZERO),
        Kind::Nonneg => {
            for ((xi, &yi), &zi) in x.iter_mut().zip(y).zip(z) {
                *xi = yi * zi;
            }
        }
        Kind::Soc => {
            let d = dot(y, z);
            let (Some((x0, x1)), Some((&y0, y1)), Some((&z0, z1))) = (x.split_first_mut(), head(y), head(z)) else {
                return;
            };
            *x0 = d;
            for ((xi, &yi), &zi) in x1.iter_mut().zip(y1).zip(z1) {
                *xi = y0 * zi + z0 * yi;
            }
        }
    }
}

/// ds ← λ ∘ λ (the affine complementarity right-hand side).
pub(super) fn affine_ds<T: Float, const M: usize>(cones: &[Cone], sc: &Scaling<T, M>, ds: &mut [T]) {
    for b in blocks(cones) {
        let r = b.range();
        let (Some(ds), Some(lam)) = (ds.get_mut(r.clone()), sc.lambda.get(r)) else {
            continue;
        };
        circ_op(b.kind, ds, lam, lam);
    }
}

/// y ← W x (`inverse`: W⁻¹ x) on one nonnegative or second-order cone.
fn mul_w<T: Float>(kind: Kind, inverse: bool, y: &mut [T], x: &[T], w: &[T], eta: T) {
    match kind {
        Kind::Zero => fill(y, T::ZERO),
        Kind::Nonneg => {
            for ((yi, &xi), &wi) in y.iter_mut().zip(x).zip(w) {
                *yi = if inverse { xi / wi } else { xi * wi };
            }
        }
        Kind::Soc => {
            let (Some((y0, y1)), Some((&x0, x1)), Some((&w0, w1))) = (y.split_first_mut(), head(x), head(w)) else {
                return;
            };
            let zeta = dot(w1, x1);
            if inverse {
                let c = -x0 + zeta / (T::ONE + w0);
                let ie = eta.recip();
                *y0 = ie * (w0 * x0 - zeta);
                for ((yi, &wi), &xi) in y1.iter_mut().zip(w1).zip(x1) {
                    let t = (ie * c) * wi;
                    *yi = ie * xi + t;
                }
            } else {
                let c = x0 + zeta / (T::ONE + w0);
                *y0 = eta * (w0 * x0 + zeta);
                for ((yi, &wi), &xi) in y1.iter_mut().zip(w1).zip(x1) {
                    let t = (eta * c) * wi;
                    *yi = eta * xi + t;
                }
            }
        }
    }
}

/// The Mehrotra shift of the combined step: with `step_z` ← WΔz and
/// `step_s` ← W⁻¹Δs (both overwritten), shift ← W⁻¹Δs ∘ WΔz − σμe.
pub(super) fn combined_ds_shift<T: Float, const M: usize>(
    cones: &[Cone],
    sc: &Scaling<T, M>,
    shift: &mut [T],
    step_z: &mut [T],
    step_s: &mut [T],
    sigma_mu: T,
) {
    for b in blocks(cones) {
        let r = b.range();
        let (Some(tmp), Some(dz), Some(ds), Some(w)) = (
            shift.get_mut(r.clone()),
            step_z.get_mut(r.clone()),
            step_s.get_mut(r.clone()),
            sc.w.get(r),
        ) else {
            continue;
        };
        if b.kind == Kind::Zero {
            fill(tmp, T::ZERO);
            continue;
        }
        let eta = sc.eta.get(b.off).copied().unwrap_or(T::ONE);
        copy_into(tmp, dz);
        mul_w(b.kind, false, dz, tmp, w, eta);
        copy_into(tmp, ds);
        mul_w(b.kind, true, ds, tmp, w, eta);
        circ_op(b.kind, tmp, ds, dz);
        unit_shift(b.kind, tmp, -sigma_mu, true);
    }
}

#[inline]
fn copy_into<T: Float>(y: &mut [T], x: &[T]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = xi;
    }
}

/// out ← Wᵀ(λ \ ds), the constant part of Δs as a function of Δz.
pub(super) fn ds_from_dz_offset<T: Float, const M: usize>(
    cones: &[Cone],
    sc: &Scaling<T, M>,
    out: &mut [T],
    ds: &[T],
    z: &[T],
) {
    for b in blocks(cones) {
        let r = b.range();
        let (Some(out), Some(ds), Some(z), Some(w), Some(lam)) = (
            out.get_mut(r.clone()),
            ds.get(r.clone()),
            z.get(r.clone()),
            sc.w.get(r.clone()),
            sc.lambda.get(r),
        ) else {
            continue;
        };
        match b.kind {
            Kind::Zero => fill(out, T::ZERO),
            Kind::Nonneg => {
                for ((oi, &dsi), &zi) in out.iter_mut().zip(ds).zip(z) {
                    *oi = dsi / zi;
                }
            }
            Kind::Soc => {
                let eta = sc.eta.get(b.off).copied().unwrap_or(T::ONE);
                soc_ds_from_dz_offset(out, ds, z, w, lam, eta);
            }
        }
    }
}

fn soc_ds_from_dz_offset<T: Float>(out: &mut [T], ds: &[T], z: &[T], w: &[T], lam: &[T], eta: T) {
    let resz = soc_residual(z);
    let (Some((&ds0, ds1)), Some((&z0, _)), Some((&w0, w1)), Some((&l0, l1))) = (head(ds), head(z), head(w), head(lam))
    else {
        return;
    };
    let l1ds1 = dot(l1, ds1);
    let w1ds1 = dot(w1, ds1);
    for (oi, &zi) in out.iter_mut().zip(z) {
        *oi = -zi;
    }
    let Some((o0, o1)) = out.split_first_mut() else {
        return;
    };
    *o0 = z0;
    let c = l0 * ds0 - l1ds1;
    let f = c / resz;
    *o0 *= f;
    for oi in o1.iter_mut() {
        *oi *= f;
    }
    *o0 += eta * w1ds1;
    let g = w1ds1 / (T::ONE + w0);
    for ((oi, &dsi), &wi) in o1.iter_mut().zip(ds1).zip(w1) {
        *oi += eta * (dsi + g * wi);
    }
    scale(out, l0.recip());
}

/// Largest α ≤ `amax` keeping x + αy in the second-order cone
/// (clarabel `_step_length_soc_component`).
fn soc_step_length<T: Float>(x: &[T], y: &[T], amax: T) -> T {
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

/// Largest α ≤ `amax` keeping z + αΔz and s + αΔs in K (the cones are
/// visited in order, each starting from the running minimum).
pub(super) fn step_length<T: Float>(cones: &[Cone], dz: &[T], ds: &[T], z: &[T], s: &[T], amax: T) -> T {
    let mut alpha = amax;
    for b in blocks(cones) {
        let r = b.range();
        let (Some(dz), Some(ds), Some(z), Some(s)) = (dz.get(r.clone()), ds.get(r.clone()), z.get(r.clone()), s.get(r))
        else {
            continue;
        };
        let (az, as_) = match b.kind {
            Kind::Zero => (alpha, alpha),
            Kind::Nonneg => {
                let (mut az, mut as_) = (alpha, alpha);
                for (((&dzi, &dsi), &zi), &si) in dz.iter().zip(ds).zip(z).zip(s) {
                    if dzi < T::ZERO {
                        az = az.fmin(-zi / dzi);
                    }
                    if dsi < T::ZERO {
                        as_ = as_.fmin(-si / dsi);
                    }
                }
                (az, as_)
            }
            Kind::Soc => (soc_step_length(z, dz, alpha), soc_step_length(s, ds, alpha)),
        };
        alpha = alpha.fmin(az.fmin(as_));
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
