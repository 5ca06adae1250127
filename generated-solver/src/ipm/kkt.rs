//! The quasi-definite KKT system [P + δI, Aᵀ; A, −(WᵀW + δI)]: assembly into
//! the generated factor's storage, static and dynamic regularisation,
//! solves with iterative refinement against the unregularised matrix, and
//! the reduced Newton solve of the homogeneous embedding (clarabel's
//! `DirectLDLKKTSolver` and `DefaultKKTSystem`).

use super::cones::{Kind, blocks, ds_from_dz_offset, mul_hs, soc_hs_entry};
use super::linalg::{all_finite, axpby, copy, dot, fill, norm_inf};
use super::problem::Problem;
use super::workspace::{Dir, KktWork, LinWork, Scaling, Workspace};
use super::{Float, Pivot, Settings};

/// Value of the WᵀW block's diagonal at row `i` of a cone.
fn hs_diag<T: Float>(kind: Kind, w: &[T], eta: T, i: usize) -> T {
    match kind {
        Kind::Zero => T::ZERO,
        Kind::Nonneg => {
            let wi = w.get(i).copied().unwrap_or(T::ZERO);
            wi * wi
        }
        Kind::Soc => soc_hs_entry(w, eta, i, i),
    }
}

/// Writes the regularised KKT matrix into `factor` and factorises it; false
/// if a pivot came out zero or non-finite.
pub(super) fn assemble_and_factor<T: Float, const M: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M>,
    factor: &mut [T],
    settings: &Settings<T>,
) -> bool {
    let k = &prob.st.kkt;
    let n = prob.st.n;
    let at_pos = |i: usize| k.diag.get(i).map(|&p| p as usize);

    // ∞-norm of the unregularised diagonal (NaN-propagating, as clarabel)
    let mut maxdiag = T::ZERO;
    let mut nan = false;
    let mut see = |v: T| {
        nan |= v.is_nan();
        maxdiag = maxdiag.fmax(v.abs());
    };
    for (r, c, v) in prob.p.iter() {
        if r == c {
            see(v);
        }
    }
    for b in blocks(prob.cones()) {
        let (Some(w), eta) = (sc.w.get(b.range()), sc.eta.get(b.off).copied().unwrap_or(T::ONE)) else {
            continue;
        };
        for i in 0..b.dim {
            see(hs_diag(b.kind, w, eta, i));
        }
    }
    if nan {
        maxdiag = T::from_f64(f64::NAN);
    }
    let delta = settings.static_regularization_constant + settings.static_regularization_proportional * maxdiag;

    fill(factor, T::ZERO);
    for j in 0..n {
        if let Some(f) = at_pos(j).and_then(|p| factor.get_mut(p)) {
            *f = delta;
        }
    }
    let mut soc_pos = k.soc_pos.iter();
    for b in blocks(prob.cones()) {
        let (Some(w), eta) = (sc.w.get(b.range()), sc.eta.get(b.off).copied().unwrap_or(T::ONE)) else {
            continue;
        };
        let cone_diag = k.diag.get(n..).and_then(|d| d.get(b.range())).unwrap_or(&[]);
        for (i, &p) in cone_diag.iter().enumerate() {
            if let Some(f) = factor.get_mut(p as usize) {
                *f = -hs_diag(b.kind, w, eta, i) - delta;
            }
        }
        if b.kind == Kind::Soc {
            for r in 0..b.dim {
                for c in (r..b.dim).skip(1) {
                    if let Some(f) = soc_pos.next().and_then(|&p| factor.get_mut(p as usize)) {
                        *f = -soc_hs_entry(w, eta, r, c);
                    }
                }
            }
        }
    }
    for (&pos, (_, _, v)) in k.p_pos.iter().zip(prob.p.iter()) {
        if let Some(f) = factor.get_mut(pos as usize) {
            *f += v;
        }
    }
    for (&pos, (_, _, v)) in k.a_pos.iter().zip(prob.a.iter()) {
        if let Some(f) = factor.get_mut(pos as usize) {
            *f += v;
        }
    }

    let pivot = Pivot {
        eps: settings.dynamic_regularization_eps,
        delta: settings.dynamic_regularization_delta,
    };
    let _replaced = (k.factor)(factor, &pivot);
    k.diag
        .iter()
        .all(|&p| factor.get(p as usize).is_some_and(|d| d.recip().is_finite()))
}

/// out ← K ξ with K the unregularised KKT matrix [P, Aᵀ; A, −WᵀW].
fn kkt_mul<T: Float, const M: usize, const D: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M>,
    out: &mut [T; D],
    xi: &[T; D],
) {
    let n = prob.st.n;
    let (Some((ox, oz)), Some((xx, xz))) = (out.split_at_mut_checked(n), xi.split_at_checked(n)) else {
        return;
    };
    fill(ox, T::ZERO);
    prob.p.symv_add(ox, xx);
    prob.a.gemv_t_add(ox, xz);
    hs_mul_assembled(prob, sc, oz, xz);
    prob.a.gemv_add(oz, xx);
}

