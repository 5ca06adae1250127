//! The unrolled LDLᵀ factorisation and triangular solves.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::expr::idx;
use crate::schedule::{Schedule, Shape};

fn factor_body(shape: &Shape) -> TokenStream {
    let mut out = TokenStream::new();
    for col in &shape.columns {
        let d = idx(col.diag);
        let positive = col.positive;
        if col.entries.is_empty() {
            out.extend(quote! {
                w[#d] = 1.0 / pivot(w[#d], #positive, reg, count);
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
                let dinv = 1.0 / pivot(w[#d], #positive, reg, count);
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
        let j = idx(col.pivot);
        let d = idx(col.diag);
        let ups = col.entries.iter().map(|&(r, p)| {
            let (r, p) = (idx(r), idx(p));
            quote!(y[#r] -= w[#p] * yj;)
        });
        out.extend(quote! {
            {
                let yj = y[#j];
                #(#ups)*
                y[#j] = yj * w[#d];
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
        let j = idx(col.pivot);
        if let [(r, p)] = col.entries[..] {
            let (r, p) = (idx(r), idx(p));
            out.extend(quote! {
                y[#j] -= w[#p] * y[#r];
            });
            continue;
        }
        let terms = col.entries.iter().map(|&(r, p)| {
            let (r, p) = (idx(r), idx(p));
            quote!(- w[#p] * y[#r])
        });
        out.extend(quote! {
            y[#j] = y[#j] #(#terms)*;
        });
    }
    out
}

/// The `kkt.rs` file: `factor` and `solve` for [`crate::ipm`]'s KKT layout.
pub fn emit(s: &Schedule) -> TokenStream {
    let mut shapes = TokenStream::new();
    for (i, shape) in s.shapes.iter().enumerate() {
        let fw = idx(shape.f_window);
        let yw = idx(shape.y_window);
        let (fname, fwd, bwd) = (
            format_ident!("factor_{}", i),
            format_ident!("forward_{}", i),
            format_ident!("backward_{}", i),
        );
        let (fb, fwb, bwb) = (factor_body(shape), forward_body(shape), backward_body(shape));
        shapes.extend(quote! {
            #[inline(always)]
            fn #fname(w: &mut [R; #fw], reg: &Pivot<R>, count: &mut u32) {
                #fb
            }
            #[inline(always)]
            fn #fwd(w: &[R; #fw], y: &mut [R; #yw]) {
                #fwb
            }
            #[inline(always)]
            fn #bwd(w: &[R; #fw], y: &mut [R; #yw]) {
                #bwb
            }
        });
    }
    let mut factor_calls = TokenStream::new();
    let mut forward_calls = TokenStream::new();
    let mut backward_calls: Vec<TokenStream> = Vec::new();
    for run in &s.runs {
        let shape = &s.shapes[run.shape];
        let (fw, yw) = (idx(shape.f_window), idx(shape.y_window));
        let (fname, fwd, bwd) = (
            format_ident!("factor_{}", run.shape),
            format_ident!("forward_{}", run.shape),
            format_ident!("backward_{}", run.shape),
        );
        let (fb, yb) = (idx(run.f_base), idx(run.y_base));
        if run.count == 1 {
            factor_calls.extend(quote! {
                match window_mut::<#fw>(f, #fb) {
                    Some(w) => #fname(w, reg, &mut count),
                    None => return u32::MAX,
                }
            });
            forward_calls.extend(quote! {
                if let (Some(w), Some(y)) = (window::<#fw>(f, #fb), window_mut::<#yw>(y, #yb)) {
                    #fwd(w, y);
                }
            });
            backward_calls.push(quote! {
                if let (Some(w), Some(y)) = (window::<#fw>(f, #fb), window_mut::<#yw>(y, #yb)) {
                    #bwd(w, y);
                }
            });
        } else {
            let (fs, ys, n) = (idx(run.f_stride), idx(run.y_stride), idx(run.count));
            factor_calls.extend(quote! {
                for i in 0..#n {
                    match window_mut::<#fw>(f, #fb + i * #fs) {
                        Some(w) => #fname(w, reg, &mut count),
                        None => return u32::MAX,
                    }
                }
            });
            forward_calls.extend(quote! {
                for i in 0..#n {
                    if let (Some(w), Some(y)) = (window::<#fw>(f, #fb + i * #fs), window_mut::<#yw>(y, #yb + i * #ys)) {
                        #fwd(w, y);
                    }
                }
            });
            backward_calls.push(quote! {
                for i in (0..#n).rev() {
                    if let (Some(w), Some(y)) = (window::<#fw>(f, #fb + i * #fs), window_mut::<#yw>(y, #yb + i * #ys)) {
                        #bwd(w, y);
                    }
                }
            });
        }
    }
    // Backward substitution visits the runs last to first.
    let backward_rev: TokenStream = backward_calls.into_iter().rev().collect();
    quote! {
        //! LDLᵀ factorisation and solves of this spec's KKT matrix.
        use super::R;
        use crate::ipm::{Pivot, pivot};

        fn window<const W: usize>(f: &[R], base: usize) -> Option<&[R; W]> {
            f.get(base..base.checked_add(W)?)?.try_into().ok()
        }

        fn window_mut<const W: usize>(f: &mut [R], base: usize) -> Option<&mut [R; W]> {
            f.get_mut(base..base.checked_add(W)?)?.try_into().ok()
        }

        #shapes

        /// Factorises the assembled KKT storage in place: D⁻¹ on the
        /// diagonals, L below. Returns the number of pivots replaced by the
        /// guard, or `u32::MAX` if the storage has the wrong length.
        pub(super) fn factor(f: &mut [R], reg: &Pivot<R>) -> u32 {
            let mut count = 0u32;
            #factor_calls
            count
        }

        /// Solves L D Lᵀ y = r in place, `y` in pivot order.
        pub(super) fn solve(f: &[R], y: &mut [R]) {
            #forward_calls
            #backward_rev
        }
    }
}
