//! Residuals of the homogeneous embedding (clarabel `DefaultResiduals::update`).

use super::Float;
use super::linalg::{copy, dot, fill};
use super::problem::Problem;
use super::workspace::{Residuals, Workspace};

/// Recomputes `ws.res` at the current iterate.
pub(super) fn update<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
) {
    let Workspace {
        x,
        s,
        z,
        tau,
        kappa,
        res,
        ..
    } = ws;
    let Residuals {
        rx,
        rz,
        rtau,
        rx_inf,
        rz_inf,
        px,
        dot_qx,
        dot_bz,
        dot_sz,
        dot_xpx,
    } = res;
    let (tau, kappa) = (*tau, *kappa);

    let qx = dot(prob.q, x);
    let bz = dot(prob.b, z);
    let sz = dot(s, z);

    fill(px, T::ZERO);
    prob.p.symv_add(px, x);
    let xpx = dot(x, px);

    // rx_inf = −Aᵀz, rz_inf = Ax + s
    fill(rx_inf, T::ZERO);
    prob.a.gemv_t_sub(rx_inf, z);
    copy(rz_inf, s);
    prob.a.gemv_add(rz_inf, x);

    // rx = rx_inf − Px − τq, rz = rz_inf − τb
    for (((r, &p), &q), &ri) in rx.iter_mut().zip(px.iter()).zip(prob.q).zip(rx_inf.iter()) {
        let t = (-T::ONE) * p + (-tau) * q;
        *r = T::ONE * ri + T::ONE * t;
    }
    for ((r, &ri), &b) in rz.iter_mut().zip(rz_inf.iter()).zip(prob.b) {
        *r = T::ONE * ri + (-tau) * b;
    }
    *rtau = qx + bz + kappa + xpx / tau;

    *dot_qx = qx;
    *dot_bz = bz;
    *dot_sz = sz;
    *dot_xpx = xpx;
}