/// y ← −WᵀW x with the block entries rounded exactly as assembled, so that
/// refinement converges to the solution of the factored matrix (less δ).
fn hs_mul_assembled<T: Float, const M: usize>(prob: &Problem<'_, T>, sc: &Scaling<T, M>, y: &mut [T], x: &[T]) {
    for b in blocks(prob.cones()) {
        let r = b.range();
        let (Some(y), Some(x), Some(w)) = (y.get_mut(r.clone()), x.get(r.clone()), sc.w.get(r)) else {
            continue;
        };
        match b.kind {
            Kind::Zero => fill(y, T::ZERO),
            Kind::Nonneg => {
                for ((yi, &wi), &xi) in y.iter_mut().zip(w).zip(x) {
                    *yi = -(wi * wi) * xi;
                }
            }
            Kind::Soc => {
                let eta = sc.eta.get(b.off).copied().unwrap_or(T::ONE);
                for (i, yi) in y.iter_mut().enumerate() {
                    let mut acc = T::ZERO;
                    for (j, &xj) in x.iter().enumerate() {
                        let (r, c) = if i <= j { (i, j) } else { (j, i) };
                        acc += -soc_hs_entry(w, eta, r, c) * xj;
                    }
                    *yi = acc;
                }
            }
        }
    }
}

/// e ← b − K ξ; returns ‖e‖∞.
fn refine_error<T: Float, const M: usize, const D: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M>,
    e: &mut [T; D],
    b: &[T; D],
    xi: &[T; D],
) -> T {
    kkt_mul(prob, sc, e, xi);
    for (ei, &bi) in e.iter_mut().zip(b.iter()) {
        *ei = bi - *ei;
    }
    norm_inf(e)
}

/// x ← K̃⁻¹ r through the generated triangular solves, in pivot order.
fn factored_solve<T: Float, const D: usize>(
    prob: &Problem<'_, T>,
    factor: &[T],
    y: &mut [T; D],
    x: &mut [T; D],
    r: &[T; D],
) {
    let k = &prob.st.kkt;
    for (yi, &p) in y.iter_mut().zip(k.perm) {
        *yi = r.get(p as usize).copied().unwrap_or(T::ZERO);
    }
    (k.solve)(factor, y);
    for (&yi, &p) in y.iter().zip(k.perm) {
        if let Some(xi) = x.get_mut(p as usize) {
            *xi = yi;
        }
    }
}

/// lin.x ← K⁻¹ lin.b, refined; false if the result is not finite.
pub(super) fn solve<T: Float, const M: usize, const D: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M>,
    factor: &[T],
    lin: &mut LinWork<T, D>,
    settings: &Settings<T>,
) -> bool {
    let LinWork { b, x, e, dx, y } = lin;
    factored_solve(prob, factor, y, x, b);
    if !settings.iterative_refinement_enable {
        return all_finite(x);
    }
    let reltol = settings.iterative_refinement_reltol;
    let abstol = settings.iterative_refinement_abstol;
    let stopratio = settings.iterative_refinement_stop_ratio;
    let normb = norm_inf(b);
    let mut norme = refine_error(prob, sc, e, b, x);
    if !norme.is_finite() {
        return false;
    }
    for _ in 0..settings.iterative_refinement_max_iter {
        if norme <= abstol + reltol * normb {
            break;
        }
        let lastnorme = norme;
        factored_solve(prob, factor, y, dx, e);
        axpby(dx, T::ONE, x, T::ONE);
        norme = refine_error(prob, sc, e, b, dx);
        if !norme.is_finite() {
            return false;
        }
        let ratio = lastnorme / norme;
        if ratio < stopratio {
            if ratio > T::ONE {
                core::mem::swap(x, dx);
            }
            break;
        }
        core::mem::swap(x, dx);
    }
    true
}

/// lin.b ← [rx; rz].
fn set_rhs<T: Float, const D: usize>(lin: &mut LinWork<T, D>, rx: &[T], rz: &[T]) {
    for (bi, &v) in lin.b.iter_mut().zip(rx.iter().chain(rz)) {
        *bi = v;
    }
}

/// Splits lin.x into (x, z) parts, copying whichever is asked for.
fn get_lhs<T: Float, const D: usize>(lin: &LinWork<T, D>, n: usize, x: Option<&mut [T]>, z: Option<&mut [T]>) {
    if let Some(x) = x {
        copy(x, lin.x.get(..n).unwrap_or(&[]));
    }
    if let Some(z) = z {
        copy(z, lin.x.get(n..).unwrap_or(&[]));
    }
}

