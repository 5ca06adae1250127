//! The quasi-definite KKT system [P + δI, Aᵀ; A, −(WᵀW + δI)]: assembly into
//! the generated factor's storage, static and dynamic regularisation,
//! solves with iterative refinement against the unregularised matrix, and
//! the reduced Newton solve of the homogeneous embedding (clarabel's
//! `DirectLDLKKTSolver` and `DefaultKKTSystem`).
//!
//! Vectors of the solves are in KKT order (variables, then rows), the
//! generated triangular solves included: they fold the pivot order into
//! their indices, so no vector is permuted. Right-hand sides are not
//! stored: [`Rhs`] forms them from the data and the residuals whenever the
//! refinement needs them.

use super::cones::{ScaleAt, hs_map, scale_and_write_blocks};
use super::linalg::{all_finite, copy, dot, fill, norm_inf, widen_into};
use super::problem::Problem;
use super::workspace::{KktWork, Scaling, Step, Workspace};
use super::{Float, Pivot, Settings};
use core::any::Any;

/// Right-hand side of one KKT solve, [bₓ; b_z].
#[derive(Clone, Copy)]
pub(super) enum Rhs<'a, T> {
    /// [−q; b]: the embedding's constant system (and the QP start).
    QB,
    /// [0; b]: the LP start's x and −s.
    ZeroB,
    /// [−q; 0]: the LP start's z.
    QZero,
    /// [c·rx; wc − c·rz], a Newton step with conic offset `wc`.
    Step {
        c: T,
        rx: &'a [T],
        rz: &'a [T],
        wc: &'a [T],
    },
}

impl<T: Float> Rhs<'_, T> {
    /// Writes the right-hand side into (bx, bz).
    #[inline]
    fn fill(&self, prob: &Problem<'_, T>, bx: &mut [T], bz: &mut [T]) {
        let neg_q = |bx: &mut [T]| {
            for (o, &q) in bx.iter_mut().zip(prob.q) {
                *o = -q;
            }
        };
        // b by `linalg::copy`: a plain loop here became a `memcpy` call,
        // on the Cortex-M7 five instructions per 32-bit word
        match *self {
            Self::QB => {
                neg_q(bx);
                copy(bz, prob.b);
            }
            Self::ZeroB => {
                fill(bx, T::ZERO);
                copy(bz, prob.b);
            }
            Self::QZero => {
                neg_q(bx);
                fill(bz, T::ZERO);
            }
            Self::Step { c, rx, rz, wc } => {
                for (o, &r) in bx.iter_mut().zip(rx) {
                    *o = c * r;
                }
                for ((o, &w), &r) in bz.iter_mut().zip(wc).zip(rz) {
                    *o = w - c * r;
                }
            }
        }
    }
}

/// Writes the regularised KKT matrix into `factor`, setting the scaling
/// (at the identity or at ws.s, ws.z) on the way; false if some
/// second-order (s, z) or scaling point is not interior.
pub(super) fn assemble<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    identity: bool,
    settings: &Settings<T>,
) -> bool {
    let Workspace {
        s, z, factor, scaling, ..
    } = ws;
    let factor = split_factor::<T, D>(factor).0;
    let k = &prob.st.kkt;
    let n = prob.st.n;
    let (xdiag, zdiag) = halves(k.diag, n);

    fill(factor, <T::Wide as Float>::ZERO);
    let at = if identity {
        ScaleAt::Identity
    } else {
        ScaleAt::Point(s, z)
    };
    let Some(mut maxdiag) = scale_and_write_blocks(&prob.st.cone_groups, at, scaling, factor, zdiag, k.soc_pos) else {
        return false;
    };
    // P, and the ∞-norm of the unregularised diagonal (NaN-propagating, as
    // clarabel)
    for ((&pos, &r), (&c, &v)) in k.p_pos.iter().zip(prob.p.row).zip(prob.p.col.iter().zip(prob.p.val)) {
        if r == c {
            maxdiag = maxdiag.max_nan(v.abs());
        }
        if let Some(f) = factor.get_mut(pos as usize) {
            *f += v.widen();
        }
    }
    let delta =
        (settings.static_regularization_constant + settings.static_regularization_proportional * maxdiag).widen();
    if let Some(regularize) = k.regularize {
        regularize(factor, delta);
    } else {
        for &p in xdiag {
            if let Some(f) = factor.get_mut(p as usize) {
                *f += delta;
            }
        }
        for &p in zdiag {
            if let Some(f) = factor.get_mut(p as usize) {
                *f -= delta;
            }
        }
    }
    // A's positions hold nothing else: its values are stored, not added
    // (the same values but for the sign of a zero)
    match prob.st.a_products {
        Some(kernels) => (kernels.scatter)(prob.a.val, factor),
        None => {
            for (&pos, &v) in k.a_pos.iter().zip(prob.a.val) {
                if let Some(f) = factor.get_mut(pos as usize) {
                    *f = v.widen();
                }
            }
        }
    }
    true
}

