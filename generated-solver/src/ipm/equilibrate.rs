//! Ruiz equilibration of the data in place, as clarabel's
//! `DefaultProblemData::equilibrate`: the solver then works on
//! (c·DPD, c·Dq, EAD, Eb) with D, E diagonal and c the cost scaling.

use super::cones::rectify_equilibration;
use super::linalg::{clip, fill, norm_inf};
use super::workspace::Equilibration;
use super::{Data, Float, Settings, Structure};

/// Scales `data` in place and records the scalings in `eq`.
pub(super) fn equilibrate<T: Float, const N: usize, const M: usize>(
    st: &Structure<T>,
    data: &mut Data<'_, T>,
    eq: &mut Equilibration<T, N, M>,
    settings: &Settings<T>,
) {
    fill(&mut eq.d, T::ONE);
    fill(&mut eq.e, T::ONE);
    fill(&mut eq.dinv, T::ONE);
    fill(&mut eq.einv, T::ONE);
    eq.c = T::ONE;
    if !settings.equilibrate_enable {
        return;
    }
    let Equilibration {
        d,
        dinv: dwork,
        e,
        einv: ework,
        c,
    } = eq;
    let smin = settings.equilibrate_min_scaling;
    let smax = settings.equilibrate_max_scaling;
    let p_pat = || st.p_row.iter().zip(st.p_col).map(|(&r, &c)| (r as usize, c as usize));
    let a_pat = || st.a_row.iter().zip(st.a_col).map(|(&r, &c)| (r as usize, c as usize));
    let upd = |v: &mut [T], i: usize, a: T| {
        if let Some(x) = v.get_mut(i) {
            *x = x.fmax(a);
        }
    };
    let at = |v: &[T], i: usize| v.get(i).copied().unwrap_or(T::ONE);

    for _ in 0..settings.equilibrate_max_iter {
        // ∞-norms of the KKT columns: [P; A] for variables, A's rows for rows
        fill(dwork, T::ZERO);
        fill(ework, T::ZERO);
        for ((r, c), &v) in p_pat().zip(data.p.iter()) {
            upd(dwork, c, v.abs());
            upd(dwork, r, v.abs());
        }
        for ((r, c), &v) in a_pat().zip(data.a.iter()) {
            upd(dwork, c, v.abs());
            upd(ework, r, v.abs());
        }
        for (w, &di) in dwork.iter_mut().zip(d.iter()) {
            let x = if *w == T::ZERO { T::ONE } else { *w };
            *w = clip(x.sqrt().recip(), smin / di, smax / di);
        }
        for (w, &ei) in ework.iter_mut().zip(e.iter()) {
            let x = if *w == T::ZERO { T::ONE } else { *w };
            *w = clip(x.sqrt().recip(), smin / ei, smax / ei);
        }

        // scale the data and accumulate the scalings
        for ((r, c), v) in p_pat().zip(data.p.iter_mut()) {
            *v *= at(dwork, r) * at(dwork, c);
        }
        for ((r, c), v) in a_pat().zip(data.a.iter_mut()) {
            *v *= at(ework, r) * at(dwork, c);
        }
        for (qi, &w) in data.q.iter_mut().zip(dwork.iter()) {
            *qi *= w;
        }
        for (bi, &w) in data.b.iter_mut().zip(ework.iter()) {
            *bi *= w;
        }
        for (di, &w) in d.iter_mut().zip(dwork.iter()) {
            *di *= w;
        }
        for (ei, &w) in e.iter_mut().zip(ework.iter()) {
            *ei *= w;
        }

        // cost scaling from the mean column norm of (triangular) P and ‖q‖∞
        fill(dwork, T::ZERO);
        for ((_, c), &v) in p_pat().zip(data.p.iter()) {
            upd(dwork, c, v.abs());
        }
        let mean = if N == 0 {
            T::ZERO
        } else {
            dwork.iter().fold(T::ZERO, |acc, &x| acc + x) / T::from_f64(N as f64)
        };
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
    }

    // one scaling per second-order cone
    if rectify_equilibration(st.cones, ework, e) {
        for ((r, _), v) in a_pat().zip(data.a.iter_mut()) {
            *v *= at(ework, r);
        }
        for (bi, &w) in data.b.iter_mut().zip(ework.iter()) {
            *bi *= w;
        }
        for (ei, &w) in e.iter_mut().zip(ework.iter()) {
            *ei *= w;
        }
    }
    for (w, &di) in dwork.iter_mut().zip(d.iter()) {
        *w = di.recip();
    }
    for (w, &ei) in ework.iter_mut().zip(e.iter()) {
        *w = ei.recip();
    }
}
