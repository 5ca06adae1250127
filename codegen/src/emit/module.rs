//! The parameter struct, the coefficient program, the static structure and
//! the `Solver` of one spec.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::expr::{ExprEmitter, float, idx};
use crate::eval::{Coef, EvalProgram, Targets};
use crate::kkt::Kkt;
use crate::schedule::Schedule;
use crate::template::{ConeKind, ProblemTemplate, Scalar};

/// Emits the files of one spec other than the factorisation.
pub struct Module<'a> {
    t: &'a ProblemTemplate,
    prog: &'a EvalProgram,
    kkt: &'a Kkt,
    schedule: &'a Schedule,
    ex: ExprEmitter<'a>,
}

fn u32s(v: impl IntoIterator<Item = usize>) -> Vec<Literal> {
    v.into_iter()
        .map(|x| Literal::u32_unsuffixed(u32::try_from(x).unwrap_or(u32::MAX)))
        .collect()
}

/// `static CONE_GROUPS`: the cones by shape, as the runtime's
/// `ConeGroups` (a one-row second-order cone is nonnegative, as the solver
/// treats it). The runtime checks this table against its own statement of
/// the rule (`ipm::cones::grouped`) once per solve.
fn cone_groups(cones: &[crate::eval::ConeBlock]) -> TokenStream {
    let pair = |v: &[usize]| {
        let v = u32s(v.iter().copied());
        quote!([#(#v),*])
    };
    let (mut zero, mut nonneg, mut soc, mut other) = (Vec::new(), Vec::new(), [vec![], vec![], vec![]], Vec::new());
    let mut pairs = 0usize;
    for c in cones {
        match c.kind {
            ConeKind::Zero => zero.push(pair(&[c.offset, c.dim])),
            ConeKind::Nonneg => nonneg.push(pair(&[c.offset, c.dim])),
            ConeKind::Soc if c.dim == 1 => nonneg.push(pair(&[c.offset, c.dim])),
            ConeKind::Soc => {
                match soc.get_mut(c.dim.saturating_sub(2)) {
                    Some(list) => list.push(pair(&[c.offset, pairs])),
                    None => other.push(pair(&[c.offset, c.dim, pairs])),
                }
                pairs += c.dim * (c.dim - 1) / 2;
            }
        }
    }
    let [s2, s3, s4] = soc;
    quote! {
        static CONE_GROUPS: ConeGroups = ConeGroups {
            zero: &[#(#zero),*],
            nonneg: &[#(#nonneg),*],
            soc: [&[#(#s2),*], &[#(#s3),*], &[#(#s4),*]],
            soc_other: &[#(#other),*],
        };
    }
}

fn doc(text: &str) -> TokenStream {
    let lines = text.lines().map(|l| format!(" {l}"));
    quote!(#(#[doc = #lines])*)
}

fn inner_doc(text: &str) -> TokenStream {
    let lines = text.lines().map(|l| format!(" {l}"));
    quote!(#(#![doc = #lines])*)
}

/// Where a coefficient's target is, as a `usize` expression of the loop
/// iteration `i`, with index tables collected on the side.
struct Tables {
    items: Vec<TokenStream>,
}

impl Tables {
    fn target(&mut self, t: &Targets) -> TokenStream {
        match t.affine() {
            Some((base, 0)) => {
                let b = idx(base);
                quote!(#b)
            }
            Some((base, stride)) => {
                let (b, s) = (idx(base), idx(stride));
                quote!(#b + i * #s)
            }
            None => {
                let name = format_ident!("T{}", self.items.len());
                let len = idx(t.0.len());
                let vals = u32s(t.0.iter().copied());
                self.items.push(quote!(static #name: [u32; #len] = [#(#vals),*];));
                quote!(#name.get(i).map_or(usize::MAX, |&e| e as usize))
            }
        }
    }
}

fn stage_loop(stages: &[i64], body: TokenStream) -> TokenStream {
    let first = Literal::i64_unsuffixed(stages.first().copied().unwrap_or(0));
    if stages.len() <= 1 {
        quote! {
            {
                let (i, k): (usize, i64) = (0, #first);
                #body
            }
        }
    } else {
        let last = Literal::i64_unsuffixed(stages.last().copied().unwrap_or(0));
        quote! {
            for (i, k) in (#first..=#last).enumerate() {
                #body
            }
        }
    }
}

impl<'a> Module<'a> {
    /// Prepares the emitter.
    pub fn new(t: &'a ProblemTemplate, prog: &'a EvalProgram, kkt: &'a Kkt, schedule: &'a Schedule) -> Self {
        Self {
            t,
            prog,
            kkt,
            schedule,
            ex: ExprEmitter {
                t,
                scalar: t.options.scalar,
            },
        }
    }

    fn scalar(&self) -> TokenStream {
        match self.t.options.scalar {
            Scalar::F64 => quote!(f64),
            Scalar::F32 => quote!(f32),
        }
    }

    /// `params.rs`.
    pub fn params(&self) -> TokenStream {
        let mut fields = TokenStream::new();
        let mut defaults = TokenStream::new();
        let mut zeros = TokenStream::new();
        let mut set_arms = TokenStream::new();
        let mut get_arms = TokenStream::new();
        let mut checks = TokenStream::new();
        let mut names = Vec::new();
        for (pi, d) in self.t.params.iter().enumerate() {
            let name = format_ident!("{}", d.name);
            names.push(d.name.clone());
            let dim = idx(d.dim);
            let scalar_field = d.dim == 1 && !d.is_vector;
            let vals: Vec<TokenStream> = d.default.iter().map(|&v| float(v)).collect();
            let (ty, default, slice, slice_mut) = match d.stages {
                Some(s) => {
                    let len = idx(s.len());
                    if scalar_field {
                        (
                            quote!([R; #len]),
                            quote!([#(#vals),*]),
                            quote!(&self.#name[..]),
                            quote!(&mut self.#name[..]),
                        )
                    } else {
                        let rows = vals.chunks(d.dim.max(1)).map(|c| quote!([#(#c),*]));
                        (
                            quote!([[R; #dim]; #len]),
                            quote!([#(#rows),*]),
                            quote!(self.#name.as_flattened()),
                            quote!(self.#name.as_flattened_mut()),
                        )
                    }
                }
                None if scalar_field => {
                    let v = vals.first().cloned().unwrap_or_else(|| quote!(0.0));
                    (
                        quote!(R),
                        v,
                        quote!(core::slice::from_ref(&self.#name)),
                        quote!(core::slice::from_mut(&mut self.#name)),
                    )
                }
                None => (
                    quote!([R; #dim]),
                    quote!([#(#vals),*]),
                    quote!(&self.#name[..]),
                    quote!(&mut self.#name[..]),
                ),
            };
            let mut text = d.doc.clone().unwrap_or_else(|| format!("Parameter `{}`.", d.name));
            if let Some(u) = &d.unit {
                text.push_str(&format!(" [{u}]"));
            }
            if let Some(s) = d.stages {
                text.push_str(&format!("\n\nOne value per stage {s}: index `k - {}`.", s.first));
            }
            let range = match (d.min, d.max) {
                (Some(a), Some(b)) => format!("\n\nAllowed range: {a} ..= {b}."),
                (Some(a), None) => format!("\n\nAllowed range: ≥ {a}."),
                (None, Some(b)) => format!("\n\nAllowed range: ≤ {b}."),
                (None, None) => String::new(),
            };
            text.push_str(&range);
            let docs = doc(&text);
            fields.extend(quote!(#docs pub #name: #ty,));
            defaults.extend(quote!(#name: #default,));
            let zero = match d.stages {
                Some(s) => {
                    let len = idx(s.len());
                    if scalar_field {
                        quote!([0.0; #len])
                    } else {
                        quote!([[0.0; #dim]; #len])
                    }
                }
                None if scalar_field => quote!(0.0),
                None => quote!([0.0; #dim]),
            };
            zeros.extend(quote!(#name: #zero,));
            let pi_l = idx(pi);
            set_arms.extend(quote!(#pi_l => #slice_mut,));
            get_arms.extend(quote!(#pi_l => #slice,));
            let lo = d.min.map_or(quote!(R::NEG_INFINITY), float);
            let hi = d.max.map_or(quote!(R::INFINITY), float);
            checks.extend(quote! {
                if !in_range(#slice, #lo, #hi) {
                    return Err(#pi_l);
                }
            });
        }
        let count = idx(names.len());
        quote! {
            //! The spec's parameters, typed (named as in the spec).
            #![allow(non_snake_case, clippy::unnecessary_cast)]
            use super::R;

            /// Names of the parameters, in declaration order (the index used by
            /// [`Params::values`] and [`Params::set`]).
            pub const NAMES: [&str; #count] = [#(#names),*];

            /// Runtime inputs of the problem. Values change every solve; the
            /// sparsity of the problem never does. Laid out as C's
            /// `<spec>_params` of the C interface.
            #[derive(Clone, Copy, Debug, PartialEq)]
            #[repr(C)]
            pub struct Params {
                #fields
            }

            impl Default for Params {
                fn default() -> Self {
                    Self::DEFAULT
                }
            }

            fn in_range(values: &[R], lo: R, hi: R) -> bool {
                values.iter().all(|v| v.is_finite() && *v >= lo && *v <= hi)
            }

            impl Params {
                /// The spec's default values.
                pub const DEFAULT: Params = Params { #defaults };

                /// Every value zero (not a valid parameter set in general): the
                /// state of a new solver, so that it is all zero bits and a
                /// `static` solver lives in `.bss`, not `.data`.
                pub const ZERO: Params = Params { #zeros };

                /// Checks every value is finite and within its declared range;
                /// the error is the index of the first parameter that is not.
                pub fn check(&self) -> Result<(), usize> {
                    #checks
                    Ok(())
                }

                /// The values of parameter `index` (declaration order), stage-major.
                pub fn values(&self, index: usize) -> Option<&[R]> {
                    Some(match index {
                        #get_arms
                        _ => return None,
                    })
                }

                /// Sets parameter `index` from `values` (stage-major); false when
                /// the index or the number of values is wrong.
                pub fn set(&mut self, index: usize, values: &[R]) -> bool {
                    let Some(dst) = self.slot(index) else {
                        return false;
                    };
                    if dst.len() != values.len() {
                        return false;
                    }
                    for (d, v) in dst.iter_mut().zip(values) {
                        *d = *v;
                    }
                    true
                }

                /// [`Params::set`] from f64 values, rounded to the solver's scalar type.
                pub fn set_f64(&mut self, index: usize, values: &[f64]) -> bool {
                    let Some(dst) = self.slot(index) else {
                        return false;
                    };
                    if dst.len() != values.len() {
                        return false;
                    }
                    for (d, v) in dst.iter_mut().zip(values) {
                        *d = *v as R;
                    }
                    true
                }

                fn slot(&mut self, index: usize) -> Option<&mut [R]> {
                    Some(match index {
                        #set_arms
                        _ => return None,
                    })
                }
            }
        }
    }

    fn add(&self, tables: &mut Tables, arr: &TokenStream, c: &Coef, op: TokenStream) -> TokenStream {
        let target = tables.target(&c.targets);
        let v = self.ex.emit(&c.value);
        quote! {
            if let Some(e) = #arr.get_mut(#target) {
                *e #op #v;
            }
        }
    }

    /// `eval.rs`.
    pub fn eval(&self) -> TokenStream {
        let mut tables = Tables { items: Vec::new() };
        let mut body = TokenStream::new();
        let a = quote!(a);
        let b = quote!(b);
        let q = quote!(q);
        for ce in &self.prog.constraints {
            let mut inner = TokenStream::new();
            for coef in &ce.a {
                inner.extend(self.add(&mut tables, &a, coef, quote!(+=)));
            }
            for coef in &ce.b {
                inner.extend(self.add(&mut tables, &b, coef, quote!(=)));
            }
            body.extend(stage_loop(&ce.stages, inner));
        }
        for oe in &self.prog.objective {
            let mut inner = TokenStream::new();
            for coef in &oe.linear {
                inner.extend(self.add(&mut tables, &q, coef, quote!(-=)));
            }
            for row in &oe.squares {
                let names: Vec<_> = (0..row.coefs.len()).map(|i| format_ident!("c{}", i)).collect();
                let vals = row.coefs.iter().map(|c| self.ex.emit(&c.value));
                let f = self.ex.emit(&row.f);
                let mut stmts = quote! {
                    #(let #names = #vals;)*
                    let f = #f;
                };
                for (ci, c) in row.coefs.iter().enumerate() {
                    let target = tables.target(&c.targets);
                    let n = &names[ci];
                    stmts.extend(quote! {
                        if let Some(e) = q.get_mut(#target) {
                            *e += -2.0 * f * #n;
                        }
                    });
                }
                for pair in &row.pairs {
                    let target = tables.target(&pair.targets);
                    let (x, y) = (&names[pair.i], &names[pair.j]);
                    stmts.extend(quote! {
                        if let Some(e) = pm.get_mut(#target) {
                            *e += 2.0 * #x * #y;
                        }
                    });
                }
                inner.extend(quote!({ #stmts }));
            }
            body.extend(stage_loop(&oe.stages, inner));
        }
        let tables = tables.items;
        quote! {
            //! Coefficients of P, q, A and b from the parameters.
            #![allow(unused_variables, unused_parens, clippy::unnecessary_cast, clippy::identity_op, clippy::erasing_op)]
            use super::R;
            use super::params::Params;
            use super::{N, M, NA, NP};

            /// The index of a per-stage parameter value, if the stage is not negative.
            fn stage_index(s: i64) -> Option<usize> {
                usize::try_from(s).ok()
            }

            /// x^n by repeated squaring (as LLVM's `powi`).
            fn powi(mut a: R, n: i32) -> R {
                let recip = n < 0;
                let mut e = n.unsigned_abs();
                let mut r: R = 1.0;
                loop {
                    if e & 1 == 1 {
                        r *= a;
                    }
                    e /= 2;
                    if e == 0 {
                        break;
                    }
                    a *= a;
                }
                if recip { 1.0 / r } else { r }
            }

            #(#tables)*

            /// Evaluates every coefficient for `p`.
            pub(super) fn evaluate(p: &Params, pm: &mut [R; NP], q: &mut [R; N], a: &mut [R; NA], b: &mut [R; M]) {
                pm.fill(0.0);
                q.fill(0.0);
                a.fill(0.0);
                b.fill(0.0);
                #body
            }
        }
    }

    /// `structure.rs`.
    pub fn structure(&self) -> TokenStream {
        let prog = self.prog;
        let sym = &self.kkt.symbolic;
        let n = self.kkt.n;
        let cones = prog.cones.iter().map(|c| {
            let kind = match c.kind {
                ConeKind::Zero => quote!(ConeKind::Zero),
                ConeKind::Nonneg => quote!(ConeKind::Nonneg),
                ConeKind::Soc => quote!(ConeKind::Soc),
            };
            let (o, d) = (
                Literal::u32_unsuffixed(c.offset as u32),
                // `generate` refuses a cone above u16::MAX rows
                Literal::u16_unsuffixed(c.dim as u16),
            );
            quote!(Cone { kind: #kind, offset: #o, dim: #d })
        });
        let nc = idx(prog.cones.len());
        let pos = |i: usize, j: usize| sym.position(i, j).unwrap_or(usize::MAX);
        let p_row = u32s(prog.p_entries.iter().map(|e| e.0));
        let p_col = u32s(prog.p_entries.iter().map(|e| e.1));
        let diag = u32s((0..self.kkt.dim()).map(|j| pos(j, j)));
        let p_pos = u32s(prog.p_entries.iter().map(|&(r, c)| pos(r, c)));
        let mut soc = Vec::new();
        for c in prog.cones.iter().filter(|c| c.kind == ConeKind::Soc) {
            for i in 0..c.dim {
                for j in i + 1..c.dim {
                    soc.push(pos(n + c.offset + i, n + c.offset + j));
                }
            }
        }
        let ns = idx(soc.len());
        let soc_pos = u32s(soc);
        let groups = cone_groups(&prog.cones);
        // an f32 solver solves one vector at a time in the f64 vector at the
        // end of its factor storage: it has no use for the two-vector solve
        let solve2 = match self.t.options.scalar {
            Scalar::F64 => quote!(Some(super::kkt::solve2)),
            Scalar::F32 => quote!(None),
        };
        quote! {
            //! The fixed structure: pattern of P and A, cones, KKT layout.
            use super::{D, M, N, NA, NP, R};
            use crate::ipm::{AKernels, Cone, ConeGroups, ConeKind, KktLayout, Structure};

            static CONES: [Cone; #nc] = [#(#cones),*];
            static P_ROW: [u32; NP] = [#(#p_row),*];
            static P_COL: [u32; NP] = [#(#p_col),*];
            static DIAG: [u32; D] = [#(#diag),*];
            static P_POS: [u32; NP] = [#(#p_pos),*];
            static SOC_POS: [u32; #ns] = [#(#soc_pos),*];
            #groups

            /// Everything the spec fixes.
            pub(crate) static STRUCTURE: Structure<R> = Structure {
                n: N,
                m: M,
                cones: &CONES,
                p_row: &P_ROW,
                p_col: &P_COL,
                // the kernels have A's pattern as constants
                a_row: &[],
                a_col: &[],
                a_products: Some(AKernels {
                    nnz: NA,
                    both: [super::products::a_both::<false>, super::products::a_both::<true>],
                    scale_norms: [super::products::a_scale_norms::<false>, super::products::a_scale_norms::<true>],
                    scale_rows: super::products::a_scale_rows,
                    scatter: super::products::a_scatter,
                }),
                cone_groups: CONE_GROUPS,
                kkt: KktLayout {
                    diag: &DIAG,
                    p_pos: &P_POS,
                    // `a_products.scatter` stores A
                    a_pos: &[],
                    soc_pos: &SOC_POS,
                    factor: super::kkt::factor,
                    solve: super::kkt::solve,
                    solve2: #solve2,
                    regularize: Some(super::products::regularize),
                },
            };
        }
    }

    /// `SETTINGS`: the runtime's defaults for the scalar with the spec's
    /// `[options]` tolerances and iteration limit.
    fn settings(&self) -> TokenStream {
        let o = &self.t.options;
        let mut fields = TokenStream::new();
        let mut set = Vec::new();
        for (name, v) in [
            ("tol_gap_abs", o.tol_gap_abs),
            ("tol_gap_rel", o.tol_gap_rel),
            ("tol_feas", o.tol_feas),
        ] {
            if let Some(v) = v {
                let field = format_ident!("{name}");
                let lit = float(v);
                fields.extend(quote!(#field: #lit,));
                set.push(format!("`{name} = {v:e}`"));
            }
        }
        if let Some(m) = o.max_iter {
            let lit = Literal::u32_unsuffixed(m);
            fields.extend(quote!(max_iter: #lit,));
            set.push(format!("`max_iter = {m}`"));
        }
        let text = if set.is_empty() {
            "This spec's default settings: the runtime's for `R` (`Settings::<R>::new`); the spec's `[options]` set none of them.".to_owned()
        } else {
            format!(
                "This spec's default settings: the runtime's for `R` (`Settings::<R>::new`) with the spec's `[options]`: {}.",
                set.join(", ")
            )
        };
        let docs = doc(&text);
        if fields.is_empty() {
            quote! {
                #docs
                pub const SETTINGS: Settings<R> = Settings::<R>::new();
            }
        } else {
            quote! {
                #docs
                pub const SETTINGS: Settings<R> = Settings { #fields ..Settings::<R>::new() };
            }
        }
    }

    /// `mod.rs`.
    pub fn solver(&self, strategy: &str) -> TokenStream {
        let t = self.t;
        let r = self.scalar();
        let (n, m, d) = (idx(self.prog.n), idx(self.prog.m), idx(self.kkt.dim()));
        // the factor storage ends with one KKT vector in the factor's
        // precision: a refinement's correction, and where an f32 solver's
        // solves run (`ipm::Workspace::factor`)
        let f = idx(self.schedule.factor_len + self.kkt.dim());
        // as `cone_groups` counts them: a one-row cone is nonnegative
        let socs = idx(self
            .prog
            .cones
            .iter()
            .filter(|c| c.kind == ConeKind::Soc && c.dim > 1)
            .count());
        let na = idx(self.prog.a_entries.len());
        let np = idx(self.prog.p_entries.len());
        let mut accessors = TokenStream::new();
        let mut bases = TokenStream::new();
        let mut var_arms = TokenStream::new();
        for (vi, v) in t.vars.iter().enumerate() {
            let name = format_ident!("{}", v.name);
            let table = format_ident!("BASE_{}", v.name.to_uppercase());
            let cols = u32s(t.layout.base[vi].iter().copied());
            let len = idx(cols.len());
            let first = Literal::i64_unsuffixed(v.stages.first);
            let dim = idx(v.dim);
            bases.extend(quote!(static #table: [u32; #len] = [#(#cols),*];));
            let vi_l = idx(vi);
            var_arms.extend(quote! {
                #vi_l => (&#table[..], #first, #dim),
            });
            let mut text = v.doc.clone().unwrap_or_else(|| format!("Variable `{}`", v.name));
            if let Some(u) = &v.unit {
                text.push_str(&format!(" [{u}]"));
            }
            text.push_str(&format!(" at stage `k` ({}), or `None` outside them.", v.stages));
            let docs = doc(&text);
            let comps: Vec<_> = (0..v.dim).map(idx).collect();
            let (ret, val) = if v.dim == 1 {
                (quote!(R), quote!(self.ws.x.get(base).copied()?))
            } else {
                (quote!([R; #dim]), quote!([#(self.ws.x.get(base + #comps).copied()?),*]))
            };
            accessors.extend(quote! {
                #docs
                pub fn #name(&self, k: usize) -> Option<#ret> {
                    let s = k.checked_sub(#first as usize)?;
                    let base = *#table.get(s)? as usize;
                    Some(#val)
                }
            });
        }
        for o in &t.outputs {
            let name = format_ident!("{}", o.name);
            let vals: Vec<TokenStream> = o.exprs.iter().map(|e| self.ex.emit(e)).collect();
            let (ret, val) = if vals.len() == 1 {
                let v = &vals[0];
                (quote!(R), quote!(#v))
            } else {
                let len = idx(vals.len());
                (quote!([R; #len]), quote!([#(#vals),*]))
            };
            let mut text = o.doc.clone().unwrap_or_else(|| format!("Output `{}`", o.name));
            if let Some(u) = &o.unit {
                text.push_str(&format!(" [{u}]"));
            }
            match o.stages {
                Some(s) => {
                    text.push_str(&format!(
                        " at stage `k` ({s}) of the last solve, or `None` outside them."
                    ));
                    let docs = doc(&text);
                    let (lo, hi) = (Literal::i64_unsuffixed(s.first), Literal::i64_unsuffixed(s.last));
                    accessors.extend(quote! {
                        #docs
                        pub fn #name(&self, k: usize) -> Option<#ret> {
                            let k = i64::try_from(k).ok()?;
                            if k < #lo || k > #hi {
                                return None;
                            }
                            let (p, x) = (&self.params, &self.ws.x);
                            Some(#val)
                        }
                    });
                }
                None => {
                    text.push_str(" of the last solve.");
                    let docs = doc(&text);
                    accessors.extend(quote! {
                        #docs
                        pub fn #name(&self) -> #ret {
                            let (p, x, k) = (&self.params, &self.ws.x, 0i64);
                            #val
                        }
                    });
                }
            }
        }
        let name = &t.name;
        let mut text = format!(
            "The `{name}` solver, generated from `spec/{name}.toml`.\n\n{} variables, {} constraint rows, KKT dimension {}, {} entries in L, `{strategy}` unrolling.",
            self.prog.n,
            self.prog.m,
            self.kkt.dim(),
            self.kkt.symbolic.nnz_l()
        );
        if let Some(d) = &t.doc {
            text = format!("{d}\n\n{text}");
        }
        let docs = inner_doc(&text);
        let settings = self.settings();
        quote! {
            #docs
            #![allow(non_snake_case, unused_parens, unused_variables, clippy::unnecessary_cast, clippy::excessive_precision, clippy::unreadable_literal, clippy::too_many_lines, clippy::identity_op, clippy::erasing_op, clippy::double_parens, clippy::needless_question_mark, clippy::manual_range_contains, clippy::assign_op_pattern, clippy::too_many_arguments)]

            mod eval;
            mod kkt;
            mod products;
            mod params;
            pub(crate) mod structure;
            #[cfg(feature = "capi")]
            pub mod capi;

            pub use params::{NAMES, Params};

            use crate::ipm::{self, Data, Info, Settings, Status, Workspace};

            /// The scalar type of this solver.
            pub type R = #r;
            /// The scalar of its KKT factorisation and triangular solves:
            /// f64 whatever `R` is (`ipm::Float::Wide`).
            pub type RF = <R as ipm::Float>::Wide;
            /// Variables.
            pub const N: usize = #n;
            /// Constraint rows.
            pub const M: usize = #m;
            /// KKT dimension.
            pub const D: usize = #d;
            /// Factor storage: the factor's entries, then one KKT vector.
            pub const F: usize = #f;
            /// Second-order cones.
            pub const S: usize = #socs;
            /// Stored entries of A.
            pub const NA: usize = #na;
            /// Stored entries of P.
            pub const NP: usize = #np;
            /// The spec's name.
            pub const NAME: &str = #name;

            #settings

            #bases

            /// (column table, first stage, dimension) of variable `var`.
            fn var_table(var: usize) -> Option<(&'static [u32], i64, usize)> {
                Some(match var {
                    #var_arms
                    _ => return None,
                })
            }

            /// Component `comp` of variable `var` at `stage` in `x`, NaN if there is none.
            #[allow(dead_code)]
            fn var_value(x: &[R; N], var: usize, stage: i64, comp: usize) -> R {
                let Some((table, first, dim)) = var_table(var) else {
                    return R::NAN;
                };
                let col = usize::try_from(stage - first).ok().and_then(|s| table.get(s)).map(|&b| b as usize + comp);
                match col {
                    Some(c) if comp < dim => x.get(c).copied().unwrap_or(R::NAN),
                    _ => R::NAN,
                }
            }

            #[allow(dead_code)]
            fn sq(v: R) -> R {
                v * v
            }

            /// A fixed-size solver: all storage inside, no heap. `new` is
            /// `const`, so a solver can live in a `static`.
            pub struct Solver {
                ws: Workspace<R, N, M, D, F, S>,
                pm: [R; NP],
                q: [R; N],
                a: [R; NA],
                b: [R; M],
                params: Params,
            }

            impl Default for Solver {
                fn default() -> Self {
                    Self::new()
                }
            }

            impl Solver {
                /// A solver with zeroed storage.
                pub const fn new() -> Self {
                    Self {
                        ws: Workspace::new(),
                        pm: [0.0; NP],
                        q: [0.0; N],
                        a: [0.0; NA],
                        b: [0.0; M],
                        params: Params::ZERO,
                    }
                }

                /// Solves the problem for `params`. A parameter that is NaN,
                /// infinite or outside its declared range, or a coefficient that
                /// evaluates to NaN or infinity, gives `InvalidParameters`.
                pub fn solve(&mut self, params: &Params, settings: &Settings<R>) -> Info<R> {
                    self.solve_with(&structure::STRUCTURE, params, settings)
                }

                /// [`Solver::solve`] on the structure `st`, which must be this
                /// spec's up to its kernels (the crate's tests swap them).
                pub(crate) fn solve_with(&mut self, st: &ipm::Structure<R>, params: &Params, settings: &Settings<R>) -> Info<R> {
                    self.params = *params;
                    if params.check().is_err() {
                        return Info::new(Status::InvalidParameters);
                    }
                    eval::evaluate(params, &mut self.pm, &mut self.q, &mut self.a, &mut self.b);
                    let finite = self.pm.iter().chain(&self.q).chain(&self.a).chain(&self.b).all(|v| v.is_finite());
                    if !finite {
                        return Info::new(Status::InvalidParameters);
                    }
                    let data = Data {
                        p: &mut self.pm,
                        q: &mut self.q,
                        a: &mut self.a,
                        b: &mut self.b,
                    };
                    ipm::solve(st, data, &mut self.ws, settings)
                }

                /// The primal solution x of the last solve, in column order.
                pub fn primal(&self) -> &[R; N] {
                    &self.ws.x
                }

                /// The slacks s of the last solve, in row order.
                pub fn slacks(&self) -> &[R; M] {
                    &self.ws.s
                }

                /// The duals z of the last solve, in row order.
                pub fn duals(&self) -> &[R; M] {
                    &self.ws.z
                }

                #accessors
            }

            #[cfg(feature = "std")]
            impl crate::dynamic::DynSolver for Solver {
                fn name(&self) -> &'static str {
                    NAME
                }
                fn dims(&self) -> (usize, usize) {
                    (N, M)
                }
                fn solve_dyn(&mut self, params: &[&[f64]], settings: &Settings<f64>) -> Info<f64> {
                    let mut p = Params::DEFAULT;
                    for (i, v) in params.iter().enumerate() {
                        if !p.set_f64(i, v) {
                            return Info::new(Status::InvalidParameters);
                        }
                    }
                    crate::dynamic::info_to_f64(&self.solve(&p, &crate::dynamic::settings_from_f64(settings)))
                }
                fn primal_f64(&self) -> std::vec::Vec<f64> {
                    self.ws.x.iter().map(|&v| v as f64).collect()
                }
                fn slacks_f64(&self) -> std::vec::Vec<f64> {
                    self.ws.s.iter().map(|&v| v as f64).collect()
                }
                fn duals_f64(&self) -> std::vec::Vec<f64> {
                    self.ws.z.iter().map(|&v| v as f64).collect()
                }
            }
        }
    }
}