/// Factorises the assembled storage; false if a pivot came out infinite or
/// NaN (the generated factorisation checks them as it goes and says so by
/// returning `u32::MAX`).
pub(super) fn factorise<T: Float>(prob: &Problem<'_, T>, factor: &mut [T::Wide], settings: &Settings<T>) -> bool {
    let k = &prob.st.kkt;
    let pivot = Pivot {
        eps: settings.dynamic_regularization_eps.widen(),
        delta: settings.dynamic_regularization_delta.widen(),
    };
    (k.factor)(factor, &pivot) != u32::MAX
}

/// Whether `T` is its own factor scalar (f64), so that the factorisation's
/// solves run in place on the solver's vectors (and leave the vector at
/// the end of the factor storage alone).
#[cfg(feature = "centrality-correctors")]
#[inline(always)]
pub(super) fn solves_in_place<T: Float>() -> bool {
    core::any::TypeId::of::<T>() == core::any::TypeId::of::<T::Wide>()
}

/// The factor storage of a workspace of KKT dimension `D` split into the
/// factor proper and the KKT vector in the factor's precision after it (its
/// last `D` values): a refinement round's correction, and where an f32
/// solver's solves run.
#[inline(always)]
pub(super) fn split_factor<T: Float, const D: usize>(storage: &mut [T::Wide]) -> (&mut [T::Wide], &mut [T::Wide]) {
    let len = factor_len::<D>(storage.len());
    storage.split_at_mut_checked(len).unwrap_or_default()
}

/// Length of the factor proper in `storage` values of factor storage (see
/// [`split_factor`]).
#[inline(always)]
pub(super) fn factor_len<const D: usize>(storage: usize) -> usize {
    storage.saturating_sub(D)
}

/// v ← K⁻¹ v with the factorisation's `solve`: in place when `T` is the
/// factor's scalar, else through `wide` (at least `D` long; shorter, and v
/// becomes NaN, which every caller's finiteness check catches).
#[inline(always)]
fn solve_in<T: Float, const D: usize>(
    solve: super::Solve<T::Wide>,
    factor: &[T::Wide],
    v: &mut [T; D],
    wide: &mut [T::Wide],
) {
    if let Some(w) = (&mut *v as &mut dyn Any).downcast_mut::<[T::Wide; D]>() {
        solve(factor, w);
        return;
    }
    let Some(w) = wide.get_mut(..D) else {
        fill(v, T::NAN);
        return;
    };
    // the loops over the array, not `widen_into` and `narrow_into` on
    // slices: through those, an f32 solve on the emulated M7 took 0.16 %
    // more instructions (`cargo xtask pil landing_f32_n150`: median 79.217
    // against 79.092 ms, the same bits)
    for (wi, &vi) in w.iter_mut().zip(v.iter()) {
        *wi = vi.widen();
    }
    solve(factor, w);
    for (vi, &wi) in v.iter_mut().zip(w.iter()) {
        *vi = T::narrow(wi);
    }
}

