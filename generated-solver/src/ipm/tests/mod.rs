//! Tests of the runtime on small problems with known solutions, through the
//! dense test layout of [`layout`].

extern crate std;

mod layout;

use std::boxed::Box;
use std::vec;
use std::vec::Vec;

use layout::{Prob, structure, triplets, upper};

use super::{ConeKind, Data, Float, Info, Settings, Status, Workspace, solve};

use ConeKind::{Nonneg, Soc, Zero};

/// Solution of one run, in f64.
struct Out {
    info: Info<f64>,
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
}

/// Solves `prob` with workspace sizes `N`, `M`, `D`, `F` and pivot order
/// reversed if `REV`.
fn run_t<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const REV: bool>(
    prob: &Prob,
    settings: &Settings<T>,
) -> Out {
    let st = structure::<T, N, REV>(prob);
    let mut p: Vec<T> = prob.p.iter().map(|e| T::from_f64(e.2)).collect();
    let mut q: Vec<T> = prob.q.iter().map(|&v| T::from_f64(v)).collect();
    let mut a: Vec<T> = prob.a.iter().map(|e| T::from_f64(e.2)).collect();
    let mut b: Vec<T> = prob.b.iter().map(|&v| T::from_f64(v)).collect();
    // at most one second-order cone per row
    let mut ws = Box::new(Workspace::<T, N, M, D, F, M>::new());
    let info = solve(
        &st,
        Data {
            p: &mut p,
            q: &mut q,
            a: &mut a,
            b: &mut b,
        },
        &mut ws,
        settings,
    );
    let info = Info {
        status: info.status,
        iterations: info.iterations,
        cost_primal: info.cost_primal.to_f64(),
        cost_dual: info.cost_dual.to_f64(),
        res_primal: info.res_primal.to_f64(),
        res_dual: info.res_dual.to_f64(),
        res_primal_inf: info.res_primal_inf.to_f64(),
        res_dual_inf: info.res_dual_inf.to_f64(),
        gap_abs: info.gap_abs.to_f64(),
        gap_rel: info.gap_rel.to_f64(),
        ktratio: info.ktratio.to_f64(),
        step_length: info.step_length.to_f64(),
        mu: info.mu.to_f64(),
    };
    let f = |v: &[T]| v.iter().map(|x| x.to_f64()).collect();
    Out {
        info,
        x: f(&ws.x),
        s: f(&ws.s),
        z: f(&ws.z),
    }
}

/// `run_t` in f64 with sizes from the literals `n`, `m`.
macro_rules! run {
    ($prob:expr, $n:literal, $m:literal) => {
        run!($prob, $n, $m, false, &Settings::<f64>::default())
    };
    ($prob:expr, $n:literal, $m:literal, $rev:literal, $settings:expr) => {
        run_t::<f64, $n, $m, { $n + $m }, { ($n + $m) * ($n + $m + 3) / 2 }, $rev>(&$prob, $settings)
    };
}

fn objective(prob: &Prob, x: &[f64]) -> f64 {
    let mut o: f64 = prob.q.iter().zip(x).map(|(q, x)| q * x).sum();
    for &(r, c, v) in &prob.p {
        let (r, c) = (r as usize, c as usize);
        o += if r == c { 0.5 * v * x[r] * x[c] } else { v * x[r] * x[c] };
    }
    o
}

