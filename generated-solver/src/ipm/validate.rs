//! Consistency of a [`Structure`], its [`Data`] and the workspace sizes,
//! checked once per solve so that the iterations never meet an index out of
//! range (they would skip it rather than panic, but silently).

use super::cones::{Group, Grouped, Kind, blocks, grouped, soc_group_lens};
use super::{Cone, ConeGroups, Data, Float, Structure};

/// True if `st` and `data` fit a workspace of sizes `N`, `M`, `D`, `F`
/// and room for `S` second-order cones.
pub(super) fn structure<T: Float, const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
    st: &Structure<T>,
    data: &Data<'_, T>,
) -> bool {
    let k = &st.kkt;
    let dims = st.n == N && st.m == M && N.checked_add(M) == Some(D);
    // A's entries: the kernels' count, or the pattern's without kernels;
    // the pattern and the positions are either that long or, when the
    // kernels have them as constants, empty
    let (na, kernels) = match st.a_products {
        Some(a) => (a.nnz, true),
        None => (st.a_row.len(), false),
    };
    let fits = |len: usize| len == na || (kernels && len == 0);
    let lens = k.diag.len() == D
        && st.p_row.len() == st.p_col.len()
        && st.p_row.len() == k.p_pos.len()
        && st.p_row.len() == data.p.len()
        && st.a_row.len() == st.a_col.len()
        && fits(st.a_row.len())
        && fits(k.a_pos.len())
        && data.a.len() == na
        && data.q.len() == N
        && data.b.len() == M;
    if !(dims && lens) {
        return false;
    }
    // positions are in the factor proper (an f32 solver's storage ends
    // with the f64 vector of its solves)
    let factor_len = super::kkt::factor_len::<D>(F);
    let in_f = |p: &u32| (*p as usize) < factor_len;
    let p_ok = st.p_row.iter().zip(st.p_col).all(|(&r, &c)| r <= c && (c as usize) < N);
    let a_ok = st
        .a_row
        .iter()
        .zip(st.a_col)
        .all(|(&r, &c)| (r as usize) < M && (c as usize) < N);
    let pos_ok =
        k.diag.iter().all(in_f) && k.p_pos.iter().all(in_f) && k.a_pos.iter().all(in_f) && k.soc_pos.iter().all(in_f);
    if !(p_ok && a_ok && pos_ok) {
        return false;
    }

    // nonempty cones tile the rows 0..M in order (the cone passes take
    // every cone as nonempty, so an empty one is refused here)
    let mut next: usize = 0;
    for c in st.cones {
        if c.offset as usize != next || c.dim == 0 {
            return false;
        }
        match next.checked_add(c.dim as usize) {
            Some(v) => next = v,
            None => return false,
        }
    }
    if next != M {
        return false;
    }

    // one position per strictly upper pair of every second-order block
    let mut pairs: usize = 0;
    for b in blocks(st.cones) {
        if b.kind == Kind::Soc {
            let Some(p) = b.dim.checked_mul(b.dim.saturating_sub(1)) else {
                return false;
            };
            match pairs.checked_add(p / 2) {
                Some(v) => pairs = v,
                None => return false,
            }
        }
    }
    let g = &st.cone_groups;
    let socs: usize = soc_group_lens(g).iter().sum();
    pairs == k.soc_pos.len() && socs <= S && groups_match(st.cones, g)
}

/// True if `g` lists exactly the cones of `cones`, each in the group of its
/// shape, in row order, with the right first pair.
fn groups_match(cones: &[Cone], g: &ConeGroups) -> bool {
    let (mut zero, mut nonneg, mut soc, mut other) = (0usize, 0usize, [0usize; 3], 0usize);
    for c in grouped(cones) {
        let Some(Grouped { group, off, dim, pair }) = c else {
            return false;
        };
        let next = |i: &mut usize| {
            *i += 1;
            *i - 1
        };
        let ok = match group {
            Group::Zero => g.zero.get(next(&mut zero)) == Some(&[off, dim]),
            Group::Nonneg => g.nonneg.get(next(&mut nonneg)) == Some(&[off, dim]),
            Group::Soc(k) => match (g.soc.get(k), soc.get_mut(k)) {
                (Some(list), Some(i)) => list.get(next(i)) == Some(&[off, pair]),
                _ => false,
            },
            Group::SocOther => g.soc_other.get(next(&mut other)) == Some(&[off, dim, pair]),
        };
        if !ok {
            return false;
        }
    }
    zero == g.zero.len()
        && nonneg == g.nonneg.len()
        && soc.iter().zip(&g.soc).all(|(&n, l)| n == l.len())
        && other == g.soc_other.len()
}

/// True if every coefficient is finite.
pub(super) fn finite<T: Float>(data: &Data<'_, T>) -> bool {
    let f = |v: &[T]| v.iter().all(|x| x.is_finite());
    f(data.p) && f(data.q) && f(data.a) && f(data.b)
}

#[cfg(test)]
mod tests {
    use crate::ipm::Data;
    use crate::tiny_n3::{D, F, M, N, NA, NP, S, structure::STRUCTURE};

    /// A spec whose kernels hold A's pattern checks the values against the
    /// kernels' count, as it did against the pattern's length.
    #[test]
    fn a_values_must_match_the_kernels_count() {
        assert!(STRUCTURE.a_row.is_empty() && STRUCTURE.a_products.is_some());
        for (na, fits) in [(NA, true), (NA - 1, false), (NA + 1, false)] {
            let (mut p, mut q, mut b) = ([0.0; NP], [0.0; N], [0.0; M]);
            let mut a = [0.0; NA + 1];
            let data = Data {
                p: &mut p,
                q: &mut q,
                a: &mut a[..na],
                b: &mut b,
            };
            assert_eq!(
                super::structure::<f64, N, M, D, F, S>(&STRUCTURE, &data),
                fits,
                "{na} values"
            );
        }
    }
}
