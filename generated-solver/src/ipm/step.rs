//! The affine and combined (Mehrotra) steps, step length and update of the
//! iterate (clarabel `DefaultVariables` and the step part of
//! `DefaultSolver::solve`).

use super::cones::{combined_offset, finish_step};
use super::kkt::{self, halves, halves_mut};
use super::linalg::{copy, narrow_into, scale, widen_into};
use super::problem::Problem;
use super::workspace::{KktWork, Step, Workspace};
use super::{Float, Settings};

/// Factorises the KKT matrix at the current scaling and takes the affine
/// step: right-hand side (rx, λ∘λ, rz, rτ, τκ), whose conic offset
/// Wᵀ(λ \ λ∘λ) is s. [`kkt::update`] solves it together with the
/// embedding's constant system.
pub(super) fn affine<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    settings: &Settings<T>,
) -> bool {
    copy(&mut ws.step.s, &ws.s);
    let rhs_tau = ws.res.rtau;
    let rhs_kappa = ws.tau * ws.kappa;
    kkt::update(prob, ws, settings) && kkt::embed_step(prob, ws, rhs_tau, rhs_kappa, false)
}

/// Combined step from the affine one in `ws.step`: right-hand side
/// ((1−σ)rx, λ∘λ + W⁻¹Δs∘WΔz − σμe, (1−σ)rz, (1−σ)rτ, τκ + mΔτΔκ − σμ);
/// `m` damps the Mehrotra correction. Returns the system solved (for the
/// centrality correctors), or `None` if the solve failed.
pub(super) fn combined<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    sigma: T,
    mu: T,
    m: T,
    settings: &Settings<T>,
) -> Option<Combined<T>> {
    let sigma_mu = sigma * mu;
    let one_minus = T::ONE - sigma;
    let rhs_tau = one_minus * ws.res.rtau;
    let rhs_kappa = -sigma_mu + m * ws.step.tau * ws.step.kappa + ws.tau * ws.kappa;
    {
        let Workspace {
            z, step, scaling, kkt, ..
        } = ws;
        let Step { xz, s: ds, .. } = step;
        let KktWork { e, .. } = kkt;
        let dz = halves_mut(xz, N).1;
        if m != T::ONE {
            scale(dz, m);
        }
        combined_offset(&prob.st.cone_groups, scaling, z, dz, ds, halves_mut(e, N).1, sigma_mu);
    }
    kkt::solve_step(prob, ws, one_minus, rhs_tau, rhs_kappa, settings).then_some(Combined {
        one_minus,
        sigma_mu,
        rhs_tau,
        rhs_kappa,
    })
}

/// Completes `ws.step` with Δs and returns the largest step along it
/// keeping the iterate in the cone (before the step fraction).
pub(super) fn step_length<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
) -> T {
    let st = &mut ws.step;
    let at = if st.tau < T::ZERO { -ws.tau / st.tau } else { T::MAX };
    let ak = if st.kappa < T::ZERO {
        -ws.kappa / st.kappa
    } else {
        T::MAX
    };
    let alpha = [at, ak, T::ONE].iter().fold(T::INFINITY, |r, &v| r.fmin(v));
    let dz = halves(&st.xz, N).1;
    finish_step(&prob.st.cone_groups, &ws.scaling, dz, &mut st.s, &ws.z, &ws.s, alpha)
}

/// (x, s, z, τ, κ) += α·step, the iterate it leaves kept first when
/// [`Float::KEEPS_ITERATE`] (see [`keep_iterate`]).
pub(super) fn add_step<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
    alpha: T,
) {
    if T::KEEPS_ITERATE {
        keep_iterate(ws);
    }
    let Workspace {
        x,
        s,
        z,
        tau,
        kappa,
        step,
        ..
    } = ws;
    let (dx, dz) = halves(&step.xz, N);
    for (v, &d) in x.iter_mut().zip(dx) {
        *v += alpha * d;
    }
    for (v, &d) in s.iter_mut().zip(&step.s) {
        *v += alpha * d;
    }
    for (v, &d) in z.iter_mut().zip(dz) {
        *v += alpha * d;
    }
    *tau += alpha * step.tau;
    *kappa += alpha * step.kappa;
}

/// Back to the iterate the last [`add_step`] (of length α) left: its copy
/// when [`Float::KEEPS_ITERATE`], else the step taken back.
pub(super) fn take_back<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
    alpha: T,
) {
    if T::KEEPS_ITERATE {
        restore_iterate(ws);
    } else {
        add_step(ws, -alpha);
    }
}

/// Keeps the iterate (x, s, z, τ, κ): x and s in `kkt.e` (N + M = D
/// values), z at the end of the factor storage (M of its D values, in the
/// factor's precision: exactly), τ and κ beside them. Both vectors are
/// scratch until the next iteration's solves.
fn keep_iterate<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
) {
    move_iterate(ws, true);
}

/// Back to the iterate [`keep_iterate`] kept, exactly.
fn restore_iterate<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
) {
    move_iterate(ws, false);
}

/// The iterate into its kept copy (`keep`), or back.
fn move_iterate<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
    keep: bool,
) {
    let Workspace {
        x,
        s,
        z,
        tau,
        kappa,
        kkt,
        factor,
        ..
    } = ws;
    let (px, ps) = halves_mut(&mut kkt.e, N);
    let pz = kkt::split_factor::<T, D>(factor).1;
    let tk = &mut kkt.prev_tau_kappa;
    if keep {
        copy(px, x);
        copy(ps, s);
        widen_into(pz, z);
        *tk = [*tau, *kappa];
    } else {
        copy(x, px);
        copy(s, ps);
        narrow_into(z, pz);
        [*tau, *kappa] = *tk;
    }
}

/// The Newton system of the combined step: what the correctors re-solve.
#[derive(Clone, Copy)]
#[cfg_attr(not(feature = "centrality-correctors"), allow(dead_code))]
pub(super) struct Combined<T> {
    /// Factor of the residuals (1 − σ).
    pub(super) one_minus: T,
    /// σμ.
    pub(super) sigma_mu: T,
    /// τ part of the right-hand side.
    pub(super) rhs_tau: T,
    /// κ part of the right-hand side.
    pub(super) rhs_kappa: T,
}
