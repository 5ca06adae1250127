//! Name resolution and shape checking: syntax tree → vectors of [`Sym`].
//!
//! Every value is a vector (a scalar has one component). `+ - * /` and `^`
//! work componentwise, broadcasting a scalar; `[a, b]` concatenates;
//! `x[i]` picks a component; `var[stage]` and per-stage `param[stage]`
//! pick a stage. Functions apply componentwise; `dot(a, b)` and `sum(a)`
//! reduce. `norm(...)` is only meaningful as the small side of a cone and
//! in outputs; the caller handles it.

use super::stages::StageRange;
use crate::diag::{Diagnostic, SourceFile, Span, did_you_mean};
use crate::expr::ast::{BinOp, Node, NodeKind};
use crate::expr::sym::{Func, StageRef, Sym, SymKind, VarRef};
use crate::params::ParamDecl;
use crate::template::VarDecl;

/// The function names the language knows, for suggestions.
pub const FUNCTIONS: &[&str] = &[
    "exp", "ln", "sqrt", "sin", "cos", "tan", "abs", "min", "max", "norm", "dot", "sum",
];

/// Names that cannot be declared.
pub const RESERVED: &[&str] = &["k", "N", "pi"];

/// Everything an expression can refer to, and what it may contain.
#[derive(Clone, Copy)]
pub struct Scope<'a> {
    /// The spec file.
    pub src: &'a SourceFile,
    /// N.
    pub n: i64,
    /// Parameters.
    pub params: &'a [ParamDecl],
    /// Definitions visible here (each may use only those before it).
    pub defs: &'a [(String, Node)],
    /// The names of all definitions of the spec, in order, for messages
    /// about one used before it is defined.
    pub def_names: &'a [String],
    /// Variables.
    pub vars: &'a [VarDecl],
    /// Whether variables may appear (not in definitions).
    pub allow_vars: bool,
    /// The stages `k` runs over, when `k` is available.
    pub k: Option<StageRange>,
    /// Whether stage indices are checked against `k`'s range (off while a
    /// definition is checked on its own: it is checked again where used).
    pub check_stages: bool,
    /// Whether nonlinear functions of variables (and `norm`) are allowed.
    pub nonlinear: bool,
    /// What is being compiled, for messages ("definition `z0`").
    pub what: &'a str,
}