/// [`solve_in`] on `a` and `b`: in one pass over the factor by `solve2`
/// when `T` is the factor's scalar, else one after the other through `wide`
/// (the same results: `solve2` does each right-hand side's arithmetic as
/// `solve` does).
#[inline(always)]
fn solve2_in<T: Float, const D: usize>(
    solve2: super::Solve2<T::Wide>,
    solve: super::Solve<T::Wide>,
    factor: &[T::Wide],
    a: &mut [T; D],
    b: &mut [T; D],
    wide: &mut [T::Wide],
) {
    if let (Some(x), Some(y)) = (
        (&mut *a as &mut dyn Any).downcast_mut::<[T::Wide; D]>(),
        (&mut *b as &mut dyn Any).downcast_mut::<[T::Wide; D]>(),
    ) {
        solve2(factor, x, y);
        return;
    }
    solve_in(solve, factor, a, wide);
    solve_in(solve, factor, b, wide);
}

/// e ← b − K ξ with K the unregularised KKT matrix [P, Aᵀ; A, −WᵀW] and b
/// from `rhs` (`None`: `e` holds b already); returns ‖e‖∞ (NaN if e has a
/// NaN). WᵀW is rounded as it is assembled if `ASSEMBLED` (for refinement),
/// else by its rank-one form (for the check of an unrefined solve).
fn residual<T: Float, const M: usize, const S: usize, const D: usize, const ASSEMBLED: bool>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M, S>,
    rhs: Option<&Rhs<'_, T>>,
    e: &mut [T; D],
    xi: &[T; D],
) -> T {
    let n = prob.st.n;
    let (Some((ex, ez)), Some((xx, xz))) = (e.split_at_mut_checked(n), xi.split_at_checked(n)) else {
        return T::NAN;
    };
    if let Some(rhs) = rhs {
        rhs.fill(prob, ex, ez);
    }
    if !prob.p.is_empty() {
        prob.p.symv::<true>(ex, xx);
    }
    hs_map::<T, M, S, ASSEMBLED>(&prob.st.cone_groups, sc, ez, xz, |e, h| e + h);
    prob.a_both::<true>(ex, xz, ez, xx);
    norm_inf(e)
}

/// How a solve uses iterative refinement.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Refine<T> {
    /// Accept the unrefined solution if its residual is within abstol +
    /// this·‖b‖∞, else refine as `Full`.
    Check(T),
    /// Refine to the settings' tolerance.
    Full,
    /// Accept the unrefined solution unchecked: the factorisation's first
    /// solve passed its check (see [`update`]).
    Skip,
}

/// xz ← K⁻¹ b, b from `rhs`, with iterative refinement as `mode` says
/// (clarabel's `DirectLDLKKTSolver::solve`, refining in place). Returns
/// (finite, refined): false if the result is not finite, and whether
/// refinement ran. `e` (the residual) and `wide` (the correction,
/// [`split_factor`]) are the refinement's vectors. The generated solve
/// works in place in KKT order, so an f64 solver's unrefined solve needs
/// neither; an f32 solver's solves run in `wide`.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve<T: Float, const M: usize, const S: usize, const D: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M, S>,
    (factor, wide): (&[T::Wide], &mut [T::Wide]),
    e: &mut [T; D],
    rhs: Rhs<'_, T>,
    xz: &mut [T; D],
    mode: Refine<T>,
    settings: &Settings<T>,
) -> (bool, bool) {
    let n = prob.st.n;
    let k = &prob.st.kkt;
    if !settings.iterative_refinement_enable || mode == Refine::Skip {
        let (bx, bz) = halves_mut(xz, n);
        rhs.fill(prob, bx, bz);
        solve_in(k.solve, factor, xz, wide);
        return (all_finite(xz), false);
    }
    {
        let (bx, bz) = halves_mut(e, n);
        rhs.fill(prob, bx, bz);
    }
    copy(xz, e);
    solve_in(k.solve, factor, xz, wide);
    settle(prob, sc, (factor, wide), e, &rhs, None, xz, mode, settings)
}

