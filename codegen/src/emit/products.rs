//! The unrolled products with A (`products.rs` of a spec module).

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::expr::idx;
use crate::products::{Diagonal, Products, Scatter, Segment, SegmentRun};

/// One segment's products, in storage order: a run of consecutive entries
/// in one row (or one column) sums in a register, starting from its first
/// term, before it reaches `yr` (or `yc`), as the runtime's triplet kernel
/// does. `a0`, `a1`, … are the segment's blocks of values.
fn body(seg: &Segment) -> TokenStream {
    let e = &seg.entries;
    type Key = fn(&(usize, usize, usize, usize)) -> usize;
    // whether entry k starts (ends) a run of equal keys
    let starts = |key: Key| -> Vec<bool> { (0..e.len()).map(|k| k == 0 || key(&e[k]) != key(&e[k - 1])).collect() };
    let ends = |key: Key| -> Vec<bool> {
        (0..e.len())
            .map(|k| k + 1 == e.len() || key(&e[k]) != key(&e[k + 1]))
            .collect()
    };
    let (row, col): (Key, Key) = (|x| x.2, |x| x.3);
    let (row_start, row_end, col_start, col_end) = (starts(row), ends(row), starts(col), ends(col));
    let (acc_r, acc_c) = (format_ident!("acc_r"), format_ident!("acc_c"));
    let (x_r, x_c) = (format_ident!("x_r"), format_ident!("x_c"));
    let mut out = TokenStream::new();
    for (k, &(b, o, r, c)) in e.iter().enumerate() {
        let v = {
            let (blk, o) = (format_ident!("a{}", b), idx(o));
            quote!(#blk[#o])
        };
        let (ri, ci) = (idx(r), idx(c));
        if row_start[k] {
            out.extend(quote!(let x_r = xr[#ri];));
        }
        if col_start[k] {
            out.extend(quote!(let x_c = xc[#ci];));
        }
        // a run's first term starts its sum
        let term = |acc: &proc_macro2::Ident, x: &proc_macro2::Ident, first: bool, last: bool| match (first, last) {
            (true, true) => quote!(let #acc = #v * #x;),
            (true, false) => quote!(let mut #acc = #v * #x;),
            _ => quote!(#acc += #v * #x;),
        };
        out.extend(term(&acc_r, &x_c, row_start[k], row_end[k]));
        out.extend(term(&acc_c, &x_r, col_start[k], col_end[k]));
        if row_end[k] {
            out.extend(quote! {
                if SUB {
                    yr[#ri] -= acc_r;
                } else {
                    yr[#ri] += acc_r;
                }
            });
        }
        if col_end[k] {
            out.extend(quote!(yc[#ci] -= acc_c;));
        }
    }
    out
}

/// A segment's values block by block: for each block a window of `a` at
/// its first value (`at[b]`) and, inside it, `entry(o, r, c)` for each of
/// its values (position `o` in the block, row `r`, column `c`).
fn per_block(seg: &Segment, entry: impl Fn(Literal, Literal, Literal) -> TokenStream) -> TokenStream {
    let mut out = TokenStream::new();
    for (b, &len) in seg.blocks.iter().enumerate() {
        let (bi, len_i) = (idx(b), idx(len));
        let entries = seg
            .entries
            .iter()
            .filter(|e| e.0 == b)
            .map(|&(_, o, r, c)| entry(idx(o), idx(r), idx(c)));
        out.extend(quote! {
            if let Some(blk) = window_mut::<R, #len_i>(a, at[#bi]) {
                #(#entries)*
            }
        });
    }
    out
}

/// One segment's scaling and norms: each value becomes `v·ew[r]·dw[c]`
/// (if `SCALE`), and |v| goes into the maxima `enorm[r]` and `dnorm[c]`.
fn scale_body(seg: &Segment) -> TokenStream {
    per_block(seg, |o, r, c| {
        quote! {
            if SCALE {
                blk[#o] *= ew[#r] * dw[#c];
            }
            let x = blk[#o].abs();
            // a compare and a select (NaN is never the larger), where
            // `max` costs seven instructions on the Cortex-M7
            enorm[#r] = if x > enorm[#r] { x } else { enorm[#r] };
            dnorm[#c] = if x > dnorm[#c] { x } else { dnorm[#c] };
        }
    })
}

/// One segment's row scaling: each value of row r becomes `v·ew[r]` (the
/// rescaling of A's rows that gives each second-order cone one scaling).
fn rows_body(seg: &Segment) -> TokenStream {
    per_block(seg, |o, r, _| quote!(blk[#o] *= ew[#r];))
}

/// The first value of each of a run's blocks in segment `i`.
fn block_starts(run: &SegmentRun) -> Vec<TokenStream> {
    run.block_base
        .iter()
        .zip(&run.block_stride)
        .map(|(&b, &s)| {
            let (b, s) = (idx(b), idx(s));
            quote!(#b + i * #s)
        })
        .collect()
}

/// `call` for the segments `i` of a run: a block with `i = 0` for one, a
/// loop for more.
fn repeat(count: usize, call: TokenStream) -> TokenStream {
    if count == 1 {
        quote! {
            {
                let i = 0;
                #call
            }
        }
    } else {
        let n = idx(count);
        quote! {
            for i in 0..#n {
                #call
            }
        }
    }
}

/// The `products.rs` file: `a_both`, `a_scale_norms`, `a_scale_rows`,
/// `a_scatter` and `regularize` for [`crate::ipm`]'s `Structure`.
pub fn emit(p: &Products, sc: &Scatter, diag: &Diagonal) -> TokenStream {
    let mut bodies = TokenStream::new();
    for (i, seg) in p.segments.iter().enumerate() {
        let name = format_ident!("segment_{}", i);
        let (nc, nr) = (idx(seg.cols), idx(seg.rows));
        let blocks = seg.blocks.iter().enumerate().map(|(b, &len)| {
            let (a, len) = (format_ident!("a{}", b), idx(len));
            quote!(#a: &[R; #len],)
        });
        let b = body(seg);
        bodies.extend(quote! {
            #[inline(always)]
            fn #name<const SUB: bool>(
                #(#blocks)*
                yc: &mut [R; #nc],
                xr: &[R; #nr],
                yr: &mut [R; #nr],
                xc: &[R; #nc],
            ) {
                #b
            }
        });
    }
    for (i, seg) in p.segments.iter().enumerate() {
        let name = format_ident!("scale_segment_{}", i);
        let (nb, nc, nr) = (idx(seg.blocks.len()), idx(seg.cols), idx(seg.rows));
        let b = scale_body(seg);
        bodies.extend(quote! {
            #[inline(always)]
            fn #name<const SCALE: bool>(
                a: &mut [R],
                at: &[usize; #nb],
                dw: &[R; #nc],
                ew: &[R; #nr],
                dnorm: &mut [R; #nc],
                enorm: &mut [R; #nr],
            ) {
                #b
            }
        });
    }
    for (i, seg) in p.segments.iter().enumerate() {
        let name = format_ident!("rows_segment_{}", i);
        let (nb, nr) = (idx(seg.blocks.len()), idx(seg.rows));
        let b = rows_body(seg);
        bodies.extend(quote! {
            #[inline(always)]
            fn #name(a: &mut [R], at: &[usize; #nb], ew: &[R; #nr]) {
                #b
            }
        });
    }
    let mut rows_calls = TokenStream::new();
    for run in &p.runs {
        let seg = &p.segments[run.segment];
        let name = format_ident!("rows_segment_{}", run.segment);
        let nr = idx(seg.rows);
        let (rb, rs) = (idx(run.base[1]), idx(run.stride[1]));
        let at = block_starts(run);
        let call = quote! {
            if let Some(ew) = window::<R, #nr>(ew, #rb + i * #rs) {
                #name(a, &[#(#at),*], ew);
            }
        };
        rows_calls.extend(repeat(run.count, call));
    }
    let mut scale_calls = TokenStream::new();
    for run in &p.runs {
        let seg = &p.segments[run.segment];
        let name = format_ident!("scale_segment_{}", run.segment);
        let (nc, nr) = (idx(seg.cols), idx(seg.rows));
        let [cb, rb] = run.base.map(idx);
        let [cs, rs] = run.stride.map(idx);
        let at = block_starts(run);
        let call = quote! {
            if let (Some(dw), Some(ew), Some(dnorm), Some(enorm)) = (
                // the norms alone read no scalings
                if SCALE { window::<R, #nc>(dw, #cb + i * #cs) } else { Some(&[1.0; #nc]) },
                if SCALE { window::<R, #nr>(ew, #rb + i * #rs) } else { Some(&[1.0; #nr]) },
                window_mut::<R, #nc>(dnorm, #cb + i * #cs),
                window_mut::<R, #nr>(enorm, #rb + i * #rs),
            ) {
                #name::<SCALE>(a, &[#(#at),*], dw, ew, dnorm, enorm);
            }
        };
        scale_calls.extend(repeat(run.count, call));
    }
    let mut calls = TokenStream::new();
    for run in &p.runs {
        let seg = &p.segments[run.segment];
        let name = format_ident!("segment_{}", run.segment);
        let (nc, nr) = (idx(seg.cols), idx(seg.rows));
        let [cb, rb] = run.base.map(idx);
        let [cs, rs] = run.stride.map(idx);
        let names: Vec<_> = (0..seg.blocks.len()).map(|b| format_ident!("a{}", b)).collect();
        let lets = seg.blocks.iter().enumerate().map(|(b, &len)| {
            let (a, len) = (&names[b], idx(len));
            let (base, stride) = (idx(run.block_base[b]), idx(run.block_stride[b]));
            quote! {
                let Some(#a) = window::<R, #len>(a, #base + i * #stride) else {
                    return;
                };
            }
        });
        let call = quote! {
            #(#lets)*
            if let (Some(yc), Some(xr), Some(yr), Some(xc)) = (
                window_mut::<R, #nc>(yc, #cb + i * #cs),
                window::<R, #nr>(xr, #rb + i * #rs),
                window_mut::<R, #nr>(yr, #rb + i * #rs),
                window::<R, #nc>(xc, #cb + i * #cs),
            ) {
                #name::<SUB>(#(#names,)* yc, xr, yr, xc);
            }
        };
        calls.extend(repeat(run.count, call));
    }
    let scatter = emit_scatter(sc);
    let regularize = emit_regularize(diag);
    quote! {
        //! The kernels over A (its products, equilibration and assembly
        //! into the KKT factor storage) and over the KKT diagonal, unrolled
        //! stage by stage.
        use super::{R, RF};
        use crate::ipm::{window, window_mut};

        #bodies

        /// Both products with A in one pass over its values `a`:
        /// `yc ← yc − Aᵀ xr` and `yr ← yr + A xc` (`yr ← yr − A xc` if
        /// `SUB`). Returns at the first block of values that `a` is too
        /// short for; rows or columns the vectors are too short for are
        /// skipped.
        pub(super) fn a_both<const SUB: bool>(a: &[R], yc: &mut [R], xr: &[R], yr: &mut [R], xc: &[R]) {
            #calls
        }

        /// One pass of equilibration over A's values `a`: each value v of
        /// row r and column c becomes v·ew[r]·dw[c] (if `SCALE`), and |v|
        /// goes into the maxima `enorm[r]` and `dnorm[c]`. Without `SCALE`,
        /// `dw` and `ew` are not read. Blocks, rows or columns the slices
        /// are too short for are skipped.
        pub(super) fn a_scale_norms<const SCALE: bool>(
            a: &mut [R],
            dw: &[R],
            ew: &[R],
            dnorm: &mut [R],
            enorm: &mut [R],
        ) {
            #scale_calls
        }

        /// A's rows rescaled: each value v of row r becomes v·ew[r] (rows
        /// the slice is too short for are left as they are).
        pub(super) fn a_scale_rows(a: &mut [R], ew: &[R]) {
            #rows_calls
        }

        #scatter

        #regularize
    }
}

/// `a_scatter`: A's values into their positions in the factor storage,
/// one body per scatter shape.
fn emit_scatter(sc: &Scatter) -> TokenStream {
    let mut out = TokenStream::new();
    for (i, shape) in sc.shapes.iter().enumerate() {
        let name = format_ident!("scatter_{}", i);
        let blocks = shape.blocks.iter().enumerate().map(|(b, &len)| {
            let (a, len) = (format_ident!("a{}", b), idx(len));
            quote!(#a: &[R; #len],)
        });
        let span = idx(shape.span);
        let stores = shape.entries.iter().map(|&(b, o, q)| {
            let (a, o, q) = (format_ident!("a{}", b), idx(o), idx(q));
            quote!(f[#q] = RF::from(#a[#o]);)
        });
        out.extend(quote! {
            #[inline(always)]
            fn #name(#(#blocks)* f: &mut [RF; #span]) {
                #(#stores)*
            }
        });
    }
    let mut calls = TokenStream::new();
    for run in &sc.runs {
        let shape = &sc.shapes[run.shape];
        let name = format_ident!("scatter_{}", run.shape);
        let nb = shape.blocks.len();
        let names: Vec<_> = (0..nb).map(|b| format_ident!("a{}", b)).collect();
        let lets = shape.blocks.iter().enumerate().map(|(b, &len)| {
            let (a, len) = (&names[b], idx(len));
            let (base, stride) = (idx(run.base[b]), idx(run.stride[b]));
            quote! {
                let Some(#a) = window::<R, #len>(a, #base + i * #stride) else {
                    return;
                };
            }
        });
        let (span, base, stride) = (idx(shape.span), idx(run.base[nb]), idx(run.stride[nb]));
        let call = quote! {
            #(#lets)*
            if let Some(w) = window_mut::<RF, #span>(f, #base + i * #stride) {
                #name(#(#names,)* w);
            }
        };
        calls.extend(repeat(run.count, call));
    }
    quote! {
        #out

        /// Writes A's values `a` into their positions in the factor
        /// storage `f`, in the factor's precision (stores: nothing else is
        /// assembled there). Returns at the first block of values that `a`
        /// is too short for; windows `f` is too short for are skipped.
        pub(super) fn a_scatter(a: &[R], f: &mut [RF]) {
            #calls
        }
    }
}

/// `regularize`: the static regularisation on the KKT diagonal in the
/// factor storage, one body per stage shape.
fn emit_regularize(diag: &Diagonal) -> TokenStream {
    let mut out = TokenStream::new();
    for (i, shape) in diag.shapes.iter().enumerate() {
        let name = format_ident!("regularize_{}", i);
        let span = idx(shape.span);
        let ops = shape.entries.iter().map(|&(q, row)| {
            let q = idx(q);
            if row {
                quote!(f[#q] -= delta;)
            } else {
                quote!(f[#q] += delta;)
            }
        });
        out.extend(quote! {
            #[inline(always)]
            fn #name(f: &mut [RF; #span], delta: RF) {
                #(#ops)*
            }
        });
    }
    let mut calls = TokenStream::new();
    for run in &diag.runs {
        let shape = &diag.shapes[run.shape];
        let name = format_ident!("regularize_{}", run.shape);
        let (span, base, stride) = (idx(shape.span), idx(run.base[0]), idx(run.stride[0]));
        calls.extend(repeat(
            run.count,
            quote! {
                if let Some(w) = window_mut::<RF, #span>(f, #base + i * #stride) {
                    #name(w, delta);
                }
            },
        ));
    }
    quote! {
        #out

        /// Adds `delta` to the variables' diagonals and subtracts it from
        /// the rows' in the factor storage `f`. Windows `f` is too short
        /// for are skipped.
        pub(super) fn regularize(f: &mut [RF], delta: RF) {
            #calls
        }
    }
}
