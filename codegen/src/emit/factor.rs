//! The unrolled LDLᵀ factorisation and triangular solves.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::expr::idx;
use crate::schedule::{Schedule, Shape, Slot};

/// The place of pivot position `j` of `shape` in the solve's windows.
fn at(shape: &Shape, j: usize) -> TokenStream {
    match shape.slots[j] {
        Slot::X(i) => {
            let i = idx(i);
            quote!(x[#i])
        }
        Slot::Z(i) => {
            let i = idx(i);
            quote!(z[#i])
        }
    }
}

fn factor_body(shape: &Shape) -> TokenStream {
    let mut out = TokenStream::new();
    for col in &shape.columns {
        let d = idx(col.diag);
        let positive = col.positive;
        if col.entries.is_empty() {
            out.extend(quote! {
                let pv = pivot(w[#d], #positive, reg, count);
                *fin += pv * 0.0;
                w[#d] = 1.0 / pv;
            });
            continue;
        }
        let t: Vec<_> = (0..col.entries.len()).map(|a| format_ident!("t{}", a)).collect();
        let l: Vec<_> = (0..col.entries.len()).map(|a| format_ident!("l{}", a)).collect();
        let pos: Vec<_> = col.entries.iter().map(|&(_, p)| idx(p)).collect();
        let updates = col.updates.iter().map(|&(target, a, b)| {
            let target = idx(target);
            let (ta, lb) = (&t[a], &l[b]);
            quote!(w[#target] -= #lb * #ta;)
        });
        out.extend(quote! {
            {
                let pv = pivot(w[#d], #positive, reg, count);
                *fin += pv * 0.0;
                let dinv = 1.0 / pv;
                w[#d] = dinv;
                #(let #t = w[#pos];)*
                #(let #l = #t * dinv;)*
                #(#updates)*
                #(w[#pos] = #l;)*
            }
        });
    }
    out
}

fn forward_body(shape: &Shape) -> TokenStream {
    let mut out = TokenStream::new();
    for col in &shape.columns {
        let j = at(shape, col.pivot);
        let d = idx(col.diag);
        let ups = col.entries.iter().map(|&(r, p)| {
            let (r, p) = (at(shape, r), idx(p));
            quote!(#r -= w[#p] * yj;)
        });
        out.extend(quote! {
            {
                let yj = #j;
                #(#ups)*
                #j = yj * w[#d];
            }
        });
    }
    out
}

fn backward_body(shape: &Shape) -> TokenStream {
    let mut out = TokenStream::new();
    for col in shape.columns.iter().rev() {
        if col.entries.is_empty() {
            continue;
        }
        let j = at(shape, col.pivot);
        if let [(r, p)] = col.entries[..] {
            let (r, p) = (at(shape, r), idx(p));
            out.extend(quote! {
                #j -= w[#p] * #r;
            });
            continue;
        }
        let terms = col.entries.iter().map(|&(r, p)| {
            let (r, p) = (at(shape, r), idx(p));
            quote!(- w[#p] * #r)
        });
        out.extend(quote! {
            #j = #j #(#terms)*;
        });
    }
    out
}

/// The `kkt.rs` file: `factor` and `solve` for [`crate::ipm`]'s KKT layout.
pub fn emit(s: &Schedule) -> TokenStream {
    let mut shapes = TokenStream::new();
    for (i, shape) in s.shapes.iter().enumerate() {
        let fw = idx(shape.f_window);
        let (xw, zw) = (idx(shape.x_window), idx(shape.z_window));
        let (fname, fwd, bwd) = (
            format_ident!("factor_{}", i),
            format_ident!("forward_{}", i),
            format_ident!("backward_{}", i),
        );
        let (fb, fwb, bwb) = (factor_body(shape), forward_body(shape), backward_body(shape));
        shapes.extend(quote! {
            #[inline(always)]
            fn #fname(w: &mut [R; #fw], reg: &Pivot<R>, count: &mut u32, fin: &mut R) {
                #fb
            }
            #[inline(always)]
            fn #fwd(w: &[R; #fw], x: &mut [R; #xw], z: &mut [R; #zw]) {
                #fwb
            }
            #[inline(always)]
            fn #bwd(w: &[R; #fw], x: &mut [R; #xw], z: &mut [R; #zw]) {
                #bwb
            }
        });
    }
    let mut factor_calls = TokenStream::new();
    let mut forward_calls = TokenStream::new();
    let mut backward_calls: Vec<TokenStream> = Vec::new();
    for run in &s.runs {
        let shape = &s.shapes[run.shape];
        let (fw, xw, zw) = (idx(shape.f_window), idx(shape.x_window), idx(shape.z_window));
        let (fname, fwd, bwd) = (
            format_ident!("factor_{}", run.shape),
            format_ident!("forward_{}", run.shape),
            format_ident!("backward_{}", run.shape),
        );
        let (fb, xb, zb) = (idx(run.f_base), idx(run.x_base), idx(run.z_base));
        if run.count == 1 {
            factor_calls.extend(quote! {
                match window_mut::<R, #fw>(f, #fb) {
                    Some(w) => #fname(w, reg, &mut count, &mut fin),
                    None => return u32::MAX,
                }
            });
            forward_calls.extend(quote! {
                if let (Some(w), Some(x), Some(z)) = (window::<R, #fw>(f, #fb), window_mut::<R, #xw>(x, #xb), window_mut::<R, #zw>(z, #zb)) {
                    #fwd(w, x, z);
                }
            });
            backward_calls.push(quote! {
                if let (Some(w), Some(x), Some(z)) = (window::<R, #fw>(f, #fb), window_mut::<R, #xw>(x, #xb), window_mut::<R, #zw>(z, #zb)) {
                    #bwd(w, x, z);
                }
            });
        } else {
            let (fs, xs, zs, n) = (idx(run.f_stride), idx(run.x_stride), idx(run.z_stride), idx(run.count));
            factor_calls.extend(quote! {
                for i in 0..#n {
                    match window_mut::<R, #fw>(f, #fb + i * #fs) {
                        Some(w) => #fname(w, reg, &mut count, &mut fin),
                        None => return u32::MAX,
                    }
                }
            });
            forward_calls.extend(quote! {
                for i in 0..#n {
                    if let (Some(w), Some(x), Some(z)) = (
                        window::<R, #fw>(f, #fb + i * #fs),
                        window_mut::<R, #xw>(x, #xb + i * #xs),
                        window_mut::<R, #zw>(z, #zb + i * #zs),
                    ) {
                        #fwd(w, x, z);
                    }
                }
            });
            backward_calls.push(quote! {
                for i in (0..#n).rev() {
                    if let (Some(w), Some(x), Some(z)) = (
                        window::<R, #fw>(f, #fb + i * #fs),
                        window_mut::<R, #xw>(x, #xb + i * #xs),
                        window_mut::<R, #zw>(z, #zb + i * #zs),
                    ) {
                        #bwd(w, x, z);
                    }
                }
            });
        }
    }
    let n_vars = idx(s.n);
    // Backward substitution visits the runs last to first.
    let backward_rev: TokenStream = backward_calls.into_iter().rev().collect();
    quote! {
        //! LDLᵀ factorisation and solves of this spec's KKT matrix.
        use super::R;
        use crate::ipm::{Pivot, pivot, window, window_mut};

        #shapes

        /// Factorises the assembled KKT storage in place: D⁻¹ on the
        /// diagonals, L below. Returns the number of pivots replaced by the
        /// guard, or `u32::MAX` if the storage has the wrong length or a
        /// pivot is not finite (`fin` sums pivot·0: NaN exactly then).
        pub(super) fn factor(f: &mut [R], reg: &Pivot<R>) -> u32 {
            let mut count = 0u32;
            let mut fin: R = 0.0;
            #factor_calls
            if fin == 0.0 { count } else { u32::MAX }
        }

        /// Solves L D Lᵀ y = r in place, `y` in KKT order (variables, then
        /// rows): the pivot order is folded into the indices.
        pub(super) fn solve(f: &[R], y: &mut [R]) {
            let Some((x, z)) = y.split_at_mut_checked(#n_vars) else {
                return;
            };
            #forward_calls
            #backward_rev
        }
    }
}