/// ‖Ax + s − b‖∞.
fn primal_residual(prob: &Prob, x: &[f64], s: &[f64]) -> f64 {
    let mut r: Vec<f64> = s.iter().zip(&prob.b).map(|(s, b)| s - b).collect();
    for &(i, j, v) in &prob.a {
        r[i as usize] += v * x[j as usize];
    }
    r.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// ‖Px + q + Aᵀz‖∞.
fn dual_residual(prob: &Prob, x: &[f64], z: &[f64]) -> f64 {
    let mut r = prob.q.clone();
    for &(i, j, v) in &prob.p {
        let (i, j) = (i as usize, j as usize);
        r[i] += v * x[j];
        if i != j {
            r[j] += v * x[i];
        }
    }
    for &(i, j, v) in &prob.a {
        r[j as usize] += v * z[i as usize];
    }
    r.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Smallest cone margin of `v` (−∞ if a zero-cone entry of a primal
/// vector is nonzero beyond `tol`).
fn in_cone(prob: &Prob, v: &[f64], primal: bool, tol: f64) -> bool {
    let mut off = 0;
    for &(kind, dim) in &prob.cones {
        let c = &v[off..off + dim as usize];
        let ok = match kind {
            Zero => !primal || c.iter().all(|x| x.abs() <= tol),
            Nonneg => c.iter().all(|&x| x >= -tol),
            Soc => c[0] >= c[1..].iter().map(|x| x * x).sum::<f64>().sqrt() - tol,
        };
        if !ok {
            return false;
        }
        off += dim as usize;
    }
    true
}

/// Checks optimality of `out` for `prob` against `obj`.
fn assert_optimal(prob: &Prob, out: &Out, obj: f64, tol: f64) {
    assert_eq!(out.info.status, Status::Solved, "{:?}", out.info);
    let o = objective(prob, &out.x);
    assert!((o - obj).abs() <= tol * (1.0 + obj.abs()), "objective {o} vs {obj}");
    assert!(
        (out.info.cost_primal - obj).abs() <= tol * (1.0 + obj.abs()),
        "{:?}",
        out.info
    );
    assert!(primal_residual(prob, &out.x, &out.s) <= 1e-7, "primal residual");
    assert!(dual_residual(prob, &out.x, &out.z) <= 1e-6, "dual residual");
    assert!(in_cone(prob, &out.s, true, 1e-9) && in_cone(prob, &out.z, false, 1e-9));
}

/// min −x₁ − x₂ s.t. x₁ + 2x₂ ≤ 4, 3x₁ + x₂ ≤ 6, x ≥ 0: x = (8/5, 6/5).
fn lp() -> Prob {
    Prob {
        n: 2,
        m: 4,
        cones: vec![(Nonneg, 4)],
        p: vec![],
        q: vec![-1.0, -1.0],
        a: triplets(4, 2, &[1.0, 2.0, 3.0, 1.0, -1.0, 0.0, 0.0, -1.0]),
        b: vec![4.0, 6.0, 0.0, 0.0],
    }
}

/// min x₁ + 2x₂ + 3x₃ s.t. x₁ + x₂ + x₃ = 1, x ≥ 0: x = e₁.
fn lp_eq() -> Prob {
    Prob {
        n: 3,
        m: 4,
        cones: vec![(Zero, 1), (Nonneg, 3)],
        p: vec![],
        q: vec![1.0, 2.0, 3.0],
        a: triplets(4, 3, &[1.0, 1.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0]),
        b: vec![1.0, 0.0, 0.0, 0.0],
    }
}

/// min x₁² + x₁x₂ + x₂² − 3x₁ − 3x₂ s.t. x₁ + x₂ ≤ 1: x = (½, ½), −9/4.
fn qp() -> Prob {
    Prob {
        n: 2,
        m: 1,
        cones: vec![(Nonneg, 1)],
        p: upper(2, &[2.0, 1.0, 1.0, 2.0]),
        q: vec![-3.0, -3.0],
        a: triplets(1, 2, &[1.0, 1.0]),
        b: vec![1.0],
    }
}

/// min t s.t. ‖(x₁ − 3, x₂ − 4)‖ ≤ t, x₁ + x₂ ≤ 1: t = 3√2 at x = (0, 1).
fn socp(row_scale: f64, col_scale: f64) -> Prob {
    // variables (t, x₁, x₂) = col_scale · (t', x₁', x₂')
    let c = col_scale;
    let a = vec![-c, 0.0, 0.0, 0.0, -c, 0.0, 0.0, 0.0, -c, 0.0, c, c];
    let mut a = triplets(4, 3, &a);
    for e in a.iter_mut() {
        if e.0 == 3 {
            e.2 *= row_scale;
        }
    }
    Prob {
        n: 3,
        m: 4,
        cones: vec![(Soc, 3), (Nonneg, 1)],
        p: vec![],
        q: vec![c, 0.0, 0.0],
        a,
        b: vec![0.0, -3.0, -4.0, row_scale],
    }
}

/// `prob` with rows scaled by `r` and variables by `c` (x = c·x').
fn rescale(prob: &Prob, r: f64, c: f64) -> Prob {
    let mut p = prob.clone();
    for e in p.a.iter_mut() {
        e.2 *= r * c;
    }
    for e in p.p.iter_mut() {
        e.2 *= c * c;
    }
    for v in p.q.iter_mut() {
        *v *= c;
    }
    for v in p.b.iter_mut() {
        *v *= r;
    }
    p
}

#[test]
fn lp_known_optimum() {
    let out = run!(lp(), 2, 4);
    assert_optimal(&lp(), &out, -2.8, 1e-8);
    assert!(
        (out.x[0] - 1.6).abs() < 1e-7 && (out.x[1] - 1.2).abs() < 1e-7,
        "{:?}",
        out.x
    );
}

#[test]
fn lp_with_equality() {
    let out = run!(lp_eq(), 3, 4);
    assert_optimal(&lp_eq(), &out, 1.0, 1e-8);
    assert!((out.x[0] - 1.0).abs() < 1e-7);
}

#[test]
fn qp_known_optimum() {
    let out = run!(qp(), 2, 1);
    assert_optimal(&qp(), &out, -2.25, 1e-8);
    assert!((out.x[0] - 0.5).abs() < 1e-7 && (out.x[1] - 0.5).abs() < 1e-7);
    assert!((out.z[0] - 1.5).abs() < 1e-6, "{:?}", out.z);
}

#[test]
fn socp_known_optimum() {
    let prob = socp(1.0, 1.0);
    let out = run!(prob, 3, 4);
    let t = 3.0 * 2f64.sqrt();
    assert_optimal(&prob, &out, t, 1e-8);
    assert!((out.x[0] - t).abs() < 1e-7 && out.x[1].abs() < 1e-6 && (out.x[2] - 1.0).abs() < 1e-6);
}

#[test]
fn reversed_pivot_order_agrees() {
    let s = Settings::<f64>::default();
    for (a, b) in [
        (run!(lp(), 2, 4), run!(lp(), 2, 4, true, &s)),
        (run!(qp(), 2, 1), run!(qp(), 2, 1, true, &s)),
    ] {
        assert_eq!(a.info.status, b.info.status);
        assert!((a.info.cost_primal - b.info.cost_primal).abs() < 1e-9);
    }
    let prob = socp(1.0, 1.0);
    let b = run!(prob, 3, 4, true, &s);
    assert_optimal(&prob, &b, 3.0 * 2f64.sqrt(), 1e-8);
}

#[test]
fn primal_infeasible_lp() {
    // x ≥ 1 and x ≤ 0
    let prob = Prob {
        n: 1,
        m: 2,
        cones: vec![(Nonneg, 2)],
        p: vec![],
        q: vec![1.0],
        a: triplets(2, 1, &[-1.0, 1.0]),
        b: vec![-1.0, 0.0],
    };
    let out = run!(prob, 1, 2);
    assert_eq!(out.info.status, Status::PrimalInfeasible, "{:?}", out.info);
    // certificate: Aᵀz = 0, bᵀz < 0, z ≥ 0
    let atz = -out.z[0] + out.z[1];
    let btz = -out.z[0];
    assert!(
        atz.abs() < 1e-8 && btz < 0.0 && in_cone(&prob, &out.z, false, 1e-12),
        "{:?}",
        out.z
    );
}

#[test]
fn dual_infeasible_lp() {
    // min −x₁ s.t. x₁ − x₂ ≤ 1, x ≥ 0 (unbounded along (1, 1))
    let prob = Prob {
        n: 2,
        m: 3,
        cones: vec![(Nonneg, 3)],
        p: vec![],
        q: vec![-1.0, 0.0],
        a: triplets(3, 2, &[1.0, -1.0, -1.0, 0.0, 0.0, -1.0]),
        b: vec![1.0, 0.0, 0.0],
    };
    let out = run!(prob, 2, 3);
    assert_eq!(out.info.status, Status::DualInfeasible, "{:?}", out.info);
    // certificate: Ax + s = 0 with s ∈ K, qᵀx < 0
    let qx = -out.x[0];
    let ax = [out.x[0] - out.x[1], -out.x[0], -out.x[1]];
    assert!(qx < 0.0);
    for (a, s) in ax.iter().zip(&out.s) {
        assert!((a + s).abs() < 1e-8 && *s >= -1e-12);
    }
}

#[test]
fn badly_scaled_lp_and_socp() {
    // x is 1e3 times larger here, and the relative tolerances 1e-8 let the
    // objective stray by about tol·‖x‖
    let scaled = rescale(&lp(), 1e4, 1e-3);
    let out = run!(scaled, 2, 4);
    assert_eq!(out.info.status, Status::Solved, "{:?}", out.info);
    assert!((out.info.cost_primal + 2.8).abs() < 1e-5, "{:?}", out.info);
    assert!((out.x[0] * 1e-3 - 1.6).abs() < 1e-5 && (out.x[1] * 1e-3 - 1.2).abs() < 1e-5);

    let qps = rescale(&qp(), 1e4, 1e-3);
    let out = run!(qps, 2, 1);
    assert_eq!(out.info.status, Status::Solved, "{:?}", out.info);
    assert!((out.info.cost_primal + 2.25).abs() < 1e-6, "{:?}", out.info);

    let prob = socp(1e4, 1e-3);
    let out = run!(prob, 3, 4);
    assert_eq!(out.info.status, Status::Solved, "{:?}", out.info);
    assert!(
        (out.info.cost_primal - 3.0 * 2f64.sqrt()).abs() < 1e-6,
        "{:?}",
        out.info
    );
    assert!((out.x[0] * 1e-3 - 3.0 * 2f64.sqrt()).abs() < 1e-6);
}

#[test]
fn non_finite_data_is_a_numerical_error() {
    for bad in [f64::NAN, f64::INFINITY] {
        let mut prob = lp();
        prob.b[1] = bad;
        assert_eq!(run!(prob, 2, 4).info.status, Status::NumericalError);
        let mut prob = qp();
        prob.p[0].2 = bad;
        assert_eq!(run!(prob, 2, 1).info.status, Status::NumericalError);
        let mut prob = socp(1.0, 1.0);
        prob.a[2].2 = bad;
        assert_eq!(run!(prob, 3, 4).info.status, Status::NumericalError);
    }
}

#[test]
fn mismatched_structure_is_a_numerical_error() {
    let s = Settings::<f64>::default();
    // workspace sized for m = 5 while the problem has m = 4
    let out = run_t::<f64, 2, 5, 7, 35, false>(&lp(), &s);
    assert_eq!(out.info.status, Status::NumericalError);
    // factor storage too small for the layout's positions
    let out = run_t::<f64, 2, 4, 6, 26, false>(&lp(), &s);
    assert_eq!(out.info.status, Status::NumericalError);
    // an empty cone (the cone passes take every cone as nonempty)
    let mut prob = lp_eq();
    prob.cones = vec![(Zero, 1), (Soc, 0), (Nonneg, 3)];
    assert_eq!(run!(prob, 3, 4).info.status, Status::NumericalError);
    prob.cones = vec![(Zero, 1), (Nonneg, 3)];
    assert_eq!(run!(prob, 3, 4).info.status, Status::Solved);
    // cone groups that do not list the cones as they are
    let prob = socp(1.0, 1.0);
    let good = structure::<f64, 3, false>(&prob);
    let solve_with = |st: &super::Structure<f64>| {
        let mut q: Vec<f64> = prob.q.clone();
        let mut a: Vec<f64> = prob.a.iter().map(|e| e.2).collect();
        let mut b: Vec<f64> = prob.b.clone();
        let mut ws = Box::new(Workspace::<f64, 3, 4, 7, 35, 4>::new());
        let data = Data {
            p: &mut [],
            q: &mut q,
            a: &mut a,
            b: &mut b,
        };
        solve(st, data, &mut ws, &s).status
    };
    assert_eq!(solve_with(&good), Status::Solved);
    let g = good.cone_groups;
    let soc3 = g.soc[1].first().copied().unwrap_or_default();
    let as_other: &'static [[u32; 3]] = Box::leak(Box::new([[soc3[0], 3, soc3[1]]]));
    for bad in [
        super::ConeGroups { nonneg: &[], ..g },
        super::ConeGroups {
            soc: [g.soc[0], &[], g.soc[2]],
            ..g
        },
        super::ConeGroups {
            soc: [&[], g.soc[1], g.soc[1]],
            ..g
        },
        super::ConeGroups {
            soc_other: as_other,
            soc: [g.soc[0], &[], g.soc[2]],
            ..g
        },
    ] {
        let st = super::Structure {
            cone_groups: bad,
            ..structure::<f64, 3, false>(&prob)
        };
        assert_eq!(solve_with(&st), Status::NumericalError, "{bad:?}");
    }
}

#[test]
fn iteration_counts() {
    let s = Settings::<f64>::default();
    for (out, most) in [
        (run!(lp(), 2, 4), 10),
        (run!(qp(), 2, 1), 10),
        (run!(socp(1.0, 1.0), 3, 4), 12),
    ] {
        assert_eq!(out.info.status, Status::Solved);
        assert!(
            out.info.iterations >= 3 && out.info.iterations <= most,
            "{:?}",
            out.info
        );
    }
    let few = Settings { max_iter: 2, ..s };
    let out = run!(lp(), 2, 4, false, &few);
    assert_eq!(out.info.status, Status::MaxIterations, "{:?}", out.info);
    assert_eq!(out.info.iterations, 2);
    let none = Settings { max_iter: 0, ..s };
    let out = run!(lp(), 2, 4, false, &none);
    assert_eq!(out.info.iterations, 0);
    assert_eq!(out.info.status, Status::MaxIterations);
}

#[test]
#[cfg(feature = "centrality-correctors")]
fn centrality_correctors_keep_the_optimum() {
    // none (clarabel's direction), the default and more: the same optimum,
    // and no more iterations than the direction alone on these problems
    let prob = socp(1.0, 1.0);
    let mut iterations = Vec::new();
    for k in [0, 1, 3] {
        let s = Settings {
            max_centrality_correctors: k,
            ..Settings::<f64>::default()
        };
        assert_optimal(&lp(), &run!(lp(), 2, 4, false, &s), -2.8, 1e-8);
        assert_optimal(&qp(), &run!(qp(), 2, 1, false, &s), -2.25, 1e-8);
        let out = run!(prob, 3, 4, false, &s);
        assert_optimal(&prob, &out, 3.0 * 2f64.sqrt(), 1e-8);
        iterations.push(out.info.iterations);
    }
    assert!(iterations.iter().all(|&i| i <= iterations[0]), "{iterations:?}");
}

#[test]
fn iteration_log_sees_every_iteration() {
    use core::sync::atomic::{AtomicU32, Ordering};
    static CALLS: AtomicU32 = AtomicU32::new(0);
    static LAST: AtomicU32 = AtomicU32::new(u32::MAX);
    fn log(i: &Info<f64>) {
        // iterations are numbered 0 (the start) upwards, one call each
        assert_eq!(i.iterations, CALLS.fetch_add(1, Ordering::Relaxed));
        LAST.store(i.iterations, Ordering::Relaxed);
    }
    let s = Settings {
        on_iteration: Some(log),
        ..Settings::<f64>::default()
    };
    let prob = socp(1.0, 1.0);
    let out = run!(prob, 3, 4, false, &s);
    assert_optimal(&prob, &out, 3.0 * 2f64.sqrt(), 1e-8);
    assert_eq!(LAST.load(Ordering::Relaxed), out.info.iterations);
    assert_eq!(CALLS.load(Ordering::Relaxed), out.info.iterations + 1);
}

#[test]
fn without_equilibration_or_refinement() {
    let s = Settings {
        equilibrate_enable: false,
        iterative_refinement_enable: false,
        ..Settings::<f64>::default()
    };
    assert_optimal(&lp(), &run!(lp(), 2, 4, false, &s), -2.8, 1e-8);
    assert_optimal(&qp(), &run!(qp(), 2, 1, false, &s), -2.25, 1e-8);
    let prob = socp(1.0, 1.0);
    assert_optimal(&prob, &run!(prob, 3, 4, false, &s), 3.0 * 2f64.sqrt(), 1e-8);
}

#[test]
fn deterministic_and_workspace_reusable() {
    let prob = socp(1.0, 1.0);
    let st = structure::<f64, 3, false>(&prob);
    let s = Settings::<f64>::default();
    let mut ws = Box::new(Workspace::<f64, 3, 4, 7, 35, 4>::new());
    let mut bits = Vec::new();
    for _ in 0..3 {
        let mut p: Vec<f64> = vec![];
        let mut q = prob.q.clone();
        let mut a: Vec<f64> = prob.a.iter().map(|e| e.2).collect();
        let mut b = prob.b.clone();
        let info = solve(
            &st,
            Data {
                p: &mut p,
                q: &mut q,
                a: &mut a,
                b: &mut b,
            },
            &mut ws,
            &s,
        );
        assert_eq!(info.status, Status::Solved);
        let v: Vec<u64> = ws.x.iter().chain(&ws.s).chain(&ws.z).map(|x| x.to_bits()).collect();
        bits.push((v, info.iterations));
    }
    assert!(bits.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn const_settings_match_default() {
    const S: Settings<f64> = Settings::<f64>::new();
    let d = Settings::<f64>::default();
    assert_eq!(S.max_iter, d.max_iter);
    assert_eq!(
        S.static_regularization_proportional,
        d.static_regularization_proportional
    );
    assert_eq!(S.reduced_tol_infeas_abs, d.reduced_tol_infeas_abs);
    let f = Settings::<f32>::new();
    // f64's: an f32 solver factorises in f64
    assert_eq!(
        f.static_regularization_proportional,
        (f64::EPSILON * f64::EPSILON) as f32
    );
    const W: Workspace<f64, 2, 4, 6, 21, 4> = Workspace::new();
    assert_eq!(W.x, [0.0; 2]);
}

#[test]
fn f32_smoke() {
    // the f32 defaults
    let s = Settings::<f32>::default();
    // the factor storage ends with one f64 KKT vector (6 and 7 values)
    let out = run_t::<f32, 2, 4, 6, 27, false>(&lp(), &s);
    assert!(out.info.status == Status::Solved, "{:?}", out.info);
    assert!((out.info.cost_primal + 2.8).abs() < 1e-3, "{:?}", out.info);
    let prob = socp(1.0, 1.0);
    let out = run_t::<f32, 3, 4, 7, 35, true>(&prob, &s);
    assert!(out.info.status == Status::Solved, "{:?}", out.info);
    assert!(
        (out.info.cost_primal - 3.0 * 2f64.sqrt()).abs() < 1e-3,
        "{:?}",
        out.info
    );
}

/// A small deterministic generator for random problems.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A random feasible, bounded QP/SOCP with n = 4: box rows, one equality,
/// one 3-row second-order cone and two random inequalities.
fn random_prob(seed: u64, with_p: bool) -> Prob {
    let mut g = Lcg(seed);
    let n = 4;
    // rows: 1 equality, 8 box rows, a 3-dim SOC, 2 inequalities → m = 14
    let m = 14;
    let mut dense = vec![0.0; m * n];
    let mut b = vec![0.0; m];
    let (c0, c1) = (g.next() * 0.5, g.next() * 0.5);
    for v in dense.iter_mut().take(n) {
        *v = g.next();
    }
    // feasible at (c₀, c₁, 0, 0)
    b[0] = dense[0] * c0 + dense[1] * c1;
    for j in 0..n {
        dense[(1 + 2 * j) * n + j] = 1.0;
        dense[(2 + 2 * j) * n + j] = -1.0;
        b[1 + 2 * j] = 2.0;
        b[2 + 2 * j] = 2.0;
    }
    // ‖(x₀ − c₀, x₁ − c₁)‖ ≤ 1.5 + x₂/4
    dense[9 * n + 2] = -0.25;
    b[9] = 1.5;
    dense[10 * n] = -1.0;
    b[10] = -c0;
    dense[11 * n + 1] = -1.0;
    b[11] = -c1;
    for r in 12..14 {
        for j in 0..n {
            dense[r * n + j] = g.next();
        }
        b[r] = 1.0 + g.next().abs();
    }
    let p = if with_p {
        let mut l = vec![0.0; n * n];
        for v in l.iter_mut() {
            *v = g.next();
        }
        let mut pd = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                pd[i * n + j] = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
            }
        }
        upper(n, &pd)
    } else {
        vec![]
    };
    Prob {
        n,
        m,
        cones: vec![(Zero, 1), (Nonneg, 8), (Soc, 3), (Nonneg, 2)],
        p,
        q: (0..n).map(|_| g.next()).collect(),
        a: triplets(m, n, &dense),
        b,
    }
}

#[test]
fn random_problems_satisfy_kkt_conditions() {
    for seed in 1..=40u64 {
        for with_p in [false, true] {
            let prob = random_prob(seed, with_p);
            let out = run!(prob, 4, 14);
            assert_eq!(out.info.status, Status::Solved, "seed {seed}: {:?}", out.info);
            assert!(out.info.iterations <= 20, "seed {seed}: {:?}", out.info);
            assert!(primal_residual(&prob, &out.x, &out.s) <= 1e-7, "seed {seed}");
            assert!(dual_residual(&prob, &out.x, &out.z) <= 1e-6, "seed {seed}");
            assert!(
                in_cone(&prob, &out.s, true, 1e-9) && in_cone(&prob, &out.z, false, 1e-9),
                "seed {seed}"
            );
            let gap: f64 = out.s.iter().zip(&out.z).map(|(s, z)| s * z).sum();
            assert!(gap.abs() <= 1e-6, "seed {seed}: sᵀz = {gap}");
            let rev = run!(prob, 4, 14, true, &Settings::<f64>::default());
            assert_eq!(rev.info.status, Status::Solved);
            assert!((rev.info.cost_primal - out.info.cost_primal).abs() <= 1e-7 * (1.0 + out.info.cost_primal.abs()));
        }
    }
}

/// Which outcome [`family`] builds.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Outcome {
    Optimal,
    Infeasible,
    Unbounded,
}

/// A random n = 6, m = 25 problem with two zero rows, a box, a 5-row and a
/// 3-row second-order cone and three random inequalities, optionally with
/// rows and columns scaled over four decades (per cone for the SOCs).
fn family(seed: u64, with_p: bool, outcome: Outcome, scaled: bool) -> Prob {
    let mut g = Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xabcdef);
    let (n, m) = (6, 25);
    let unb = outcome == Outcome::Unbounded;
    let mut dense = vec![0.0; m * n];
    let mut b = vec![0.0; m];
    let bx = 2.0 + 3.0 * g.next().abs();
    let c: Vec<f64> = (0..4).map(|_| g.next()).collect();
    let xs = [
        c[0],
        c[1],
        c[2],
        c[3],
        0.5 * g.next(),
        if unb { 0.0 } else { 0.5 * g.next() },
    ];
    let feasible_row = |dense: &mut [f64], r: usize, g: &mut Lcg| {
        for j in 0..n {
            dense[r * n + j] = if unb && j == 5 { 0.0 } else { g.next() };
        }
        (0..n).map(|j| dense[r * n + j] * xs[j]).sum::<f64>()
    };
    for (r, br) in b.iter_mut().enumerate().take(2) {
        *br = feasible_row(&mut dense, r, &mut g);
    }
    for j in 0..n {
        if !(unb && j == 5) {
            dense[(2 + 2 * j) * n + j] = 1.0;
            dense[(3 + 2 * j) * n + j] = -1.0;
            b[2 + 2 * j] = bx;
            b[3 + 2 * j] = bx;
        }
    }
    // ‖x₀..₃ − c‖ ≤ t₀ + x₅/10 and ‖(x₄, x₅)‖ ≤ 3 (≤ −1 if infeasible)
    dense[14 * n + 5] = -0.1;
    b[14] = 0.5 + g.next().abs();
    for k in 0..4 {
        dense[(15 + k) * n + k] = -1.0;
        b[15 + k] = -c[k];
    }
    b[19] = if outcome == Outcome::Infeasible { -1.0 } else { 3.0 };
    dense[20 * n + 4] = -1.0;
    if !unb {
        dense[21 * n + 5] = -1.0;
    }
    for (r, br) in b.iter_mut().enumerate().skip(22) {
        *br = feasible_row(&mut dense, r, &mut g) + g.next().abs();
    }
    let mut pd = vec![0.0; n * n];
    if with_p {
        let l: Vec<f64> = (0..2 * n).map(|_| g.next()).collect();
        for i in 0..n {
            for j in 0..n {
                let keep = !(unb && (i == 5 || j == 5));
                pd[i * n + j] = if keep {
                    l[2 * i] * l[2 * j] + l[2 * i + 1] * l[2 * j + 1]
                } else {
                    0.0
                };
            }
        }
    }
    let mut q: Vec<f64> = (0..n).map(|_| g.next()).collect();
    if unb {
        q[5] = -1.0;
    }
    if scaled {
        let cs: Vec<f64> = (0..n).map(|_| 10f64.powf(2.0 * g.next())).collect();
        let mut rs: Vec<f64> = (0..m).map(|_| 10f64.powf(2.0 * g.next())).collect();
        let (s5, s3) = (rs[14], rs[19]);
        rs[14..19].fill(s5);
        rs[19..22].fill(s3);
        for r in 0..m {
            for j in 0..n {
                dense[r * n + j] *= rs[r] * cs[j];
            }
            b[r] *= rs[r];
        }
        for i in 0..n {
            q[i] *= cs[i];
            for j in 0..n {
                pd[i * n + j] *= cs[i] * cs[j];
            }
        }
    }
    Prob {
        n,
        m,
        cones: vec![(Zero, 2), (Nonneg, 12), (Soc, 5), (Soc, 3), (Nonneg, 3)],
        p: if with_p { upper(n, &pd) } else { vec![] },
        q,
        a: triplets(m, n, &dense),
        b,
    }
}

#[test]
fn random_family_statuses_and_certificates() {
    let s = Settings::<f64>::default();
    for outcome in [Outcome::Optimal, Outcome::Infeasible, Outcome::Unbounded] {
        for with_p in [false, true] {
            for scaled in [false, true] {
                for seed in 1..=15u64 {
                    let prob = family(seed, with_p, outcome, scaled);
                    let out = run!(prob, 6, 25, true, &s);
                    let tag = std::format!("{outcome:?} P {with_p} scaled {scaled} seed {seed}: {:?}", out.info);
                    assert!(out.info.iterations <= 30, "{tag}");
                    match outcome {
                        Outcome::Optimal => {
                            assert_eq!(out.info.status, Status::Solved, "{tag}");
                            let scale = prob.b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                            assert!(primal_residual(&prob, &out.x, &out.s) <= 1e-7 * scale, "{tag}");
                            assert!(in_cone(&prob, &out.s, true, 1e-9 * scale), "{tag}");
                            assert!(in_cone(&prob, &out.z, false, 1e-9), "{tag}");
                        }
                        Outcome::Infeasible => {
                            assert_eq!(out.info.status, Status::PrimalInfeasible, "{tag}");
                            let btz: f64 = prob.b.iter().zip(&out.z).map(|(b, z)| b * z).sum();
                            assert!(btz < 0.0 && in_cone(&prob, &out.z, false, 1e-9), "{tag}");
                        }
                        Outcome::Unbounded => {
                            assert_eq!(out.info.status, Status::DualInfeasible, "{tag}");
                            let qx: f64 = prob.q.iter().zip(&out.x).map(|(q, x)| q * x).sum();
                            assert!(qx < 0.0 && in_cone(&prob, &out.s, true, 1e-9), "{tag}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn workspace_holds_nothing_redundant() {
    // landing_n150's sizes: 6 n-vectors, 10 m-vectors, the factor storage
    // (the factor and one KKT vector) and five values for each of its 450
    // second-order cones
    type W = Workspace<f64, 1205, 2559, 3764, 21404, 450>;
    let arrays = 8 * (6 * 1205 + 10 * 2559 + 21404 + 5 * 450);
    let size = core::mem::size_of::<W>();
    assert!(size >= arrays && size <= arrays + 256, "{size} bytes");
}

#[test]
#[allow(clippy::needless_range_loop)]
fn scaling_blocks_and_residual_product_agree() {
    // the blocks written into the factor, the residual's product and the
    // NT identities WᵀW z = s, zᵀWᵀWz = ‖λ‖² on second-order cones
    use super::cones::{ScaleAt, hs_map, scale_and_write_blocks};
    use super::workspace::{Scaling, SocAux};
    use super::{Cone, ConeKind};
    let mut rng = Lcg(3);
    for dim in [2usize, 3, 4, 5] {
        for _ in 0..20 {
            let cones = layout::cone_groups(&[Cone {
                kind: ConeKind::Soc,
                offset: 0,
                dim: dim as u16,
            }]);
            let mut s = vec![0.0; 8];
            let mut z = vec![0.0; 8];
            for i in 1..dim {
                s[i] = 0.5 * rng.next();
                z[i] = 0.5 * rng.next();
            }
            s[0] = 2.5 + 1.5 * rng.next();
            z[0] = 1.5 + 0.5 * rng.next();
            let mut sc = Scaling::<f64, 8, 1> {
                w: [0.0; 8],
                lambda: [0.0; 8],
                soc: [SocAux::ZERO; 1],
            };
            let mut f = vec![0.0; 64];
            let zdiag: Vec<u32> = (0..dim as u32).collect();
            let pairs: Vec<u32> = (0..(dim * (dim - 1) / 2) as u32).map(|i| 20 + i).collect();
            scale_and_write_blocks(&cones, ScaleAt::Point(&s, &z), &mut sc, &mut f, &zdiag, &pairs).unwrap();
            let mut h = vec![vec![0.0; dim]; dim];
            let mut k = 0;
            for r in 0..dim {
                h[r][r] = -f[r];
                for c in r + 1..dim {
                    h[r][c] = -f[20 + k];
                    h[c][r] = h[r][c];
                    k += 1;
                }
            }
            let x: Vec<f64> = (0..8).map(|_| rng.next()).collect();
            let mut y = vec![0.0; 8];
            hs_map::<_, 8, 1, true>(&cones, &sc, &mut y, &x, |e, hv| e + hv);
            // the rank-one form (the refinement check's) agrees to rounding
            let mut y1 = vec![0.0; 8];
            hs_map::<_, 8, 1, false>(&cones, &sc, &mut y1, &x, |e, hv| e + hv);
            for r in 0..dim {
                let d: f64 = (0..dim).map(|c| h[r][c] * x[c]).sum();
                assert!(
                    (d - y[r]).abs() <= 1e-14 * (1.0 + d.abs()),
                    "dim {dim} row {r}: {d} vs {}",
                    y[r]
                );
                assert!(
                    (d - y1[r]).abs() <= 1e-12 * (1.0 + d.abs()),
                    "dim {dim} row {r}: {d} vs rank-one {}",
                    y1[r]
                );
            }
            let mut hz = vec![0.0; 8];
            hs_map::<_, 8, 1, true>(&cones, &sc, &mut hz, &z, |e, hv| e + hv);
            for i in 0..dim {
                assert!(
                    (hz[i] - s[i]).abs() < 1e-9 * (1.0 + s[i].abs()),
                    "dim {dim}: Hz {} vs s {}",
                    hz[i],
                    s[i]
                );
            }
            let zhz: f64 = (0..dim).map(|i| z[i] * hz[i]).sum();
            let ll: f64 = (0..dim).map(|i| sc.lambda[i] * sc.lambda[i]).sum();
            assert!(
                (zhz - ll).abs() < 1e-9 * (1.0 + ll),
                "dim {dim}: zHz {zhz} vs |λ|² {ll}"
            );
        }
    }
}
