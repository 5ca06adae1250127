//! Coefficient expressions as Rust code.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::expr::ast::BinOp;
use crate::expr::sym::{Func, Sym, SymKind};
use crate::template::{ProblemTemplate, Scalar};

/// Emits expressions of one template for one scalar type.
pub struct ExprEmitter<'a> {
    /// The template.
    pub t: &'a ProblemTemplate,
    /// f64 or f32.
    pub scalar: Scalar,
}

/// A float literal of the solver's scalar type (typed by inference).
pub fn float(v: f64) -> TokenStream {
    if v.is_nan() {
        quote!(R::NAN)
    } else if v.is_infinite() {
        if v > 0.0 {
            quote!(R::INFINITY)
        } else {
            quote!(R::NEG_INFINITY)
        }
    } else if v < 0.0 || (v == 0.0 && v.is_sign_negative()) {
        let l = Literal::f64_unsuffixed(-v);
        quote!((-#l))
    } else {
        let l = Literal::f64_unsuffixed(v);
        quote!(#l)
    }
}

/// An index literal.
pub fn idx(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

impl ExprEmitter<'_> {
    fn libm(&self, f64_name: &str, f32_name: &str) -> TokenStream {
        let name = match self.scalar {
            Scalar::F64 => format_ident!("{}", f64_name),
            Scalar::F32 => format_ident!("{}", f32_name),
        };
        quote!(libm::#name)
    }

    /// The value of `s`, with `p: &Params` and `k: i64` in scope (and `x`,
    /// the primal solution, for outputs).
    pub fn emit(&self, s: &Sym) -> TokenStream {
        match &s.kind {
            SymKind::Num(v) => float(*v),
            SymKind::K => quote!((k as R)),
            SymKind::Param { param, comp, stage } => {
                let d = &self.t.params[*param];
                let field = format_ident!("{}", d.name);
                let c = idx(*comp);
                let scalar_field = d.dim == 1 && !d.is_vector;
                match (stage, d.stages) {
                    (Some(st), Some(range)) => {
                        let at = if scalar_field { quote!(*v) } else { quote!(v[#c]) };
                        if st.from_k {
                            let off = st.offset - range.first;
                            let o = Literal::i64_unsuffixed(off);
                            quote!(stage_index(k + #o).and_then(|i| p.#field.get(i)).map_or(R::NAN, |v| #at))
                        } else {
                            let i = idx(usize::try_from(st.offset - range.first).unwrap_or(usize::MAX));
                            if scalar_field {
                                quote!(p.#field[#i])
                            } else {
                                quote!(p.#field[#i][#c])
                            }
                        }
                    }
                    _ => {
                        if scalar_field {
                            quote!(p.#field)
                        } else {
                            quote!(p.#field[#c])
                        }
                    }
                }
            }
            SymKind::Var(v) => {
                let var = idx(v.var);
                let c = idx(v.comp);
                if v.stage.from_k {
                    let o = Literal::i64_unsuffixed(v.stage.offset);
                    quote!(var_value(x, #var, k + #o, #c))
                } else {
                    let st = Literal::i64_unsuffixed(v.stage.offset);
                    quote!(var_value(x, #var, #st, #c))
                }
            }
            SymKind::Neg(a) => {
                let a = self.emit(a);
                quote!((-#a))
            }
            SymKind::Bin(op, a, b) => {
                let x = self.emit(a);
                if *op == BinOp::Pow
                    && let Some(e) = b.as_num()
                    && e.fract() == 0.0
                    && e.abs() <= 64.0
                {
                    let n = Literal::i32_unsuffixed(e as i32);
                    return quote!(powi(#x, #n));
                }
                let y = self.emit(b);
                match op {
                    BinOp::Add => quote!((#x + #y)),
                    BinOp::Sub => quote!((#x - #y)),
                    BinOp::Mul => quote!((#x * #y)),
                    BinOp::Div => quote!((#x / #y)),
                    BinOp::Pow => {
                        let f = self.libm("pow", "powf");
                        quote!(#f(#x, #y))
                    }
                }
            }
            SymKind::Call(f, args) => {
                let a: Vec<TokenStream> = args.iter().map(|a| self.emit(a)).collect();
                let one = |n64: &str, n32: &str| {
                    let f = self.libm(n64, n32);
                    let x = a.first().cloned().unwrap_or_else(|| quote!(R::NAN));
                    quote!(#f(#x))
                };
                match f {
                    Func::Exp => one("exp", "expf"),
                    Func::Ln => one("log", "logf"),
                    Func::Sqrt => one("sqrt", "sqrtf"),
                    Func::Sin => one("sin", "sinf"),
                    Func::Cos => one("cos", "cosf"),
                    Func::Tan => one("tan", "tanf"),
                    Func::Abs => one("fabs", "fabsf"),
                    Func::Min => quote!(R::INFINITY #(.min(#a))*),
                    Func::Max => quote!(R::NEG_INFINITY #(.max(#a))*),
                    Func::Norm => {
                        let f = self.libm("sqrt", "sqrtf");
                        quote!(#f(0.0 #(+ sq(#a))*))
                    }
                }
            }
        }
    }
}