/// The refinement of [`solve`] after its unrefined solve: `xz` holds the
/// factorisation's solution of K xz = b and `e` holds b (from `rhs`);
/// `normb` is ‖b‖∞ if the caller knows it (else it is taken from `e`).
/// Returns (finite, refined).
#[allow(clippy::too_many_arguments)]
fn settle<T: Float, const M: usize, const S: usize, const D: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M, S>,
    factor: (&[T::Wide], &mut [T::Wide]),
    e: &mut [T; D],
    rhs: &Rhs<'_, T>,
    normb: Option<T>,
    xz: &mut [T; D],
    mode: Refine<T>,
    settings: &Settings<T>,
) -> (bool, bool) {
    if !settings.iterative_refinement_enable || mode == Refine::Skip {
        return (all_finite(xz), false);
    }
    let normb = normb.unwrap_or_else(|| norm_inf(e));
    let mut b_in_e = true;
    if let Refine::Check(rel) = mode {
        // the check needs the residual's size only: the cheaper product
        let norme = residual::<T, M, S, D, false>(prob, sc, None, e, xz);
        if !norme.is_finite() {
            return (false, false);
        }
        if norme <= settings.iterative_refinement_abstol + rel * normb {
            return (true, false);
        }
        b_in_e = false;
    }
    let again = if b_in_e { None } else { Some(rhs) };
    let norme = residual::<T, M, S, D, true>(prob, sc, again, e, xz);
    if !norme.is_finite() {
        return (false, false);
    }
    (refine(prob, sc, factor, e, rhs, xz, norme, normb, settings), true)
}

/// Refines xz towards K⁻¹ b from its residual `norme` (in `e`) to
/// abstol + reltol·`normb`; false if the result is not finite. Each round
/// solves for the correction in `wide` (at least `D` long, in the factor's
/// precision) and takes the new residual into `e`, so the correction is
/// still there to be taken back. (An f64 solver could solve in place and
/// swap the two vectors' roles each round, without the copy into `wide`:
/// measured, that saved 0.2 % of the median M7 solve, 62.348 against
/// 62.449 ms over `cargo xtask pil landing_n150`, for a second copy of this
/// loop.)
#[allow(clippy::too_many_arguments)]
fn refine<T: Float, const M: usize, const S: usize, const D: usize>(
    prob: &Problem<'_, T>,
    sc: &Scaling<T, M, S>,
    (factor, wide): (&[T::Wide], &mut [T::Wide]),
    e: &mut [T; D],
    rhs: &Rhs<'_, T>,
    xz: &mut [T; D],
    norme: T,
    normb: T,
    settings: &Settings<T>,
) -> bool {
    let Some(c) = wide.get_mut(..D) else {
        return false;
    };
    let k = &prob.st.kkt;
    let tol = settings.iterative_refinement_abstol + settings.iterative_refinement_reltol * normb;
    let stopratio = settings.iterative_refinement_stop_ratio;
    let mut norme = norme;
    for _ in 0..settings.iterative_refinement_max_iter {
        if norme <= tol {
            break;
        }
        let lastnorme = norme;
        // c becomes the correction
        widen_into(c, e);
        (k.solve)(factor, c);
        add_narrowed::<T, false>(xz, c);
        norme = residual::<T, M, S, D, true>(prob, sc, Some(rhs), e, xz);
        if !norme.is_finite() {
            return false;
        }
        let ratio = lastnorme / norme;
        if ratio < stopratio {
            // too little progress: keep the better of the last two
            if ratio <= T::ONE {
                add_narrowed::<T, true>(xz, c);
            }
            break;
        }
    }
    true
}

