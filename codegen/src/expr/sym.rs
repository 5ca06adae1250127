//! Resolved scalar expressions: what the lowering of the syntax tree gives.
//!
//! A [`Sym`] is one scalar: a tree over numbers, the stage index `k`,
//! parameter components and (in outputs and before linearisation) variable
//! components. Coefficients of the conic problem are `Sym`s without
//! variables, evaluated once per parameter set and stage.

use super::ast::BinOp;
use crate::diag::Span;

/// A stage index: `k + offset` when `from_k`, else the absolute `offset`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct StageRef {
    /// Whether the stage is relative to the constraint's `k`.
    pub from_k: bool,
    /// The offset from `k`, or the absolute stage.
    pub offset: i64,
}

impl StageRef {
    /// The stage for constraint instance `k`.
    pub fn at(self, k: i64) -> i64 {
        if self.from_k {
            k.saturating_add(self.offset)
        } else {
            self.offset
        }
    }
}

/// One component of a variable at one stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VarRef {
    /// Index of the variable in the spec's declaration order.
    pub var: usize,
    /// Which stage.
    pub stage: StageRef,
    /// Which component.
    pub comp: usize,
}

/// Built-in scalar functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// e^x
    Exp,
    /// natural logarithm
    Ln,
    /// square root
    Sqrt,
    /// sine (radians)
    Sin,
    /// cosine (radians)
    Cos,
    /// tangent (radians)
    Tan,
    /// absolute value
    Abs,
    /// smallest argument
    Min,
    /// largest argument
    Max,
    /// Euclidean norm of the arguments (outputs only)
    Norm,
}

impl Func {
    /// Looks a function up by its spec name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "exp" => Self::Exp,
            "ln" => Self::Ln,
            "sqrt" => Self::Sqrt,
            "sin" => Self::Sin,
            "cos" => Self::Cos,
            "tan" => Self::Tan,
            "abs" => Self::Abs,
            "min" => Self::Min,
            "max" => Self::Max,
            "norm" => Self::Norm,
            _ => return None,
        })
    }

    /// Applies the function.
    pub fn apply(self, args: &[f64]) -> f64 {
        let a = args.first().copied().unwrap_or(f64::NAN);
        match self {
            Self::Exp => a.exp(),
            Self::Ln => a.ln(),
            Self::Sqrt => a.sqrt(),
            Self::Sin => a.sin(),
            Self::Cos => a.cos(),
            Self::Tan => a.tan(),
            Self::Abs => a.abs(),
            Self::Min => args.iter().copied().fold(f64::INFINITY, f64::min),
            Self::Max => args.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Self::Norm => args.iter().map(|x| x * x).sum::<f64>().sqrt(),
        }
    }
}

/// A scalar expression with the span it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Sym {
    /// What it is.
    pub kind: SymKind,
    /// Where in the spec it came from.
    pub span: Span,
}

/// The kinds of scalar expressions.
#[derive(Clone, Debug, PartialEq)]
pub enum SymKind {
    /// A constant.
    Num(f64),
    /// The stage index of the constraint instance.
    K,
    /// One component of a parameter, at a stage for per-stage parameters.
    Param {
        /// Index of the parameter in declaration order.
        param: usize,
        /// Component.
        comp: usize,
        /// Stage, for per-stage parameters.
        stage: Option<StageRef>,
    },
    /// One component of a variable.
    Var(VarRef),
    /// Negation.
    Neg(Box<Sym>),
    /// A binary operation.
    Bin(BinOp, Box<Sym>, Box<Sym>),
    /// A function call.
    Call(Func, Vec<Sym>),
}

/// What an expression needs to be evaluated.
pub trait Env {
    /// Component `comp` of parameter `param` (at `stage` for per-stage ones).
    fn param(&self, param: usize, comp: usize, stage: Option<i64>) -> f64;
    /// Component `comp` of variable `var` at `stage` (outputs only).
    fn var(&self, var: usize, stage: i64, comp: usize) -> f64;
}

impl Sym {
    /// A constant.
    pub fn num(v: f64, span: Span) -> Self {
        Self {
            kind: SymKind::Num(v),
            span,
        }
    }

    /// The constant value, if the expression is a literal number.
    pub fn as_num(&self) -> Option<f64> {
        match self.kind {
            SymKind::Num(v) => Some(v),
            _ => None,
        }
    }

    /// Whether any variable occurs in the expression.
    pub fn has_var(&self) -> bool {
        match &self.kind {
            SymKind::Var(_) => true,
            SymKind::Num(_) | SymKind::K | SymKind::Param { .. } => false,
            SymKind::Neg(a) => a.has_var(),
            SymKind::Bin(_, a, b) => a.has_var() || b.has_var(),
            SymKind::Call(_, args) => args.iter().any(Sym::has_var),
        }
    }

