//! Right-hand sides of the affine and combined (Mehrotra) steps, step length
//! and update of the iterate (clarabel `DefaultVariables`).

use super::cones::{affine_ds, combined_ds_shift, step_length as cone_step_length};
use super::linalg::{axpby, scale};
use super::problem::Problem;
use super::workspace::Workspace;
use super::{Float, Settings};

/// rhs ← (rx, λ∘λ, rz, rτ, τκ).
pub(super) fn affine_rhs<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
) {
    let Workspace {
        tau,
        kappa,
        rhs,
        res,
        scaling,
        ..
    } = ws;
    rhs.x = res.rx;
    rhs.z = res.rz;
    affine_ds(prob.cones(), scaling, &mut rhs.s);
    rhs.tau = res.rtau;
    rhs.kappa = *tau * *kappa;
}

/// rhs ← ((1−σ)rx, λ∘λ + W⁻¹Δs∘WΔz − σμe, (1−σ)rz, (1−σ)rτ,
/// τκ + mΔτΔκ − σμ), from the affine step in `ws.step` (which it overwrites
/// with scaled copies); `m` damps the Mehrotra correction.
pub(super) fn combined_rhs<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
    sigma: T,
    mu: T,
    m: T,
) {
    let Workspace {
        tau,
        kappa,
        rhs,
        res,
        scaling,
        step,
        ..
    } = ws;
    let sigma_mu = sigma * mu;
    let one_minus = T::ONE - sigma;
    for (r, &v) in rhs.x.iter_mut().zip(res.rx.iter()) {
        *r = one_minus * v + T::ZERO * *r;
    }
    rhs.tau = one_minus * res.rtau;
    rhs.kappa = -sigma_mu + m * step.tau * step.kappa + *tau * *kappa;

    if m != T::ONE {
        scale(&mut step.z, m);
    }
    // rhs.z is the shift's workspace; rhs.s still holds λ∘λ
    combined_ds_shift(prob.cones(), scaling, &mut rhs.z, &mut step.z, &mut step.s, sigma_mu);
    axpby(&mut rhs.s, T::ONE, &rhs.z, T::ONE);
    for (r, &v) in rhs.z.iter_mut().zip(res.rz.iter()) {
        *r = one_minus * v + T::ZERO * *r;
    }
}

/// Largest step along `ws.step` keeping the iterate in the cone (times the
/// step fraction for the combined step).
pub(super) fn step_length<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &Workspace<T, N, M, D, F>,
    combined: bool,
    settings: &Settings<T>,
) -> T {
    let st = &ws.step;
    let at = if st.tau < T::ZERO { -ws.tau / st.tau } else { T::MAX };
    let ak = if st.kappa < T::ZERO {
        -ws.kappa / st.kappa
    } else {
        T::MAX
    };
    let alpha = [at, ak, T::ONE].iter().fold(T::INFINITY, |r, &v| r.fmin(v));
    let alpha = cone_step_length(prob.cones(), &st.z, &st.s, &ws.z, &ws.s, alpha);
    if combined {
        alpha * settings.max_step_fraction
    } else {
        alpha
    }
}

/// (x, s, z, τ, κ) += α·step.
pub(super) fn add_step<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    ws: &mut Workspace<T, N, M, D, F>,
    alpha: T,
) {
    let Workspace {
        x,
        s,
        z,
        tau,
        kappa,
        step,
        ..
    } = ws;
    axpby(x, alpha, &step.x, T::ONE);
    axpby(s, alpha, &step.s, T::ONE);
    axpby(z, alpha, &step.z, T::ONE);
    *tau += alpha * step.tau;
    *kappa += alpha * step.kappa;
}
