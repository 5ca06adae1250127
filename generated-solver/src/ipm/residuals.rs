//! Residuals of the homogeneous embedding (clarabel `DefaultResiduals::update`)
//! and the norms of the termination tests (clarabel `DefaultInfo::update`),
//! in two passes over the data: one over A (both products) and one over the
//! vectors.

use super::Float;
use super::kkt::halves_mut;
use super::linalg::{Norm2, copy, dot, fill};
use super::problem::Problem;
use super::workspace::{Equilibration, KktWork, Residuals, Workspace};

/// Recomputes `ws.res` at the current iterate.
pub(super) fn update<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
) {
    let Workspace {
        x,
        s,
        z,
        tau,
        kappa,
        res,
        equil,
        kkt,
        ..
    } = ws;
    let Residuals {
        rx,
        rz,
        rtau,
        dot_qx,
        dot_bz,
        dot_sz,
        dot_xpx,
        norm_rx_inf,
        norm_px,
        norm_rz_inf,
        norm_rx,
        norm_rz,
        norm_x,
        norm_z,
        norm_s,
    } = res;
    let Equilibration { d, e, .. } = equil;
    let KktWork { xz2, .. } = kkt;
    let (tau, kappa) = (*tau, *kappa);

    // Px (xz2 is scratch until the iteration's factorisation solves for it)
    let px = halves_mut(xz2, N).0;
    fill(px, T::ZERO);
    let xpx = if prob.p.is_empty() {
        T::ZERO
    } else {
        prob.p.symv::<false>(px, x);
        dot(x, px)
    };

    // rx ← −Aᵀz (clarabel's rx_inf), rz ← Ax + s (rz_inf)
    fill(rx, T::ZERO);
    copy(rz, s);
    prob.a_both::<false>(rx, z, rz, x);

    // rx = rx_inf − Px − τq, rz = rz_inf − τb, the squared norms (plain
    // sums of squares; see `norm_of` for the rare overflow) and the inner
    // products, in four lanes
    let step_x = |acc: &mut [T; 5], r: &mut T, p: T, q: T, xi: T, di: T| {
        let dinv = di.recip();
        let [a_inf, a_px, a_rx, a_x, a_qx] = acc;
        let a = *r * dinv;
        *a_inf += a * a;
        let a = p * dinv;
        *a_px += a * a;
        let t = (-T::ONE) * p + (-tau) * q;
        *r += t;
        let a = *r * dinv;
        *a_rx += a * a;
        let a = xi * di;
        *a_x += a * a;
        *a_qx += q * xi;
    };
    let mut lx = [[T::ZERO; 5]; 4];
    let mut tx = [T::ZERO; 5];
    {
        let n = rx.len();
        let (rc, pc, qc, xc, dc) = (
            rx.chunks_exact_mut(4),
            px.get(..n).unwrap_or(&[]).chunks_exact(4),
            prob.q.get(..n).unwrap_or(&[]).chunks_exact(4),
            x.get(..n).unwrap_or(&[]).chunks_exact(4),
            d.get(..n).unwrap_or(&[]).chunks_exact(4),
        );
        let tails = (pc.remainder(), qc.remainder(), xc.remainder(), dc.remainder());
        for ((((r4, p4), q4), x4), d4) in rc.zip(pc).zip(qc).zip(xc).zip(dc) {
            for (((((acc, r), &p), &q), &xi), &di) in lx.iter_mut().zip(r4).zip(p4).zip(q4).zip(x4).zip(d4) {
                step_x(acc, r, p, q, xi, di);
            }
        }
        let rt = rx.get_mut(n - n % 4..).unwrap_or(&mut []);
        for ((((r, &p), &q), &xi), &di) in rt.iter_mut().zip(tails.0).zip(tails.1).zip(tails.2).zip(tails.3) {
            step_x(&mut tx, r, p, q, xi, di);
        }
    }
    let step_z = |acc: &mut [T; 6], r: &mut T, b: T, si: T, zi: T, ei: T| {
        let einv = ei.recip();
        let [a_inf, a_rz, a_s, a_z, a_bz, a_sz] = acc;
        let a = *r * einv;
        *a_inf += a * a;
        *r += (-tau) * b;
        let a = *r * einv;
        *a_rz += a * a;
        let a = si * einv;
        *a_s += a * a;
        let a = zi * ei;
        *a_z += a * a;
        *a_bz += b * zi;
        *a_sz += si * zi;
    };
    let mut lz = [[T::ZERO; 6]; 4];
    let mut tz = [T::ZERO; 6];
    {
        let m = rz.len();
        let (rc, bc, sc, zc, ec) = (
            rz.chunks_exact_mut(4),
            prob.b.get(..m).unwrap_or(&[]).chunks_exact(4),
            s.get(..m).unwrap_or(&[]).chunks_exact(4),
            z.get(..m).unwrap_or(&[]).chunks_exact(4),
            e.get(..m).unwrap_or(&[]).chunks_exact(4),
        );
        let tails = (bc.remainder(), sc.remainder(), zc.remainder(), ec.remainder());
        for ((((r4, b4), s4), z4), e4) in rc.zip(bc).zip(sc).zip(zc).zip(ec) {
            for (((((acc, r), &b), &si), &zi), &ei) in lz.iter_mut().zip(r4).zip(b4).zip(s4).zip(z4).zip(e4) {
                step_z(acc, r, b, si, zi, ei);
            }
        }
        let rt = rz.get_mut(m - m % 4..).unwrap_or(&mut []);
        for ((((r, &b), &si), &zi), &ei) in rt.iter_mut().zip(tails.0).zip(tails.1).zip(tails.2).zip(tails.3) {
            step_z(&mut tz, r, b, si, zi, ei);
        }
    }
    let sum = |lanes: &[[T; 6]; 4], tail: &[T; 6], k: usize| {
        let at = |v: &[T; 6]| v.get(k).copied().unwrap_or(T::ZERO);
        let [l0, l1, l2, l3] = lanes;
        ((at(l0) + at(l1)) + (at(l2) + at(l3))) + at(tail)
    };
    let sum5 = |lanes: &[[T; 5]; 4], tail: &[T; 5], k: usize| {
        let at = |v: &[T; 5]| v.get(k).copied().unwrap_or(T::ZERO);
        let [l0, l1, l2, l3] = lanes;
        ((at(l0) + at(l1)) + (at(l2) + at(l3))) + at(tail)
    };
    let (q_rx_inf, q_px, q_rx, q_x, qx) = (
        sum5(&lx, &tx, 0),
        sum5(&lx, &tx, 1),
        sum5(&lx, &tx, 2),
        sum5(&lx, &tx, 3),
        sum5(&lx, &tx, 4),
    );
    let (q_rz_inf, q_rz, q_s, q_z, bz, sz) = (
        sum(&lz, &tz, 0),
        sum(&lz, &tz, 1),
        sum(&lz, &tz, 2),
        sum(&lz, &tz, 3),
        sum(&lz, &tz, 4),
        sum(&lz, &tz, 5),
    );
    *norm_rx = norm_of(q_rx, rx.iter().zip(d.iter()).map(|(&a, &b)| a * b.recip()));
    *norm_px = norm_of(q_px, px.iter().zip(d.iter()).map(|(&a, &b)| a * b.recip()));
    // rx_inf = rx + Px + τq, up to rounding
    *norm_rx_inf = norm_of(
        q_rx_inf,
        rx.iter()
            .zip(px.iter())
            .zip(prob.q)
            .zip(d.iter())
            .map(|(((&r, &p), &q), &di)| (r + p + tau * q) * di.recip()),
    );
    *norm_x = norm_of(q_x, x.iter().zip(d.iter()).map(|(&a, &b)| a * b));
    *norm_rz = norm_of(q_rz, rz.iter().zip(e.iter()).map(|(&a, &b)| a * b.recip()));
    *norm_rz_inf = norm_of(
        q_rz_inf,
        rz.iter()
            .zip(prob.b)
            .zip(e.iter())
            .map(|((&r, &b), &ei)| (r + tau * b) * ei.recip()),
    );
    *norm_s = norm_of(q_s, s.iter().zip(e.iter()).map(|(&a, &b)| a * b.recip()));
    *norm_z = norm_of(q_z, z.iter().zip(e.iter()).map(|(&a, &b)| a * b));
    *rtau = qx + bz + kappa + xpx / tau;

    *dot_qx = qx;
    *dot_bz = bz;
    *dot_sz = sz;
    *dot_xpx = xpx;
}

/// √`sumsq` for a plain sum of squares, or, if that overflowed, the
/// overflow-safe norm of the values (recomputed by `again`). A sum that
/// underflowed is left as it is: every use of these norms compares them
/// with tolerances or with 1, where 0 and 10⁻¹⁶⁰ are the same.
#[inline]
fn norm_of<T: Float>(sumsq: T, again: impl Iterator<Item = T>) -> T {
    if sumsq.is_finite() || sumsq.is_nan() {
        sumsq.sqrt()
    } else {
        let mut n = Norm2::new();
        for v in again {
            n.add(v);
        }
        n.value()
    }
}