    /// Whether the value depends on the stage index `k`: `k` itself, or a
    /// variable or per-stage parameter indexed relative to `k`.
    pub fn mentions_k(&self) -> bool {
        match &self.kind {
            SymKind::K => true,
            SymKind::Var(v) => v.stage.from_k,
            SymKind::Param { stage, .. } => stage.is_some_and(|s| s.from_k),
            SymKind::Num(_) => false,
            SymKind::Neg(a) => a.mentions_k(),
            SymKind::Bin(_, a, b) => a.mentions_k() || b.mentions_k(),
            SymKind::Call(_, args) => args.iter().any(Sym::mentions_k),
        }
    }

    /// Negation, folded for constants.
    pub fn negate(self) -> Self {
        match self.kind {
            SymKind::Num(v) => Self::num(if v == 0.0 { 0.0 } else { -v }, self.span),
            SymKind::Neg(inner) => *inner,
            _ => {
                let span = self.span.clone();
                Self {
                    kind: SymKind::Neg(Box::new(self)),
                    span,
                }
            }
        }
    }

    /// A binary operation, folded when both sides are constants and for the
    /// identities `0 + x`, `1 * x`, `0 * x`, `x / 1`.
    pub fn bin(op: BinOp, a: Self, b: Self) -> Self {
        let span = a.span.start.min(b.span.start)..a.span.end.max(b.span.end);
        match (op, a.as_num(), b.as_num()) {
            (_, Some(x), Some(y)) => Self::num(fold(op, x, y), span),
            (BinOp::Add, Some(0.0), None) => b,
            (BinOp::Add | BinOp::Sub, None, Some(0.0)) => a,
            (BinOp::Sub, Some(0.0), None) => b.negate(),
            (BinOp::Mul, Some(1.0), None) => b,
            (BinOp::Mul | BinOp::Div, None, Some(1.0)) => a,
            (BinOp::Mul, Some(z), None) | (BinOp::Mul, None, Some(z)) if z == 0.0 && !a.has_var() && !b.has_var() => {
                Self::num(0.0, span)
            }
            (BinOp::Mul, Some(-1.0), None) => b.negate(),
            _ => Self {
                kind: SymKind::Bin(op, Box::new(a), Box::new(b)),
                span,
            },
        }
    }

    /// Evaluates the expression for stage index `k`.
    pub fn eval(&self, env: &dyn Env, k: i64) -> f64 {
        match &self.kind {
            SymKind::Num(v) => *v,
            SymKind::K => k as f64,
            SymKind::Param { param, comp, stage } => env.param(*param, *comp, stage.map(|s| s.at(k))),
            SymKind::Var(v) => env.var(v.var, v.stage.at(k), v.comp),
            SymKind::Neg(a) => -a.eval(env, k),
            SymKind::Bin(op, a, b) => fold(*op, a.eval(env, k), b.eval(env, k)),
            SymKind::Call(f, args) => {
                let vals: Vec<f64> = args.iter().map(|a| a.eval(env, k)).collect();
                f.apply(&vals)
            }
        }
    }
}

fn fold(op: BinOp, x: f64, y: f64) -> f64 {
    match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div => x / y,
        BinOp::Pow => {
            if y.fract() == 0.0 && y.abs() <= 64.0 {
                x.powi(y as i32)
            } else {
                x.powf(y)
            }
        }
    }
}

/// An affine form Σ coefficient·variable + constant, coefficients free of
/// variables. Terms are sorted by variable and never repeat one.
#[derive(Clone, Debug, PartialEq)]
pub struct Lin {
    /// (variable component, coefficient) pairs.
    pub terms: Vec<(VarRef, Sym)>,
    /// The constant part.
    pub constant: Sym,
}

/// Why an expression is not affine in the variables.
#[derive(Clone, Debug, PartialEq)]
pub struct NotAffine {
    /// The offending sub-expression.
    pub span: Span,
    /// What is wrong with it.
    pub reason: String,
}

impl Lin {
    fn constant(c: Sym) -> Self {
        Self {
            terms: Vec::new(),
            constant: c,
        }
    }

    fn combine(self, other: Self, op: BinOp) -> Self {
        debug_assert!(matches!(op, BinOp::Add | BinOp::Sub));
        let mut terms = self.terms;
        for (v, c) in other.terms {
            match terms.binary_search_by(|(w, _)| w.cmp(&v)) {
                Ok(i) => {
                    let prev = std::mem::replace(&mut terms[i].1, Sym::num(0.0, 0..0));
                    terms[i].1 = Sym::bin(op, prev, c);
                }
                Err(i) => {
                    let c = if op == BinOp::Sub { c.negate() } else { c };
                    terms.insert(i, (v, c));
                }
            }
        }
        terms.retain(|(_, c)| c.as_num() != Some(0.0));
        Self {
            terms,
            constant: Sym::bin(op, self.constant, other.constant),
        }
    }

    fn scale(self, s: &Sym, op: BinOp) -> Self {
        Self {
            terms: self
                .terms
                .into_iter()
                .map(|(v, c)| (v, Sym::bin(op, c, s.clone())))
                .filter(|(_, c)| c.as_num() != Some(0.0))
                .collect(),
            constant: Sym::bin(op, self.constant, s.clone()),
        }
    }