/// v ← v + y, or v ← v − y if `SUB`, y in the factor's precision (rounded
/// to v's).
#[inline]
fn add_narrowed<T: Float, const SUB: bool>(v: &mut [T], y: &[T::Wide]) {
    for (vi, &yi) in v.iter_mut().zip(y) {
        let yi = T::narrow(yi);
        *vi = if SUB { *vi - yi } else { *vi + yi };
    }
}

/// The relative residual below which an unrefined solve is accepted
/// ([`Refine::Check`]): the unrefined solution is the exact solution of
/// the regularised matrix K + δ·diag(I, −I) (and of the pivot guard's
/// changes), which stands in for K while the residual it leaves against K
/// is [`TRIGGER_PER_TOL_FEAS`]·`tol_feas` of the right-hand side or less.
#[inline]
fn trigger<T: Float>(settings: &Settings<T>) -> T {
    T::from_f64(TRIGGER_PER_TOL_FEAS) * settings.tol_feas
}

/// See [`trigger`].
const TRIGGER_PER_TOL_FEAS: f64 = 100.0;

/// Factorises the assembled matrix and solves K[x₂; z₂] = [−q; b] and the
/// affine Newton system (right-hand side [rx; Δs − rz], the conic offset
/// already in `ws.step.s`) for [Δx₁; Δz₁] in `ws.step.xz`, in one pass over
/// the factor when the spec has a two-right-hand-side solve. The first
/// solve judges the factorisation ([`Refine::Check`]): when it needs
/// refinement, the iteration's step solves are refined too
/// ([`Refine::Full`]), so that one Newton system never mixes solutions of
/// K and of its regularised factorisation; when it does not, they take the
/// factorisation's solution unchecked ([`Refine::Skip`]). Clarabel checks
/// every solve; the check's residual was a quarter of the instructions of
/// an emulated Cortex-M7 solve (`cargo xtask pil`), and dropping it for the
/// step solves changed no status and no iteration count on `cargo xtask
/// verify`'s 200 draws of landing_n150 (all of them the same to the bit),
/// landing_limits_n150, landing3d_n100, tiny_n3 and 20 of landing_n1000,
/// and one of launch_n150's (2 iterations fewer).
///
/// The two-right-hand-side solve does each right-hand side's arithmetic
/// exactly as the single solve does, so the iterates are the same to the
/// bit either way; it only shares the loads of the factor (and its loop)
/// between the two.
pub(super) fn update<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    settings: &Settings<T>,
) -> bool {
    let Workspace {
        factor,
        scaling,
        kkt,
        step,
        res,
        ..
    } = ws;
    let (factor, wide) = split_factor::<T, D>(factor);
    if !factorise(prob, factor, settings) {
        return false;
    }
    let factor = &*factor;
    let KktWork {
        xz2,
        e,
        refine_steps,
        dots2,
        norm_qb,
        ..
    } = kkt;
    let Step { xz, s: offset, .. } = step;
    let affine = Rhs::Step {
        c: T::ONE,
        rx: &res.rx,
        rz: &res.rz,
        wc: offset,
    };
    let check = Refine::Check(trigger(settings));
    let n = prob.st.n;
    let ok = if let Some(solve2) = prob.st.kkt.solve2 {
        {
            let (bx, bz) = halves_mut(e, n);
            Rhs::QB.fill(prob, bx, bz);
        }
        copy(xz2, e);
        {
            let (bx, bz) = halves_mut(xz, n);
            affine.fill(prob, bx, bz);
        }
        solve2_in(solve2, prob.st.kkt.solve, factor, xz2, xz, wide);
        let (ok, refined) = settle(
            prob,
            scaling,
            (factor, &mut *wide),
            e,
            &Rhs::QB,
            Some(*norm_qb),
            xz2,
            check,
            settings,
        );
        *refine_steps = refined;
        ok && if refined {
            // as `solve` in `Refine::Full`: e holds the right-hand side
            {
                let (bx, bz) = halves_mut(e, n);
                affine.fill(prob, bx, bz);
            }
            settle(
                prob,
                scaling,
                (factor, wide),
                e,
                &affine,
                None,
                xz,
                Refine::Full,
                settings,
            )
            .0
        } else {
            all_finite(xz)
        }
    } else {
        let (ok, refined) = solve(prob, scaling, (factor, &mut *wide), e, Rhs::QB, xz2, check, settings);
        *refine_steps = refined;
        let mode = if refined { Refine::Full } else { Refine::Skip };
        ok && solve(prob, scaling, (factor, wide), e, affine, xz, mode, settings).0
    };
    *dots2 = x2_dots(prob, xz2);
    ok
}

