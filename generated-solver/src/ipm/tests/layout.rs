//! A test-only KKT layout: dense lower storage of the permuted matrix
//! (identity or reversed pivot order) with a generic dense LDLᵀ.

extern crate std;

use std::boxed::Box;
use std::vec::Vec;

use crate::ipm::cones::{Group, grouped};
use crate::ipm::{Cone, ConeGroups, ConeKind, Float, KktLayout, Pivot, Structure, pivot};
use std::vec;

/// A problem in clarabel's form, values in f64.
#[derive(Clone)]
pub(super) struct Prob {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) cones: Vec<(ConeKind, u32)>,
    /// Upper triangle of P: (row, col, value), row ≤ col, CSC order.
    pub(super) p: Vec<(u32, u32, f64)>,
    pub(super) q: Vec<f64>,
    /// A: (row, col, value), CSC order.
    pub(super) a: Vec<(u32, u32, f64)>,
    pub(super) b: Vec<f64>,
}

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

/// Position of pivot-order entry (r, c), r ≥ c: columns 0..c hold
/// d, d−1, …, d−c+1 entries.
fn lower_pos(d: usize, r: usize, c: usize) -> usize {
    c * d - c * c.saturating_sub(1) / 2 + (r - c)
}

fn dim_of(len: usize) -> usize {
    let mut d = 0;
    while d * (d + 1) / 2 < len {
        d += 1;
    }
    d
}

fn kkt_of_pivot(d: usize, i: usize, rev: bool) -> usize {
    if rev { d - 1 - i } else { i }
}

/// In-place dense LDLᵀ of the pivot-ordered lower storage, leaving D⁻¹ on
/// the diagonal as the generated factorisations do; pivots of KKT indices
/// below `NV` are kept positive, the others negative.
pub(super) fn dense_factor<T: Float, const NV: usize, const REV: bool>(f: &mut [T], piv: &Pivot<T>) -> u32 {
    let d = dim_of(f.len());
    let mut count = 0;
    let mut finite = true;
    for j in 0..d {
        let mut dj = f[lower_pos(d, j, j)];
        for k in 0..j {
            let ljk = f[lower_pos(d, j, k)];
            dj -= ljk * ljk / f[lower_pos(d, k, k)];
        }
        let dj = pivot(dj, kkt_of_pivot(d, j, REV) < NV, piv, &mut count);
        finite &= dj.is_finite();
        f[lower_pos(d, j, j)] = dj.recip();
        for i in j + 1..d {
            let mut v = f[lower_pos(d, i, j)];
            for k in 0..j {
                v -= f[lower_pos(d, i, k)] * f[lower_pos(d, j, k)] / f[lower_pos(d, k, k)];
            }
            f[lower_pos(d, i, j)] = v / dj;
        }
    }
    if finite { count } else { u32::MAX }
}

/// Solves L D Lᵀ y = r in place, `y` in KKT order.
pub(super) fn dense_solve<T: Float, const REV: bool>(f: &[T], y: &mut [T]) {
    let d = y.len();
    let mut p: Vec<T> = (0..d).map(|i| y[kkt_of_pivot(d, i, REV)]).collect();
    for i in 0..d {
        let mut v = p[i];
        for k in 0..i {
            v -= f[lower_pos(d, i, k)] * p[k];
        }
        p[i] = v;
    }
    for i in 0..d {
        p[i] *= f[lower_pos(d, i, i)];
    }
    for i in (0..d).rev() {
        let mut v = p[i];
        for k in i + 1..d {
            v -= f[lower_pos(d, k, i)] * p[k];
        }
        p[i] = v;
    }
    for (i, v) in p.into_iter().enumerate() {
        y[kkt_of_pivot(d, i, REV)] = v;
    }
}

