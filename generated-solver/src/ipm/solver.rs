//! The predictor-corrector loop (clarabel `solver/core/solver.rs`), for
//! symmetric cones with primal-dual scaling only, with optional centrality
//! correctors on the combined step (`corrector.rs`, behind the
//! `centrality-correctors` feature).

use super::cones::{degree, shift_to_interior};
#[cfg(feature = "centrality-correctors")]
use super::corrector;
use super::linalg::{all_finite, fill};
use super::problem::Problem;
use super::termination::Progress;
use super::workspace::Workspace;
use super::{Float, Info, Settings, Status, kkt, residuals, step};

/// clarabel's `min_terminate_step_length`: a combined step this short ends
/// the solve with [`Status::InsufficientProgress`].
const MIN_TERMINATE_STEP_LENGTH: f64 = 1e-4;

/// Halvings of a step whose iterate cannot be scaled (a second-order
/// cone's s, z or scaling point off the interior by rounding) before the
/// solve ends [`Status::NumericalError`]. landing_f32_n150's draw 130 (badly
/// scaled, barely infeasible) needed one at iteration 33 and then
/// certified infeasibility at 40, as clarabel does (`cargo xtask solve
/// spec/landing_f32_n150.toml --solver generated --draw 130`); landing_n150's
/// 200 draws in f64 take none (`cargo xtask verify` prints the same line).
const MAX_BACKTRACKS: u32 = 3;

/// How much more static regularisation [`affine_or_retry`] takes for its
/// second factorisation.
const RETRY_REGULARIZATION: f64 = 100.0;

/// Runs the interior-point method on the equilibrated problem `prob`, then
/// unscales the solution in `ws`.
pub(super) fn run<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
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
    let mut backtracks = 0;

    default_start(prob, ws, settings);

    loop {
        residuals::update(prob, ws);
        mu = (ws.res.dot_sz + ws.tau * ws.kappa) / central;
        pr.save_scalars(mu, alpha, iter);
        pr.update(ws, normq, normb);
        if let Some(log) = settings.on_iteration {
            log(&pr.info.to_f64());
        }

        if pr.check_termination(&ws.res, settings, iter) {
            if pr.info.status == Status::InsufficientProgress {
                // back to the previous iterate (check_termination flags
                // this only after a step, of length α)
                pr.reset_to_prev();
                step::take_back(ws, alpha);
            }
            break;
        }

        if !kkt::assemble(prob, ws, false, settings) {
            if alpha > T::ZERO && backtracks < MAX_BACKTRACKS {
                // the step's rounding left a cone's point on its boundary:
                // take half of it, and look at that iterate instead
                step::take_back(ws, alpha);
                alpha *= T::from_f64(0.5);
                step::add_step(ws, alpha);
                backtracks += 1;
                continue;
            }
            pr.info.status = Status::NumericalError;
            break;
        }
        backtracks = 0;
        iter = iter.saturating_add(1);

        let mut sys = None;
        if affine_or_retry(prob, ws, settings) {
            alpha = step::step_length(prob, ws);
            let t = T::ONE - alpha;
            let sigma = t * t * t;
            let m = if iter > 1 { T::ONE } else { alpha };
            sys = step::combined(prob, ws, sigma, mu, m, settings);
        }
        let Some(sys) = sys else {
            pr.info.status = Status::NumericalError;
            alpha = T::ZERO;
            break;
        };

        alpha = step::step_length(prob, ws);
        #[cfg(feature = "centrality-correctors")]
        {
            alpha = corrector::correct(prob, ws, &sys, alpha, settings);
        }
        #[cfg(not(feature = "centrality-correctors"))]
        let _ = sys;
        alpha *= settings.max_step_fraction;
        if alpha <= T::ZERO.fmax(T::from_f64(MIN_TERMINATE_STEP_LENGTH)) {
            pr.info.status = Status::InsufficientProgress;
            alpha = T::ZERO;
            break;
        }

        pr.save_prev();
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
    // a solution the caller would act on must be a number: what went wrong
    // on the way (e.g. τ lost to rounding) is a numerical error, not a plan
    let usable = matches!(pr.info.status, Status::Solved | Status::AlmostSolved);
    if usable && !(all_finite(&ws.x) && all_finite(&ws.s) && all_finite(&ws.z)) {
        pr.info.status = Status::NumericalError;
    }
    pr.info
}

/// [`step::affine`], and if its solves come back non-finite once more with
/// [`RETRY_REGULARIZATION`] times the static regularisation (the matrix
/// reassembled). The stage-wise order eliminates the equality rows first,
/// whose pivots are the regularisation δ alone, so a variable's Schur
/// complement cancels terms of size |A|²/δ down to δ; an iterate whose
/// scaling makes that cancellation lose the sign of a pivot leaves the
/// dynamic regularisation replacing it and the factor growing without
/// bound (seen on landing_n150's draw 94 at 1e-10 with one centrality
/// corrector: 22 pivots replaced, entries of 1e111, at iteration 4). The
/// retried factorisation is of a farther matrix; the step solves refine
/// against the unregularised one. Solves whose first factorisation
/// succeeds are unchanged to the bit.
fn affine_or_retry<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    settings: &Settings<T>,
) -> bool {
    // one loop, not two copies of the (inlined) factorisation and solves
    let mut reg = *settings;
    for retry in [false, true] {
        if retry {
            reg.static_regularization_constant *= T::from_f64(RETRY_REGULARIZATION);
            if !kkt::assemble(prob, ws, false, &reg) {
                return false;
            }
        }
        if step::affine(prob, ws, &reg) {
            return true;
        }
    }
    false
}

/// Initial point: factor at identity scaling, solve, shift into K.
fn default_start<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    settings: &Settings<T>,
) {
    let cones = prob.cones();
    fill(&mut ws.x, T::ZERO);
    fill(&mut ws.s, T::ZERO);
    fill(&mut ws.z, T::ZERO);
    // as clarabel, failures here surface at the first iteration (which
    // refactors, so the factorisation's [x₂; z₂] solve is not needed here)
    let _ = kkt::assemble(prob, ws, true, settings)
        && kkt::factorise(prob, kkt::split_factor::<T, D>(&mut ws.factor).0, settings)
        && kkt::solve_initial_point(prob, ws, settings);
    shift_to_interior(cones, &mut ws.s, true);
    shift_to_interior(cones, &mut ws.z, false);
    ws.tau = T::ONE;
    ws.kappa = T::ONE;
}

/// Back to the caller's units: x = D x̂/τ, z = E ẑ/(cτ), s = E⁻¹ ŝ/τ, with κ
/// in place of τ for an infeasibility certificate.
fn unscale<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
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
    for (s, &e) in ws.s.iter_mut().zip(eq.e.iter()) {
        *s = (*s * e.recip()) * scaleinv;
    }
    ws.tau *= scaleinv;
    ws.kappa *= scaleinv;
}
