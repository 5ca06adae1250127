//! Gondzio's centrality correctors on the Mehrotra direction, for
//! symmetric cones (in the Jordan algebra of each cone, at the NT scaling).
//!
//! Clarabel takes the Mehrotra direction as it is; on the landing problems
//! its steps are 0.4–0.7 of the way to the boundary through most of a
//! solve, a sign that a few cones far from the central path block it. A
//! corrector asks for a longer trial step α̃ = α + δ, measures the
//! complementarity of the NT-scaled iterates λ + α̃WΔz and λ + α̃W⁻¹Δs at
//! it, moves its eigenvalues into [β_min σμ, β_max σμ] and adds the
//! direction that makes that change (one more solve with the same factor).
//! It is kept only if it lengthens the step by γδ or more; else the
//! direction before it is restored. Iterations whose step solves need
//! iterative refinement take no corrector (the saved direction lives in
//! the refinement's vectors), nor do f32 solvers (whose solves run in
//! the vector the direction is kept in). The homogeneous pair τκ is left as the
//! Mehrotra direction has it: centring it too let τ and κ fall to zero
//! together on tight solves (the gap stalls at 1e-8 while μ falls to
//! 1e-23).
//!
//! Compiled only with the crate's `centrality-correctors` feature, and off
//! by default there ([`Settings::max_centrality_correctors`] 0). On
//! landing_n150 one corrector per iteration takes the median iterations
//! from 24 to 20 and the draws needing more than clarabel from 25 of 200 to
//! none (`cargo xtask verify spec/landing_n150.toml --correctors 1`), but
//! an attempt costs about a quarter of an iteration, so the solve is about
//! 5 % slower (`cargo xtask bench … --correctors 1`: 6.5x clarabel
//! against 6.8x).

use super::cones::{Target, corrector_offset};
use super::kkt::{self, halves, halves_mut};
use super::linalg::{copy, narrow_into, widen_into};
use super::problem::Problem;
use super::step::{self, Combined};
use super::workspace::Workspace;
use super::{Float, Settings};

/// Lower bound of the target, times σμ.
const BETA_MIN: f64 = 0.1;
/// Upper bound of the target, times σμ.
const BETA_MAX: f64 = 10.0;
/// Lengthening of the trial step over the direction's. 0.1 (session 12)
/// left 4 of landing_n150's 200 draws over clarabel's iterations, 0.3
/// none (`cargo xtask verify spec/landing_n150.toml --correctors 1`).
const DELTA_ALPHA: f64 = 0.3;
/// Share of [`DELTA_ALPHA`] a corrector must gain to be kept.
const GAMMA: f64 = 0.1;

/// Applies up to `settings.max_centrality_correctors` correctors to the
/// finished direction in `ws.step`, whose step length (before the step
/// fraction) is `alpha`; returns the step length of the direction left in
/// `ws.step`. A failed solve restores the direction before it.
pub(super) fn correct<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    sys: &Combined<T>,
    alpha: T,
    settings: &Settings<T>,
) -> T {
    let target = Target {
        lo: T::from_f64(BETA_MIN) * sys.sigma_mu,
        hi: T::from_f64(BETA_MAX) * sys.sigma_mu,
    };
    let delta = T::from_f64(DELTA_ALPHA);
    let need = T::from_f64(GAMMA * DELTA_ALPHA);
    let mut alpha = alpha;
    // a refined iteration's step solves need the refinement's vectors, and
    // an f32 solver's solves the vector the direction would be kept in
    let rounds = if ws.kkt.refine_steps || !kkt::solves_in_place::<T>() {
        0
    } else {
        settings.max_centrality_correctors
    };
    for _ in 0..rounds {
        if alpha >= T::ONE {
            break;
        }
        let trial = (alpha + delta).fmin(T::ONE);
        let tk = save(ws);
        {
            let Workspace { z, step, scaling, .. } = &mut *ws;
            let dz = halves(&step.xz, N).1;
            corrector_offset(&prob.st.cone_groups, scaling, z, dz, &mut step.s, trial, &target);
        }
        let ok = kkt::solve_step(prob, ws, sys.one_minus, sys.rhs_tau, sys.rhs_kappa, settings);
        let longer = if ok { step::step_length(prob, ws) } else { T::ZERO };
        if longer >= alpha + need {
            alpha = longer;
        } else {
            restore(ws, tk);
            break;
        }
    }
    alpha
}

/// Keeps the direction in `ws.step` for [`restore`]: [Δx; Δz] in the
/// vector at the end of the factor storage, which a step solve without
/// refinement leaves alone in an f64 solver (an f32 solver takes no
/// correctors), and Δs in the second part of `kkt.e` (the first N entries
/// are [`kkt::embed_step`]'s scratch); returns its (Δτ, Δκ).
fn save<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
) -> [T; 2] {
    let Workspace { step, kkt, factor, .. } = ws;
    let kept = kkt::split_factor::<T, D>(factor).1;
    widen_into(kept, &step.xz);
    copy(halves_mut(&mut kkt.e, N).1, &step.s);
    [step.tau, step.kappa]
}

/// The direction [`save`] kept, with its (Δτ, Δκ) `tk`.
fn restore<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    ws: &mut Workspace<T, N, M, D, F, S>,
    tk: [T; 2],
) {
    let Workspace { step, kkt, factor, .. } = ws;
    let kept = kkt::split_factor::<T, D>(factor).1;
    narrow_into(&mut step.xz, kept);
    copy(&mut step.s, halves(&kkt.e, N).1);
    [step.tau, step.kappa] = tk;
}