    /// Splits `sym` into its affine form, or says which part is not affine.
    pub fn of(sym: &Sym) -> Result<Self, NotAffine> {
        if !sym.has_var() {
            return Ok(Self::constant(sym.clone()));
        }
        match &sym.kind {
            SymKind::Var(v) => Ok(Self {
                terms: vec![(*v, Sym::num(1.0, sym.span.clone()))],
                constant: Sym::num(0.0, sym.span.clone()),
            }),
            SymKind::Neg(a) => Ok(Self::of(a)?.scale(&Sym::num(-1.0, sym.span.clone()), BinOp::Mul)),
            SymKind::Bin(op @ (BinOp::Add | BinOp::Sub), a, b) => Ok(Self::of(a)?.combine(Self::of(b)?, *op)),
            SymKind::Bin(BinOp::Mul, a, b) => match (a.has_var(), b.has_var()) {
                (true, true) => Err(NotAffine {
                    span: sym.span.clone(),
                    reason: "a product of two expressions that both contain variables is not affine".into(),
                }),
                (true, false) => Ok(Self::of(a)?.scale(b, BinOp::Mul)),
                _ => Ok(Self::of(b)?.scale(a, BinOp::Mul)),
            },
            SymKind::Bin(BinOp::Div, a, b) => {
                if b.has_var() {
                    Err(NotAffine {
                        span: b.span.clone(),
                        reason: "dividing by an expression that contains a variable is not affine".into(),
                    })
                } else {
                    Ok(Self::of(a)?.scale(b, BinOp::Div))
                }
            }
            SymKind::Bin(BinOp::Pow, a, b) => {
                if b.as_num() == Some(1.0) {
                    Self::of(a)
                } else {
                    Err(NotAffine {
                        span: sym.span.clone(),
                        reason: "a power of an expression that contains a variable is not affine".into(),
                    })
                }
            }
            SymKind::Call(f, _) => Err(NotAffine {
                span: sym.span.clone(),
                reason: format!(
                    "`{}` of an expression that contains a variable is not affine",
                    format!("{f:?}").to_lowercase()
                ),
            }),
            SymKind::Num(_) | SymKind::K | SymKind::Param { .. } => Ok(Self::constant(sym.clone())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Vals;
    impl Env for Vals {
        fn param(&self, param: usize, comp: usize, stage: Option<i64>) -> f64 {
            (10 * param + comp) as f64 + stage.unwrap_or(0) as f64 * 100.0
        }
        fn var(&self, var: usize, stage: i64, comp: usize) -> f64 {
            (var + comp) as f64 + stage as f64
        }
    }

    fn p(param: usize) -> Sym {
        Sym {
            kind: SymKind::Param {
                param,
                comp: 0,
                stage: None,
            },
            span: 0..1,
        }
    }

    fn x(var: usize) -> Sym {
        Sym {
            kind: SymKind::Var(VarRef {
                var,
                stage: StageRef {
                    from_k: true,
                    offset: 0,
                },
                comp: 0,
            }),
            span: 2..3,
        }
    }

    #[test]
    fn folding_keeps_values() {
        let e = Sym::bin(BinOp::Add, Sym::num(2.0, 0..1), Sym::num(3.0, 2..3));
        assert_eq!(e.as_num(), Some(5.0));
        assert_eq!(
            Sym::bin(BinOp::Pow, Sym::num(2.0, 0..1), Sym::num(10.0, 0..1)).as_num(),
            Some(1024.0)
        );
        let e = Sym::bin(BinOp::Mul, Sym::num(1.0, 0..1), p(1));
        assert_eq!(e, p(1));
    }

    #[test]
    fn linear_form_merges_repeated_variables() {
        // (p1 * x0 + x0 - 2) / p2  ->  x0 * (p1 + 1)/p2  +  (-2)/p2
        let e = Sym::bin(
            BinOp::Div,
            Sym::bin(
                BinOp::Sub,
                Sym::bin(BinOp::Add, Sym::bin(BinOp::Mul, p(1), x(0)), x(0)),
                Sym::num(2.0, 0..1),
            ),
            p(2),
        );
        let lin = Lin::of(&e).unwrap();
        assert_eq!(lin.terms.len(), 1);
        // p1 = 10, p2 = 20 under `Vals`.
        assert_eq!(lin.terms[0].1.eval(&Vals, 0), 11.0 / 20.0);
        assert_eq!(lin.constant.eval(&Vals, 0), -2.0 / 20.0);
    }

    #[test]
    fn non_affine_terms_are_refused() {
        let e = Sym::bin(BinOp::Mul, x(0), x(1));
        assert!(Lin::of(&e).unwrap_err().reason.contains("product"));
        let e = Sym::bin(BinOp::Div, p(0), x(1));
        assert!(Lin::of(&e).unwrap_err().reason.contains("dividing"));
        let e = Sym {
            kind: SymKind::Call(Func::Exp, vec![x(0)]),
            span: 0..5,
        };
        assert!(Lin::of(&e).unwrap_err().reason.contains("`exp`"));
    }
}
