//! Ruiz equilibration of the data in place, as clarabel's
//! `DefaultProblemData::equilibrate`: the solver then works on
//! (c·DPD, c·Dq, EAD, Eb) with D, E diagonal and c the cost scaling.

use super::cones::rectify_equilibration;
use super::kkt::halves_mut;
use super::linalg::{clip, fill, norm_inf};
use super::workspace::Equilibration;
use super::{Data, Float, Settings, Structure};

/// Scales `data` in place and records the scalings in `eq`; `scratch1`
/// and `scratch2` (each at least n + m long) hold the per-pass scalings and
/// column and row norms.
pub(super) fn equilibrate<T: Float, const N: usize, const M: usize>(
    st: &Structure<T>,
    data: &mut Data<'_, T>,
    eq: &mut Equilibration<T, N, M>,
    scratch1: &mut [T],
    scratch2: &mut [T],
    settings: &Settings<T>,
) {
    fill(&mut eq.d, T::ONE);
    fill(&mut eq.e, T::ONE);
    eq.c = T::ONE;
    if !settings.equilibrate_enable {
        return;
    }
    let Equilibration { d, e, c } = eq;
    // (dnorm, enorm): ∞-norms of the KKT columns, [P; A] for variables and
    // A's rows for rows; (dw, ew): the scalings of one pass
    let (dnorm, enorm) = halves_mut(scratch1, N);
    let (dw, ew) = halves_mut(scratch2, N);
    let smin = settings.equilibrate_min_scaling;
    let smax = settings.equilibrate_max_scaling;
    let p_pat = || st.p_row.iter().zip(st.p_col).map(|(&r, &c)| (r as usize, c as usize));
    let upd = |v: &mut [T], i: usize, a: T| {
        if let Some(x) = v.get_mut(i) {
            *x = x.fmax(a);
        }
    };
    let at = |v: &[T], i: usize| v.get(i).copied().unwrap_or(T::ONE);
    let p_norms = |dnorm: &mut [T], p: &[T]| {
        for ((r, c), &v) in p_pat().zip(p.iter()) {
            upd(dnorm, c, v.abs());
            upd(dnorm, r, v.abs());
        }
    };
    // clip(1/√norm, smin/s, smax/s) (a zero norm counts as 1), dividing
    // only when the bound is hit
    let scaling = |w: &mut [T], norm: &[T], sc: &[T]| {
        // two simple loops: the first vectorises, the second rarely clips
        for (w, &x) in w.iter_mut().zip(norm) {
            let x = if x == T::ZERO { T::ONE } else { x };
            *w = x.sqrt().recip();
        }
        for (w, &si) in w.iter_mut().zip(sc) {
            let p = *w * si;
            if p < smin {
                *w = smin / si;
            } else if p > smax {
                *w = smax / si;
            }
        }
    };

    // norms of the unscaled data
    fill(dnorm, T::ZERO);
    fill(enorm, T::ZERO);
    p_norms(dnorm, data.p);
    a_norms(st, data.a, dnorm, enorm, None);

    for _ in 0..settings.equilibrate_max_iter {
        scaling(dw, dnorm, d);
        scaling(ew, enorm, e);

        // scale the data and accumulate the scalings; A's pass also takes
        // its norms for the next pass
        for ((r, c), v) in p_pat().zip(data.p.iter_mut()) {
            *v *= at(dw, r) * at(dw, c);
        }
        fill(dnorm, T::ZERO);
        fill(enorm, T::ZERO);
        a_norms(st, data.a, dnorm, enorm, Some((dw, ew)));
        for (qi, &w) in data.q.iter_mut().zip(dw.iter()) {
            *qi *= w;
        }
        for (bi, &w) in data.b.iter_mut().zip(ew.iter()) {
            *bi *= w;
        }
        for (di, &w) in d.iter_mut().zip(dw.iter()) {
            *di *= w;
        }
        for (ei, &w) in e.iter_mut().zip(ew.iter()) {
            *ei *= w;
        }

        if !data.p.is_empty() {
            // cost scaling from the mean column norm of (triangular) P and
            // ‖q‖∞ (dw is scratch now)
            fill(dw, T::ZERO);
            for ((_, c), &v) in p_pat().zip(data.p.iter()) {
                upd(dw, c, v.abs());
            }
            let mean = dw.iter().fold(T::ZERO, |acc, &x| acc + x) / T::from_f64(N as f64);
            let qinf = norm_inf(data.q);
            if mean != T::ZERO && qinf != T::ZERO {
                let scale_cost = qinf.fmax(mean);
                let ctmp = clip(scale_cost.recip(), smin / *c, smax / *c);
                for v in data.p.iter_mut() {
                    *v *= ctmp;
                }
                for v in data.q.iter_mut() {
                    *v *= ctmp;
                }
                *c *= ctmp;
            }
            p_norms(dnorm, data.p);
        }
    }

    // one scaling per second-order cone
    if rectify_equilibration(st.cones, ew, e) {
        match st.a_products {
            Some(k) => (k.scale_rows)(data.a, ew),
            None => {
                for (&r, v) in st.a_row.iter().zip(data.a.iter_mut()) {
                    *v *= at(ew, r as usize);
                }
            }
        }
        for (bi, &w) in data.b.iter_mut().zip(ew.iter()) {
            *bi *= w;
        }
        for (ei, &w) in e.iter_mut().zip(ew.iter()) {
            *ei *= w;
        }
    }
}

/// Folds the ∞-norms of A's columns into `dnorm` and of its rows into
/// `enorm`, after scaling A by (ew, dw) if given. Every entry goes straight
/// into its row's and column's maxima, with no branch on the storage order
/// (a maximum does not depend on the order in which it is taken); by the
/// spec's generated kernel when it has one.
fn a_norms<T: Float>(st: &Structure<T>, a: &mut [T], dnorm: &mut [T], enorm: &mut [T], scale: Option<(&[T], &[T])>) {
    if let Some(k) = st.a_products {
        let [norms, scaled] = k.scale_norms;
        match scale {
            Some((dw, ew)) => scaled(a, dw, ew, dnorm, enorm),
            None => norms(a, &[], &[], dnorm, enorm),
        }
        return;
    }
    let upd = |v: &mut [T], i: usize, a: T| {
        if let Some(x) = v.get_mut(i) {
            *x = x.fmax(a);
        }
    };
    let entries = st.a_row.iter().zip(st.a_col).zip(a.iter_mut());
    if let Some((dw, ew)) = scale {
        let at = |v: &[T], i: usize| v.get(i).copied().unwrap_or(T::ONE);
        for ((&r, &c), v) in entries {
            let (r, c) = (r as usize, c as usize);
            *v *= at(ew, r) * at(dw, c);
            let x = v.abs();
            upd(enorm, r, x);
            upd(dnorm, c, x);
        }
    } else {
        for ((&r, &c), v) in entries {
            let x = v.abs();
            upd(enorm, r as usize, x);
            upd(dnorm, c as usize, x);
        }
    }
}