/// (qᵀx₂, bᵀz₂, x₂ᵀPx₂) of `xz2` = [x₂; z₂].
fn x2_dots<T: Float>(prob: &Problem<'_, T>, xz2: &[T]) -> [T; 3] {
    let (x2, z2) = halves(xz2, prob.st.n);
    let xpx = if prob.p.is_empty() {
        T::ZERO
    } else {
        prob.p.quad_form(x2, x2)
    };
    [dot(prob.q, x2), dot(prob.b, z2), xpx]
}

/// Initial (x, s, z) from a factorisation at identity scaling
/// (clarabel `solve_initial_point`); the caller shifts (s, z) into K.
pub(super) fn solve_initial_point<
    T: Float,
    const N: usize,
    const M: usize,
    const D: usize,
    const F: usize,
    const S: usize,
>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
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
    // xz2 is scratch here: the first iteration recomputes it
    let KktWork { xz2, e, .. } = kkt;
    let (factor, wide) = split_factor::<T, D>(factor);
    let factor = &*factor;
    let check = Refine::Check(trigger(settings));
    if prob.p.is_empty() {
        // LP: [0; b] gives (x, −s), [−q; 0] gives z
        let (ok, _) = solve(prob, scaling, (factor, &mut *wide), e, Rhs::ZeroB, xz2, check, settings);
        if ok {
            let (px, pz) = halves(xz2, N);
            copy(x, px);
            copy(s, pz);
        }
        for v in s.iter_mut() {
            *v = -*v;
        }
        if !ok {
            return false;
        }
        let (ok, _) = solve(prob, scaling, (factor, &mut *wide), e, Rhs::QZero, xz2, check, settings);
        if ok {
            copy(z, halves(xz2, N).1);
        }
        ok
    } else {
        // QP: [−q; b] gives (x, z), s = −z
        let (ok, _) = solve(prob, scaling, (factor, wide), e, Rhs::QB, xz2, check, settings);
        if ok {
            let (px, pz) = halves(xz2, N);
            copy(x, px);
            copy(z, pz);
        }
        for (si, &zi) in s.iter_mut().zip(z.iter()) {
            *si = -zi;
        }
        ok
    }
}

/// (v[..n], v[n..]), or `v` and nothing if it is shorter than `n`.
#[inline]
pub(super) fn halves<T>(v: &[T], n: usize) -> (&[T], &[T]) {
    v.split_at_checked(n).unwrap_or((v, &[]))
}

/// Mutable [`halves`].
#[inline]
pub(super) fn halves_mut<T>(v: &mut [T], n: usize) -> (&mut [T], &mut [T]) {
    v.split_at_mut_checked(n).unwrap_or_default()
}