/// The structure of `prob` with the dense layout; `NV` must equal `prob.n`.
pub(super) fn structure<T: Float, const NV: usize, const REV: bool>(prob: &Prob) -> Structure<T> {
    assert_eq!(NV, prob.n);
    let (n, m) = (prob.n, prob.m);
    let d = n + m;
    let perm: Vec<usize> = (0..d).map(|i| kkt_of_pivot(d, i, REV)).collect();
    let mut iperm = std::vec![0usize; d];
    for (i, &p) in perm.iter().enumerate() {
        iperm[p] = i;
    }
    let pos = |a: usize, b: usize| {
        let (pa, pb) = (iperm[a], iperm[b]);
        lower_pos(d, pa.max(pb), pa.min(pb)) as u32
    };
    let mut cones = Vec::new();
    let mut off = 0u32;
    let mut soc_pos = Vec::new();
    for &(kind, dim) in &prob.cones {
        cones.push(Cone {
            kind,
            offset: off,
            // the test problems' cones are a few rows each
            dim: dim as u16,
        });
        if kind == ConeKind::Soc {
            for r in 0..dim as usize {
                for c in r + 1..dim as usize {
                    soc_pos.push(pos(n + off as usize + r, n + off as usize + c));
                }
            }
        }
        off += dim;
    }
    assert_eq!(off as usize, m);
    let cone_groups = cone_groups(&cones);
    Structure {
        n,
        m,
        cones: leak(cones),
        p_row: leak(prob.p.iter().map(|e| e.0).collect()),
        p_col: leak(prob.p.iter().map(|e| e.1).collect()),
        a_row: leak(prob.a.iter().map(|e| e.0).collect()),
        a_col: leak(prob.a.iter().map(|e| e.1).collect()),
        a_products: None,
        cone_groups,
        kkt: KktLayout {
            diag: leak((0..d).map(|k| pos(k, k)).collect()),
            p_pos: leak(prob.p.iter().map(|e| pos(e.0 as usize, e.1 as usize)).collect()),
            a_pos: leak(prob.a.iter().map(|e| pos(n + e.0 as usize, e.1 as usize)).collect()),
            soc_pos: leak(soc_pos),
            factor: dense_factor::<T::Wide, NV, REV>,
            solve: dense_solve::<T::Wide, REV>,
            solve2: None,
            regularize: None,
        },
    }
}

/// `cones` by shape, as `cargo xtask gen` groups them.
pub(super) fn cone_groups(cones: &[Cone]) -> ConeGroups {
    let (mut zero, mut nonneg, mut soc, mut other) = (Vec::new(), Vec::new(), [vec![], vec![], vec![]], Vec::new());
    for c in grouped(cones).map(|c| c.unwrap_or_else(|| unreachable!("test cones are small"))) {
        match c.group {
            Group::Zero => zero.push([c.off, c.dim]),
            Group::Nonneg => nonneg.push([c.off, c.dim]),
            Group::Soc(k) => soc[k].push([c.off, c.pair]),
            Group::SocOther => other.push([c.off, c.dim, c.pair]),
        }
    }
    let [s2, s3, s4] = soc;
    ConeGroups {
        zero: leak(zero),
        nonneg: leak(nonneg),
        soc: [leak(s2), leak(s3), leak(s4)],
        soc_other: leak(other),
    }
}

/// Dense column-major A (m × n) to CSC-ordered triplets, dropping zeros.
pub(super) fn triplets(m: usize, n: usize, dense: &[f64]) -> Vec<(u32, u32, f64)> {
    let mut out = Vec::new();
    for c in 0..n {
        for r in 0..m {
            let v = dense[r * n + c];
            if v != 0.0 {
                out.push((r as u32, c as u32, v));
            }
        }
    }
    out
}

/// Upper triangle of a dense symmetric n × n matrix (row-major), CSC order.
pub(super) fn upper(n: usize, dense: &[f64]) -> Vec<(u32, u32, f64)> {
    let mut out = Vec::new();
    for c in 0..n {
        for r in 0..=c {
            let v = dense[r * n + c];
            if v != 0.0 {
                out.push((r as u32, c as u32, v));
            }
        }
    }
    out
}
