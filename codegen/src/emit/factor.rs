//! The unrolled LDLᵀ factorisation and triangular solves.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::expr::idx;
use crate::schedule::{Schedule, Shape, Slot};

/// The names of one right-hand side's windows: (variables, rows).
type Rhs = (&'static str, &'static str);

/// The windows of the single solve.
const ONE: [Rhs; 1] = [("x", "z")];

/// The windows of the two-right-hand-side solve.
const TWO: [Rhs; 2] = [("x", "z"), ("u", "v")];

/// The place of pivot position `j` of `shape` in the windows `rhs`.
fn at(shape: &Shape, j: usize, rhs: Rhs) -> TokenStream {
    let (name, i) = match shape.slots[j] {
        Slot::X(i) => (rhs.0, i),
        Slot::Z(i) => (rhs.1, i),
    };
    let (name, i) = (format_ident!("{}", name), idx(i));
    quote!(#name[#i])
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
        let pos: Vec<_> = col.entries.iter().map(|&(_, p)| idx(p)).collect();
        // entry b's updates (target −= l_b·t_a, a ≤ b) with l_b alone
        // live, b from the last: t_a is still in w[pos_a] (l_a is stored
        // only once its own updates are done), and each target takes one
        // update per column, so the order is free
        let mut by_b = vec![Vec::new(); col.entries.len()];
        for &(target, a, b) in &col.updates {
            by_b[b].push((target, a));
        }
        let per_b = by_b.iter().enumerate().rev().map(|(b, ups)| {
            let pb = &pos[b];
            let ups = ups.iter().map(|&(target, a)| {
                let (target, pa) = (idx(target), &pos[a]);
                quote!(w[#target] -= l * w[#pa];)
            });
            quote! {
                {
                    let l = w[#pb] * dinv;
                    #(#ups)*
                    w[#pb] = l;
                }
            }
        });
        out.extend(quote! {
            {
                let pv = pivot(w[#d], #positive, reg, count);
                *fin += pv * 0.0;
                let dinv = 1.0 / pv;
                w[#d] = dinv;
                #(#per_b)*
            }
        });
    }
    out
}

/// Forward substitution with the diagonal, for each right-hand side of
/// `rhs` in turn at every step: each one sees exactly the operations of
/// the single solve, so the results are the same to the bit.
fn forward_body(shape: &Shape, rhs: &[Rhs]) -> TokenStream {
    let mut out = TokenStream::new();
    for col in &shape.columns {
        let d = idx(col.diag);
        let y: Vec<_> = (0..rhs.len()).map(|k| format_ident!("y{}", k)).collect();
        let j: Vec<_> = rhs.iter().map(|&r| at(shape, col.pivot, r)).collect();
        let ups = col.entries.iter().flat_map(|&(r, p)| {
            let p = idx(p);
            rhs.iter().zip(&y).map(move |(&v, yk)| {
                let r = at(shape, r, v);
                quote!(#r -= w[#p] * #yk;)
            })
        });
        out.extend(quote! {
            {
                #(let #y = #j;)*
                #(#ups)*
                #(#j = #y * w[#d];)*
            }
        });
    }
    out
}

/// Backward substitution, each right-hand side of `rhs` in turn at every
/// step (see [`forward_body`]).
fn backward_body(shape: &Shape, rhs: &[Rhs]) -> TokenStream {
    let mut out = TokenStream::new();
    for col in shape.columns.iter().rev() {
        if col.entries.is_empty() {
            continue;
        }
        for &v in rhs {
            let j = at(shape, col.pivot, v);
            if let [(r, p)] = col.entries[..] {
                let (r, p) = (at(shape, r, v), idx(p));
                out.extend(quote! {
                    #j -= w[#p] * #r;
                });
                continue;
            }
            let terms = col.entries.iter().map(|&(r, p)| {
                let (r, p) = (at(shape, r, v), idx(p));
                quote!(- w[#p] * #r)
            });
            out.extend(quote! {
                #j = #j #(#terms)*;
            });
        }
    }
    out
}

/// The windows' parameters of a shape's solve functions, `rhs` in order.
fn window_params(xw: &TokenStream, zw: &TokenStream, rhs: &[Rhs]) -> TokenStream {
    let ps = rhs.iter().map(|&(x, z)| {
        let (x, z) = (format_ident!("{}", x), format_ident!("{}", z));
        quote!(#x: &mut [RF; #xw], #z: &mut [RF; #zw])
    });
    quote!(#(#ps),*)
}

/// One call of a shape's forward or backward function `fun` at
/// (f, x, z) offsets `fb`, `xb`, `zb`, windows of `rhs` cut from the
/// slices named by the window names with an `s` (`xs`, `zs`, `us`, `vs`).
fn window_call(fun: &proc_macro2::Ident, sizes: [&TokenStream; 3], base: [TokenStream; 3], rhs: &[Rhs]) -> TokenStream {
    let [fw, xw, zw] = sizes;
    let [fb, xb, zb] = base;
    let names: Vec<_> = rhs
        .iter()
        .flat_map(|&(x, z)| [format_ident!("{}", x), format_ident!("{}", z)])
        .collect();
    let slices: Vec<_> = rhs
        .iter()
        .flat_map(|&(x, z)| [format_ident!("{}s", x), format_ident!("{}s", z)])
        .collect();
    let wins = rhs.iter().flat_map(|_| [(xw, &xb), (zw, &zb)]);
    let cuts = slices
        .iter()
        .zip(wins)
        .map(|(s, (size, base))| quote!(window_mut::<RF, #size>(#s, #base)));
    quote! {
        if let (Some(w), #(Some(#names)),*) = (window::<RF, #fw>(f, #fb), #(#cuts),*) {
            #fun(w, #(#names),*);
        }
    }
}

/// The shape functions, loops and entry point of a solve with the
/// right-hand sides `rhs`, named `name` (`solve`, `solve2`).
fn emit_solve(s: &Schedule, rhs: &[Rhs], name: &str) -> TokenStream {
    let sfx = if rhs.len() == 1 {
        String::new()
    } else {
        rhs.len().to_string()
    };
    let mut shapes = TokenStream::new();
    for (i, shape) in s.shapes.iter().enumerate() {
        let fw = idx(shape.f_window);
        let (xw, zw) = {
            let (a, b) = (idx(shape.x_window), idx(shape.z_window));
            (quote!(#a), quote!(#b))
        };
        let (fwd, bwd) = (
            format_ident!("forward{}_{}", sfx, i),
            format_ident!("backward{}_{}", sfx, i),
        );
        let (fwb, bwb) = (forward_body(shape, rhs), backward_body(shape, rhs));
        let params = window_params(&xw, &zw, rhs);
        shapes.extend(quote! {
            #[inline(always)]
            fn #fwd(w: &[RF; #fw], #params) {
                #fwb
            }
            #[inline(always)]
            fn #bwd(w: &[RF; #fw], #params) {
                #bwb
            }
        });
    }
    let mut forward_calls = TokenStream::new();
    let mut backward_calls: Vec<TokenStream> = Vec::new();
    for run in &s.runs {
        let shape = &s.shapes[run.shape];
        let (fw, xw, zw) = {
            let (a, b, c) = (idx(shape.f_window), idx(shape.x_window), idx(shape.z_window));
            (quote!(#a), quote!(#b), quote!(#c))
        };
        let (fwd, bwd) = (
            format_ident!("forward{}_{}", sfx, run.shape),
            format_ident!("backward{}_{}", sfx, run.shape),
        );
        let (fb, xb, zb) = (idx(run.f_base), idx(run.x_base), idx(run.z_base));
        if run.count == 1 {
            let base = || [quote!(#fb), quote!(#xb), quote!(#zb)];
            forward_calls.extend(window_call(&fwd, [&fw, &xw, &zw], base(), rhs));
            backward_calls.push(window_call(&bwd, [&fw, &xw, &zw], base(), rhs));
        } else {
            let (fs, xs, zs, n) = (idx(run.f_stride), idx(run.x_stride), idx(run.z_stride), idx(run.count));
            let base = || [quote!(#fb + i * #fs), quote!(#xb + i * #xs), quote!(#zb + i * #zs)];
            let (f_call, b_call) = (
                window_call(&fwd, [&fw, &xw, &zw], base(), rhs),
                window_call(&bwd, [&fw, &xw, &zw], base(), rhs),
            );
            forward_calls.extend(quote! {
                for i in 0..#n {
                    #f_call
                }
            });
            backward_calls.push(quote! {
                for i in (0..#n).rev() {
                    #b_call
                }
            });
        }
    }
    let n_vars = idx(s.n);
    // Backward substitution visits the runs last to first.
    let backward_rev: TokenStream = backward_calls.into_iter().rev().collect();
    let name = format_ident!("{}", name);
    let (args, splits) = if rhs.len() == 1 {
        (
            quote!(y: &mut [RF]),
            quote! {
                let Some((xs, zs)) = y.split_at_mut_checked(#n_vars) else {
                    return;
                };
            },
        )
    } else {
        (
            quote!(y: &mut [RF], y2: &mut [RF]),
            quote! {
                let (Some((xs, zs)), Some((us, vs))) = (y.split_at_mut_checked(#n_vars), y2.split_at_mut_checked(#n_vars)) else {
                    return;
                };
            },
        )
    };
    let doc = if rhs.len() == 1 {
        quote! {
            /// Solves L D Lᵀ y = r in place, `y` in KKT order (variables, then
            /// rows): the pivot order is folded into the indices.
        }
    } else {
        quote! {
            /// [`solve`] for two right-hand sides at once, `y` and `y2`, in one
            /// pass over the factor; each result is the single solve's to the bit.
        }
    };
    quote! {
        #shapes

        #doc
        pub(super) fn #name(f: &[RF], #args) {
            #splits
            #forward_calls
            #backward_rev
        }
    }
}

/// The `kkt.rs` file: `factor` and `solve` for [`crate::ipm`]'s KKT layout,
/// and with `two` the two-right-hand-side `solve2` (an f32 solver, whose
/// solves run one at a time in f64, has no use for it).
pub fn emit(s: &Schedule, two: bool) -> TokenStream {
    let mut shapes = TokenStream::new();
    for (i, shape) in s.shapes.iter().enumerate() {
        let fw = idx(shape.f_window);
        let fname = format_ident!("factor_{}", i);
        let fb = factor_body(shape);
        shapes.extend(quote! {
            #[inline(always)]
            fn #fname(w: &mut [RF; #fw], reg: &Pivot<RF>, count: &mut u32, fin: &mut RF) {
                #fb
            }
        });
    }
    let mut factor_calls = TokenStream::new();
    for run in &s.runs {
        let shape = &s.shapes[run.shape];
        let fw = idx(shape.f_window);
        let fname = format_ident!("factor_{}", run.shape);
        let fb = idx(run.f_base);
        if run.count == 1 {
            factor_calls.extend(quote! {
                match window_mut::<RF, #fw>(f, #fb) {
                    Some(w) => #fname(w, reg, &mut count, &mut fin),
                    None => return u32::MAX,
                }
            });
        } else {
            let (fs, n) = (idx(run.f_stride), idx(run.count));
            factor_calls.extend(quote! {
                for i in 0..#n {
                    match window_mut::<RF, #fw>(f, #fb + i * #fs) {
                        Some(w) => #fname(w, reg, &mut count, &mut fin),
                        None => return u32::MAX,
                    }
                }
            });
        }
    }
    let solve = emit_solve(s, &ONE, "solve");
    let solve2 = if two {
        emit_solve(s, &TWO, "solve2")
    } else {
        TokenStream::new()
    };
    quote! {
        //! LDLᵀ factorisation and solves of this spec's KKT matrix.
        use super::RF;
        use crate::ipm::{Pivot, pivot, window, window_mut};

        #shapes

        /// Factorises the assembled KKT storage in place: D⁻¹ on the
        /// diagonals, L below. Returns the number of pivots replaced by the
        /// guard, or `u32::MAX` if the storage has the wrong length or a
        /// pivot is not finite (`fin` sums pivot·0: NaN exactly then).
        pub(super) fn factor(f: &mut [RF], reg: &Pivot<RF>) -> u32 {
            let mut count = 0u32;
            let mut fin: RF = 0.0;
            #factor_calls
            if fin == 0.0 { count } else { u32::MAX }
        }

        #solve

        #solve2
    }
}