/// Solves the Newton system of the embedding for (Δx, Δz, Δτ, Δκ) in
/// `ws.step`, the conic offset of the right-hand side already in
/// `ws.step.s` (clarabel `DefaultKKTSystem::solve`): the right-hand side is
/// [c·rx; offset − c·rz] with τ and κ parts `rhs_tau`, `rhs_kappa`. Δs is
/// left to the step length ([`finish_step`](super::cones::finish_step)).
pub(super) fn solve_step<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    c: T,
    rhs_tau: T,
    rhs_kappa: T,
    settings: &Settings<T>,
) -> bool {
    let Workspace {
        factor,
        step,
        res,
        scaling,
        kkt,
        ..
    } = ws;
    let KktWork { e, refine_steps, .. } = kkt;
    let mode = if *refine_steps { Refine::Full } else { Refine::Skip };
    let Step { xz, s: ds, .. } = step;
    let rhs = Rhs::Step {
        c,
        rx: &res.rx,
        rz: &res.rz,
        wc: ds,
    };
    let (factor, wide) = split_factor::<T, D>(factor);
    let (ok, _) = solve(prob, scaling, (&*factor, wide), e, rhs, xz, mode, settings);
    ok && embed_step(prob, ws, rhs_tau, rhs_kappa, true)
}

/// Completes the direction in `ws.step` from the solution [Δx₁; Δz₁] of
/// its Newton system in `ws.step.xz`: Δτ from the embedding's τ row with
/// τ and κ parts `rhs_tau`, `rhs_kappa`, then (Δx, Δz) = (Δx₁, Δz₁) +
/// Δτ (x₂, z₂) and Δκ; without `with_x`, Δx is left as Δx₁ (the affine
/// step, whose Δx nothing reads; a flag, not a const parameter, so the
/// function is not instantiated twice: a second instance changed the
/// inlining around it and cost 25 KB of Cortex-M7 code). Always true
/// (the caller's `&&` chain reads it).
pub(super) fn embed_step<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    prob: &Problem<'_, T>,
    ws: &mut Workspace<T, N, M, D, F, S>,
    rhs_tau: T,
    rhs_kappa: T,
    with_x: bool,
) -> bool {
    let Workspace {
        x,
        tau,
        kappa,
        step,
        kkt,
        ..
    } = ws;
    let KktWork { xz2, e, dots2, .. } = kkt;
    let Step {
        xz,
        tau: dtau_out,
        kappa: dkappa_out,
        ..
    } = step;
    let (tau, kappa) = (*tau, *kappa);
    let [qx2, bz2, x2px2] = *dots2;
    let n = N;
    let (x1, z1) = halves(xz, n);
    let x2 = halves(xz2, n).0;

    // Δτ
    let two = T::from_f64(2.0);
    let mut tau_num = rhs_tau - rhs_kappa / tau + dot(prob.q, x1) + dot(prob.b, z1);
    let mut tau_den = kappa / tau - qx2 - bz2;
    if !prob.p.is_empty() {
        // e is scratch after the solve (the correctors keep their direction elsewhere)
        let w = e.get_mut(..n).unwrap_or(&mut []);
        let tinv = tau.recip();
        for (wi, &v) in w.iter_mut().zip(x.iter()) {
            *wi = tinv * v;
        }
        tau_num += two * prob.p.quad_form(w, x1);
        for (wi, &v) in w.iter_mut().zip(x2) {
            *wi = -v + *wi;
        }
        tau_den += prob.p.quad_form(w, w) - x2px2;
    }
    let dtau = tau_num / tau_den;
    *dtau_out = dtau;

    // (Δx, Δz) = (x₁, z₁) + Δτ (x₂, z₂)
    let from = if with_x { 0 } else { n };
    let (d, b) = (xz.get_mut(from..).unwrap_or(&mut []), xz2.get(from..).unwrap_or(&[]));
    for (d, &b) in d.iter_mut().zip(b) {
        *d += dtau * b;
    }

    // Δs = −(WᵀWΔz + offset) is left to `cones::finish_step`

    // Δκ
    *dkappa_out = -(rhs_kappa + kappa * dtau) / tau;
    true
}
