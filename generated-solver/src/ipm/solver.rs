//! The predictor-corrector loop (clarabel `solver/core/solver.rs`), for
//! symmetric cones with primal-dual scaling only.

use super::cones::{degree, set_identity_scaling, shift_to_interior, update_scaling};
use super::linalg::fill;
use super::problem::Problem;
use super::termination::Progress;
use super::workspace::Workspace;
use super::{Float, Info, Settings, Status, kkt, residuals, step};

/// clarabel's `min_terminate_step_length`: a combined step this short ends
/// the solve with [`Status::InsufficientProgress`].
const MIN_TERMINATE_STEP_LENGTH: f64 = 1e-4;

/// Runs the interior-point method on the equilibrated problem `prob`, then
/// unscales the solution in `ws`.
pub(super) fn run<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
    settings: &Settings<T>,
    normq: T,
    normb: T,
) -> Info<T> {
    let cones = prob.cones();
    let central = T::from_f64(degree(cones).saturating_add(1) as f64);
    let mut pr = Progress::new();
    let mut iter: u32 = 0;
    let mut alpha = T::ZERO;
    let mut mu;

    default_start(prob, ws, settings);

    loop {
        residuals::update(prob, ws);
        mu = (ws.res.dot_sz + ws.tau * ws.kappa) / central;
        pr.save_scalars(mu, alpha, iter);
        pr.update(ws, normq, normb);

        if pr.check_termination(&ws.res, settings, iter) {
            if pr.info.status == Status::InsufficientProgress {
                pr.reset_to_prev();
                restore_prev(ws);
            }
            break;
        }

        if !update_scaling(cones, &ws.s, &ws.z, &mut ws.scaling) {
            pr.info.status = Status::NumericalError;
            break;
        }
        iter = iter.saturating_add(1);

        let mut ok = kkt::update(prob, ws, settings);
        step::affine_rhs(prob, ws);
        ok = ok && kkt::solve_step(prob, ws, true, settings);
        if ok {
            alpha = step::step_length(prob, ws, false, settings);
            let t = T::ONE - alpha;
            let sigma = t * t * t;
            let m = if iter > 1 { T::ONE } else { alpha };
            step::combined_rhs(prob, ws, sigma, mu, m);
            ok = kkt::solve_step(prob, ws, false, settings);
        }
        if !ok {
            pr.info.status = Status::NumericalError;
            alpha = T::ZERO;
            break;
        }

        alpha = step::step_length(prob, ws, true, settings);
        if alpha <= T::ZERO.fmax(T::from_f64(MIN_TERMINATE_STEP_LENGTH)) {
            pr.info.status = Status::InsufficientProgress;
            alpha = T::ZERO;
            break;
        }

        pr.save_prev();
        save_prev(ws);
        step::add_step(ws, alpha);
    }

    if alpha == T::ZERO {
        pr.save_scalars(mu, alpha, iter);
    }
    if matches!(
        pr.info.status,
        Status::NumericalError | Status::InsufficientProgress | Status::MaxIterations
    ) {
        pr.check_convergence_almost(&ws.res, settings);
    }
    unscale(ws, pr.info.status);
    pr.info
}

/// Initial point: factor at identity scaling, solve, shift into K.
fn default_start<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F>,
    settings: &Settings<T>,
) {
    let cones = prob.cones();
    fill(&mut ws.x, T::ZERO);
    fill(&mut ws.s, T::ZERO);
    fill(&mut ws.z, T::ZERO);
    set_identity_scaling(cones, &mut ws.scaling);
    // as clarabel, failures here surface at the first iteration
    let _ = kkt::update(prob, ws, settings);
    let _ = kkt::solve_initial_point(prob, ws, settings);
    shift_to_interior(cones, &mut ws.s, true);
    shift_to_interior(cones, &mut ws.z, false);
    ws.tau = T::ONE;
    ws.kappa = T::ONE;
}

fn save_prev<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    ws: &mut Workspace<T, N, M, D, F>,
) {
    ws.prev.x = ws.x;
    ws.prev.s = ws.s;
    ws.prev.z = ws.z;
    ws.prev.tau = ws.tau;
    ws.prev.kappa = ws.kappa;
}

fn restore_prev<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    ws: &mut Workspace<T, N, M, D, F>,
) {
    ws.x = ws.prev.x;
    ws.s = ws.prev.s;
    ws.z = ws.prev.z;
    ws.tau = ws.prev.tau;
    ws.kappa = ws.prev.kappa;
}

/// Back to the caller's units: x = D x̂/τ, z = E ẑ/(cτ), s = E⁻¹ ŝ/τ, with κ
/// in place of τ for an infeasibility certificate.
fn unscale<T: Float, const N: usize, const M: usize, const D: usize, const F: usize>(
    ws: &mut Workspace<T, N, M, D, F>,
    status: Status,
) {
    let infeasible = matches!(
        status,
        Status::PrimalInfeasible
            | Status::DualInfeasible
            | Status::AlmostPrimalInfeasible
            | Status::AlmostDualInfeasible
    );
    let scaleinv = if infeasible { ws.kappa.recip() } else { ws.tau.recip() };
    let eq = &ws.equil;
    let zc = scaleinv * eq.c.recip();
    for (x, &d) in ws.x.iter_mut().zip(eq.d.iter()) {
        *x = (*x * d) * scaleinv;
    }
    for (z, &e) in ws.z.iter_mut().zip(eq.e.iter()) {
        *z = (*z * e) * zc;
    }
    for (s, &ei) in ws.s.iter_mut().zip(eq.einv.iter()) {
        *s = (*s * ei) * scaleinv;
    }
    ws.tau *= scaleinv;
    ws.kappa *= scaleinv;
}