impl Scope<'_> {
    fn err(&self, span: Span, msg: impl Into<String>) -> Diagnostic {
        self.src.error(span, msg)
    }

    fn names(&self) -> impl Iterator<Item = &str> {
        self.params
            .iter()
            .map(|p| p.name.as_str())
            .chain(self.defs.iter().map(|(n, _)| n.as_str()))
            .chain(self.vars.iter().map(|v| v.name.as_str()))
            .chain(RESERVED.iter().copied())
    }

    /// Lowers `node` to its components. A part that folds to a constant
    /// NaN or infinity (`ln(-1)`, `1/0`) is refused where it first appears.
    pub fn lower(&self, node: &Node) -> Result<Vec<Sym>, Diagnostic> {
        let out = self.lower_inner(node)?;
        if let Some(v) = out.iter().filter_map(Sym::as_num).find(|v| !v.is_finite()) {
            let kind = if v.is_nan() { "NaN" } else { "infinite" };
            return Err(self
                .err(node.span.clone(), format!("this evaluates to {kind} in {}", self.what))
                .with_label(kind)
                .with_help("a logarithm or square root of a negative number, a division by zero or an overflow gives NaN or infinity; fix the constants"));
        }
        Ok(out)
    }

    fn lower_inner(&self, node: &Node) -> Result<Vec<Sym>, Diagnostic> {
        let span = node.span.clone();
        match &node.kind {
            NodeKind::Num(v) => Ok(vec![Sym::num(*v, span)]),
            NodeKind::Name(name) => self.name(name, span),
            NodeKind::Neg(a) => Ok(self.lower(a)?.into_iter().map(Sym::negate).collect()),
            NodeKind::Bin(op, a, b) => {
                let (x, y) = (self.lower(a)?, self.lower(b)?);
                self.zip(*op, x, y, a, b)
            }
            NodeKind::Vector(items) => {
                let mut out = Vec::new();
                for i in items {
                    out.extend(self.lower(i)?);
                }
                Ok(out)
            }
            NodeKind::Index(base, index) => self.index(base, index, span),
            NodeKind::Call { name, name_span, args } => self.call(name, name_span.clone(), args, span),
        }
    }

    /// Lowers `node` and requires one component.
    pub fn scalar(&self, node: &Node, role: &str) -> Result<Sym, Diagnostic> {
        let v = self.lower(node)?;
        if v.len() != 1 {
            return Err(self
                .err(
                    node.span.clone(),
                    format!("{role} must be a scalar, but this has {} components", v.len()),
                )
                .with_label("a vector")
                .with_help("pick a component with `[i]` (indices start at 0), or use `sum(...)` / `dot(a, b)`"));
        }
        Ok(v.into_iter().next().unwrap_or_else(|| Sym::num(0.0, node.span.clone())))
    }

    fn name(&self, name: &str, span: Span) -> Result<Vec<Sym>, Diagnostic> {
        match name {
            "k" => {
                return if self.k.is_some() {
                    Ok(vec![Sym { kind: SymKind::K, span }])
                } else {
                    Err(self
                        .err(span, format!("`k` is not defined in {}", self.what))
                        .with_label("no stage index here")
                        .with_help("`k` is the stage index of entries that have `stages = \"...\"`; add a stage range, or use a fixed stage such as `0` or `N`"))
                };
            }
            "N" => return Ok(vec![Sym::num(self.n as f64, span)]),
            "pi" => return Ok(vec![Sym::num(std::f64::consts::PI, span)]),
            _ => {}
        }
        if let Some((pi, p)) = self.params.iter().enumerate().find(|(_, p)| p.name == name) {
            if let Some(st) = p.stages {
                return Err(self
                    .err(span, format!("`{name}` has a value per stage ({st}); pick one"))
                    .with_label("needs a stage index")
                    .with_help(format!("write `{name}[k]` (or a fixed stage such as `{name}[0]`)")));
            }
            return Ok((0..p.dim)
                .map(|comp| Sym {
                    kind: SymKind::Param {
                        param: pi,
                        comp,
                        stage: None,
                    },
                    span: span.clone(),
                })
                .collect());
        }
        if let Some(i) = self.defs.iter().position(|(n, _)| n == name) {
            let what = format!("definition `{name}`");
            let inner = Scope {
                defs: &self.defs[..i],
                allow_vars: false,
                what: &what,
                ..*self
            };
            return inner.lower(&self.defs[i].1);
        }
        if let Some(v) = self.vars.iter().find(|v| v.name == name) {
            return Err(self
                .err(
                    span,
                    format!("`{name}` is a variable over stages {}; pick a stage", v.stages),
                )
                .with_label("needs a stage index")
                .with_help(format!(
                    "write `{name}[k]`, `{name}[k+1]` or a fixed stage such as `{name}[N]`"
                )));
        }
        if let Some(j) = self.def_names.iter().position(|d| d == name) {
            // Declared, but not visible: the definition being lowered is
            // `def_names[defs.len()]`, and later ones are not in scope yet.
            return Err(if j == self.defs.len() {
                self.err(span, format!("{} refers to itself", self.what))
                    .with_label("a recursive definition")
                    .with_help("definitions are expanded where they are used and cannot refer to themselves; write the expression out")
            } else {
                self.err(span, format!("`{name}` is defined after {}", self.what))
                    .with_label("declared further down in [definitions]")
                    .with_help(format!(
                        "move the definition of `{name}` above {}: a definition can use only the definitions before it",
                        self.what
                    ))
            });
        }
        if FUNCTIONS.contains(&name) {
            return Err(self
                .err(span, format!("`{name}` is a function, not a value"))
                .with_label("needs arguments")
                .with_help(format!("call it with its arguments, e.g. `{name}(x)`")));
        }
        let help = did_you_mean(name, self.names())
            .unwrap_or_else(|| "declare it under [parameters], [definitions] or [variables]".to_string());
        Err(self
            .err(span, format!("unknown name `{name}` in {}", self.what))
            .with_label("not a parameter, definition or variable")
            .with_help(help))
    }

    fn zip(&self, op: BinOp, x: Vec<Sym>, y: Vec<Sym>, a: &Node, b: &Node) -> Result<Vec<Sym>, Diagnostic> {
        let n = match (x.len(), y.len()) {
            (l, r) if l == r => l,
            (1, r) => r,
            (l, 1) => l,
            (l, r) => {
                return Err(self
                    .err(
                        a.span.start..b.span.end,
                        format!("dimension mismatch: {l} components against {r}"),
                    )
                    .with_label(format!("left side has {l}, right side has {r}"))
                    .with_help("componentwise operations need equal lengths, or a scalar on one side"));
            }
        };
        Ok((0..n)
            .map(|i| {
                let l = x[if x.len() == 1 { 0 } else { i }].clone();
                let r = y[if y.len() == 1 { 0 } else { i }].clone();
                Sym::bin(op, l, r)
            })
            .collect())
    }

    /// `k`, `k+1`, `k-1`, `3`, `N`, `N-1`: a stage index.
    fn stage_ref(&self, node: &Node) -> Result<StageRef, Diagnostic> {
        let bad = || {
            self.err(
                node.span.clone(),
                "a stage index must be `k`, `k+1`, `k-1`, a number, `N` or `N-1`",
            )
            .with_label("not a stage index")
            .with_help("stage indices are whole numbers; `k` is available in entries with `stages`")
        };
        let sym = self.lower(node)?;
        let [sym] = sym.as_slice() else { return Err(bad()) };
        fn walk(s: &Sym) -> Option<(i64, f64)> {
            match &s.kind {
                SymKind::Num(v) => Some((0, *v)),
                SymKind::K => Some((1, 0.0)),
                SymKind::Neg(a) => walk(a).map(|(k, c)| (-k, -c)),
                SymKind::Bin(BinOp::Add, a, b) => {
                    let (ka, ca) = walk(a)?;
                    let (kb, cb) = walk(b)?;
                    Some((ka + kb, ca + cb))
                }
                SymKind::Bin(BinOp::Sub, a, b) => {
                    let (ka, ca) = walk(a)?;
                    let (kb, cb) = walk(b)?;
                    Some((ka - kb, ca - cb))
                }
                _ => None,
            }
        }
        match walk(sym) {
            Some((kc, c)) if (kc == 0 || kc == 1) && c.fract() == 0.0 => Ok(StageRef {
                from_k: kc == 1,
                offset: c as i64,
            }),
            _ => Err(bad()),
        }
    }

    /// Checks that `stage` lies in `range` for every `k` of the scope.
    fn check_stage(&self, name: &str, stage: StageRef, range: StageRange, span: Span) -> Result<(), Diagnostic> {
        if !self.check_stages {
            return Ok(());
        }
        let (lo, hi) = match (stage.from_k, self.k) {
            (true, Some(k)) => (stage.at(k.first), stage.at(k.last)),
            _ => (stage.offset, stage.offset),
        };
        let bad_at = if lo < range.first {
            Some(lo)
        } else if hi > range.last {
            Some(hi)
        } else {
            None
        };
        if let Some(s) = bad_at {
            let when = match (stage.from_k, self.k) {
                (true, Some(k)) => {
                    let kk = if s == lo { k.first } else { k.last };
                    format!(" when k = {kk}")
                }
                _ => String::new(),
            };
            return Err(self
                .err(span, format!("stage {s} of `{name}` is out of range{when}"))
                .with_label(format!("`{name}` exists on stages {range}"))
                .with_help("narrow the entry's `stages`, or change the stage index"));
        }
        Ok(())
    }

    fn index(&self, base: &Node, index: &Node, span: Span) -> Result<Vec<Sym>, Diagnostic> {
        if let NodeKind::Name(name) = &base.kind {
            if let Some((vi, v)) = self.vars.iter().enumerate().find(|(_, v)| &v.name == name) {
                if !self.allow_vars {
                    return Err(self
                        .err(span, format!("the variable `{name}` cannot appear in {}", self.what))
                        .with_label("a decision variable")
                        .with_help("definitions are functions of parameters, `k` and constants only; write the variable in the constraint itself"));
                }
                let stage = self.stage_ref(index)?;
                self.check_stage(name, stage, v.stages, span.clone())?;
                return Ok((0..v.dim)
                    .map(|comp| Sym {
                        kind: SymKind::Var(VarRef { var: vi, stage, comp }),
                        span: span.clone(),
                    })
                    .collect());
            }
            if let Some((pi, p)) = self.params.iter().enumerate().find(|(_, p)| &p.name == name)
                && let Some(range) = p.stages
            {
                let stage = self.stage_ref(index)?;
                self.check_stage(name, stage, range, span.clone())?;
                return Ok((0..p.dim)
                    .map(|comp| Sym {
                        kind: SymKind::Param {
                            param: pi,
                            comp,
                            stage: Some(stage),
                        },
                        span: span.clone(),
                    })
                    .collect());
            }
        }
        let vals = self.lower(base)?;
        let idx = self.lower(index)?;
        let i = match idx.as_slice() {
            [s] => s.as_num().filter(|v| v.fract() == 0.0 && *v >= 0.0),
            _ => None,
        };
        let Some(i) = i else {
            if let NodeKind::Name(name) = &base.kind
                && idx.iter().any(Sym::mentions_k)
            {
                let is_param = self.params.iter().any(|p| &p.name == name);
                let (msg, help) = if is_param {
                    (
                        format!("`{name}` has one value for all stages and cannot be indexed by a stage"),
                        format!(
                            "write `{name}` alone, or give `{name}` `stages = \"...\"` in [parameters] for one value per stage"
                        ),
                    )
                } else {
                    (
                        format!("`{name}` cannot be indexed by a stage"),
                        format!("a definition that uses `k` is evaluated at the entry's own `k`; write `{name}` alone"),
                    )
                };
                return Err(self
                    .err(index.span.clone(), msg)
                    .with_label("a stage index")
                    .with_help(help));
            }
            return Err(self
                .err(
                    index.span.clone(),
                    "a component index must be a whole number known from the spec",
                )
                .with_label("not a constant index")
                .with_help("write e.g. `r[k][1]` for the second component; indices start at 0"));
        };
        let i = i as usize;
        vals.get(i).cloned().map(|s| vec![s]).ok_or_else(|| {
            self.err(index.span.clone(), format!("component {i} is out of range"))
                .with_label(format!(
                    "this value has {} components, indices 0..={}",
                    vals.len(),
                    vals.len().saturating_sub(1)
                ))
                .with_help("indices start at 0")
        })
    }

    fn call(&self, name: &str, name_span: Span, args: &[Node], span: Span) -> Result<Vec<Sym>, Diagnostic> {
        let arity = |n: usize| -> Result<(), Diagnostic> {
            if args.len() != n {
                return Err(self
                    .err(
                        span.clone(),
                        format!(
                            "`{name}` takes {n} argument{}, got {}",
                            if n == 1 { "" } else { "s" },
                            args.len()
                        ),
                    )
                    .with_label("wrong number of arguments"));
            }
            Ok(())
        };
        match name {
            "dot" => {
                arity(2)?;
                let (a, b) = (self.lower(&args[0])?, self.lower(&args[1])?);
                if a.len() != b.len() {
                    return Err(self
                        .err(
                            span,
                            format!("`dot` needs equal lengths, got {} and {}", a.len(), b.len()),
                        )
                        .with_label("dimension mismatch"));
                }
                let terms = a.into_iter().zip(b).map(|(x, y)| Sym::bin(BinOp::Mul, x, y));
                Ok(vec![sum(terms, span)])
            }
            "sum" => {
                let mut all = Vec::new();
                for a in args {
                    all.extend(self.lower(a)?);
                }
                Ok(vec![sum(all.into_iter(), span)])
            }
            "norm" if !self.nonlinear => {
                let help = if self.what.starts_with("objective") {
                    "to minimise a norm, add a variable t, the constraint `norm(x) <= t[k]`, and minimise t"
                } else {
                    "a cone is written `norm(x) <= t` with norm(...) alone on the smaller side; scale t instead of the norm"
                };
                Err(self
                    .err(
                        span,
                        format!("`norm` cannot appear inside an expression in {}", self.what),
                    )
                    .with_label("not affine")
                    .with_help(help))
            }
            _ => {
                let Some(f) = Func::from_name(name) else {
                    let help = did_you_mean(name, FUNCTIONS.iter().copied())
                        .unwrap_or_else(|| format!("functions are {}", FUNCTIONS.join(", ")));
                    return Err(self
                        .err(name_span, format!("unknown function `{name}`"))
                        .with_label("not a built-in function")
                        .with_help(help));
                };
                let mut lowered = Vec::new();
                for a in args {
                    lowered.push(self.lower(a)?);
                }
                match f {
                    Func::Min | Func::Max | Func::Norm => {
                        if f != Func::Norm && args.len() < 2 {
                            return Err(self
                                .err(span, format!("`{name}` needs at least 2 arguments"))
                                .with_label("too few arguments"));
                        }
                        if f != Func::Norm && lowered.iter().any(|v| v.len() != 1) {
                            return Err(self
                                .err(span, format!("the arguments of `{name}` must be scalars"))
                                .with_label("a vector argument"));
                        }
                        Ok(vec![Sym {
                            kind: SymKind::Call(f, lowered.into_iter().flatten().collect()),
                            span,
                        }])
                    }
                    _ => {
                        arity(1)?;
                        let arg = lowered.pop().unwrap_or_default();
                        Ok(arg
                            .into_iter()
                            .map(|a| match a.as_num() {
                                Some(v) => Sym::num(f.apply(&[v]), span.clone()),
                                None => Sym {
                                    kind: SymKind::Call(f, vec![a]),
                                    span: span.clone(),
                                },
                            })
                            .collect())
                    }
                }
            }
        }
    }
}

fn sum(terms: impl Iterator<Item = Sym>, span: Span) -> Sym {
    terms.fold(Sym::num(0.0, span), |acc, t| Sym::bin(BinOp::Add, acc, t))
}