/// Refactors with the current scaling and solves K[x2; z2] = [−q; b].
pub(super) fn update<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
    settings: &Settings<T>,
) -> bool {
    let Workspace {
        factor, scaling, kkt, ..
    } = ws;
    if !assemble_and_factor(prob, scaling, factor, settings) {
        return false;
    }
    let KktWork { x2, z2, workx, lin, .. } = kkt;
    for (w, &q) in workx.iter_mut().zip(prob.q) {
        *w = -q;
    }
    set_rhs(lin, workx, prob.b);
    let ok = solve(prob, scaling, factor, lin, settings);
    if ok {
        get_lhs(lin, N, Some(x2), Some(z2));
    }
    ok
}

/// Initial (x, s, z) from the factorisation at identity scaling
/// (clarabel `solve_initial_point`); the caller shifts (s, z) into K.
pub(super) fn solve_initial_point<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
    settings: &Settings<T>,
) -> bool {
    let Workspace {
        x,
        s,
        z,
        factor,
        scaling,
        kkt,
        ..
    } = ws;
    let KktWork { workx, lin, .. } = kkt;
    if prob.p.row.is_empty() {
        // LP: [0; b] gives (x, −s), [−q; 0] gives z
        fill(workx, T::ZERO);
        set_rhs(lin, workx, prob.b);
        let ok = solve(prob, scaling, factor, lin, settings);
        if ok {
            get_lhs(lin, N, Some(x), Some(s));
        }
        for v in s.iter_mut() {
            *v = -*v;
        }
        if !ok {
            return false;
        }
        for (w, &q) in workx.iter_mut().zip(prob.q) {
            *w = -q;
        }
        for (bi, &v) in lin.b.iter_mut().zip(workx.iter().chain(core::iter::repeat(&T::ZERO))) {
            *bi = v;
        }
        let ok = solve(prob, scaling, factor, lin, settings);
        if ok {
            get_lhs(lin, N, None, Some(z));
        }
        ok
    } else {
        // QP: [−q; b] gives (x, z), s = −z
        for (w, &q) in workx.iter_mut().zip(prob.q) {
            *w = -q;
        }
        set_rhs(lin, workx, prob.b);
        let ok = solve(prob, scaling, factor, lin, settings);
        if ok {
            get_lhs(lin, N, Some(x), Some(z));
        }
        for (si, &zi) in s.iter_mut().zip(z.iter()) {
            *si = -zi;
        }
        ok
    }
}

/// Solves the Newton system of the embedding for `ws.step` from `ws.rhs`
/// (clarabel `DefaultKKTSystem::solve`); `affine` selects the shortcut
/// Wᵀ(λ \ λ∘λ) = s.
pub(super) fn solve_step<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
    affine: bool,
    settings: &Settings<T>,
) -> bool {
    let Workspace {
        x,
        s,
        z,
        tau,
        kappa,
        factor,
        step,
        rhs,
        scaling,
        kkt,
        ..
    } = ws;
    let KktWork {
        x1,
        z1,
        x2,
        z2,
        workx,
        workz,
        work_conic,
        lin,
    } = kkt;
    let (tau, kappa) = (*tau, *kappa);
    let Dir {
        x: rhs_x,
        s: rhs_s,
        z: rhs_z,
        tau: rhs_tau,
        kappa: rhs_kappa,
    } = rhs;

    copy(workx, rhs_x);
    if affine {
        copy(work_conic, s);
    } else {
        ds_from_dz_offset(prob.cones(), scaling, work_conic, rhs_s, z);
    }
    for ((w, &c), &r) in workz.iter_mut().zip(work_conic.iter()).zip(rhs_z.iter()) {
        *w = T::ONE * c + (-T::ONE) * r;
    }
    set_rhs(lin, workx, workz);
    if !solve(prob, scaling, factor, lin, settings) {
        return false;
    }
    get_lhs(lin, N, Some(x1), Some(z1));

    // Δτ
    let two = T::from_f64(2.0);
    let tinv = tau.recip();
    for (xi, &v) in workx.iter_mut().zip(x.iter()) {
        *xi = tinv * v;
    }
    let tau_num = *rhs_tau - *rhs_kappa / tau + dot(prob.q, x1) + dot(prob.b, z1) + two * prob.p.quad_form(workx, x1);
    axpby(workx, -T::ONE, x2, T::ONE);
    let mut tau_den = kappa / tau - dot(prob.q, x2) - dot(prob.b, z2);
    tau_den += prob.p.quad_form(workx, workx) - prob.p.quad_form(x2, x2);
    let dtau = tau_num / tau_den;
    step.tau = dtau;

    // (Δx, Δz)
    for ((d, &a), &b) in step.x.iter_mut().zip(x1.iter()).zip(x2.iter()) {
        *d = T::ONE * a + dtau * b;
    }
    for ((d, &a), &b) in step.z.iter_mut().zip(z1.iter()).zip(z2.iter()) {
        *d = T::ONE * a + dtau * b;
    }

    // Δs = −(WᵀWΔz + offset)
    mul_hs(prob.cones(), scaling, &mut step.s, &step.z);
    axpby(&mut step.s, -T::ONE, work_conic, -T::ONE);

    // Δκ
    step.kappa = -(*rhs_kappa + kappa * dtau) / tau;
    true
}
