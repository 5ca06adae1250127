//! From the parsed TOML to a [`ProblemTemplate`]: declarations, then every
//! expression resolved, shape-checked, checked for convexity and split into
//! canonical rows.

use super::lower::{RESERVED, Scope};
use super::raw::{RawConstraint, RawObjective, RawSpec};
use super::stages::{self, StageRange};
use crate::diag::{Diagnostic, SourceFile, Span};
use crate::expr::ast::{BinOp, Node, NodeKind, RelOp};
use crate::expr::parse::{parse_expr_mapped, parse_relation_mapped};
use crate::expr::sym::{Lin, Sym};
use crate::params::ParamDecl;
use crate::template::{
    ConeKind, Constraint, Layout, ObjectiveKind, ObjectiveTerm, Options, Output, ProblemTemplate, Row, Scalar, Section,
    Strategy, VarDecl,
};
use toml::Spanned;

/// The file offset of each byte of the TOML string value `value` whose
/// source (quotes included) is at `span`, and of its end: escapes and line
/// continuations are decoded so that spans in expressions point at the
/// right text. Falls back to "the value starts after the opening quote"
/// when the source does not decode to `value`.
fn string_offsets(src: &SourceFile, span: &Span, value: &str) -> Vec<usize> {
    let raw = src.text().get(span.clone()).unwrap_or("");
    let (quote, basic) = if raw.starts_with("\"\"\"") {
        (3, true)
    } else if raw.starts_with("'''") {
        (3, false)
    } else if raw.starts_with('"') {
        (1, true)
    } else if raw.starts_with('\'') {
        (1, false)
    } else {
        (0, false)
    };
    let mut start = span.start + quote;
    let end = span.end.saturating_sub(quote).max(start);
    if quote == 3 {
        // A newline right after the opening quotes is not part of the value.
        let rest = src.text().get(start..end).unwrap_or("");
        start += if rest.starts_with("\r\n") {
            2
        } else {
            usize::from(rest.starts_with('\n'))
        };
    }
    let identity = |start: usize| (start..=start + value.len()).collect::<Vec<_>>();
    let content = src.text().get(start..end).unwrap_or("");
    if !basic || content == value {
        return identity(start);
    }
    match decode_basic(content, start, quote == 3) {
        Some((decoded, offsets)) if decoded == value => offsets,
        _ => identity(start),
    }
}

/// Decodes the content of a TOML basic string that starts at file offset
/// `base`: the value and the file offset of each of its bytes (then of
/// the end).
fn decode_basic(content: &str, base: usize, multiline: bool) -> Option<(String, Vec<usize>)> {
    let mut out = String::with_capacity(content.len());
    let mut offsets = Vec::with_capacity(content.len() + 1);
    let mut push = |out: &mut String, c: char, at: usize| {
        out.push(c);
        offsets.extend(std::iter::repeat_n(base + at, c.len_utf8()));
    };
    let mut chars = content.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if c != '\\' {
            push(&mut out, c, i);
            continue;
        }
        let (_, e) = chars.next()?;
        let simple = match e {
            'b' => Some('\u{8}'),
            't' => Some('\t'),
            'n' => Some('\n'),
            'f' => Some('\u{c}'),
            'r' => Some('\r'),
            'e' => Some('\u{1b}'),
            '"' => Some('"'),
            '\\' => Some('\\'),
            _ => None,
        };
        if let Some(ch) = simple {
            push(&mut out, ch, i);
            continue;
        }
        let digits = match e {
            'x' => 2,
            'u' => 4,
            'U' => 8,
            ' ' | '\t' | '\r' | '\n' if multiline => {
                // Line continuation: skip all whitespace and newlines.
                while chars.next_if(|(_, c)| c.is_whitespace()).is_some() {}
                continue;
            }
            _ => return None,
        };
        let mut code = 0u32;
        for _ in 0..digits {
            code = code * 16 + chars.next()?.1.to_digit(16)?;
        }
        push(&mut out, char::from_u32(code)?, i);
    }
    offsets.push(base + content.len());
    Some((out, offsets))
}

fn parse_rel(src: &SourceFile, s: &Spanned<String>) -> Result<crate::expr::ast::Relation, Diagnostic> {
    parse_relation_mapped(src, s.get_ref(), &string_offsets(src, &s.span(), s.get_ref()))
}

fn parse_node(src: &SourceFile, s: &Spanned<String>) -> Result<Node, Diagnostic> {
    parse_expr_mapped(src, s.get_ref(), &string_offsets(src, &s.span(), s.get_ref()))
}

fn check_ident(src: &SourceFile, name: &Spanned<String>, what: &str, taken: &[String]) -> Result<(), Diagnostic> {
    let n = name.get_ref();
    let valid = n.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(src
            .error(name.span(), format!("`{n}` is not a valid {what} name"))
            .with_label("not an identifier")
            .with_help("names start with a letter or `_` and contain only letters, digits and `_`"));
    }
    if RESERVED.contains(&n.as_str()) || super::lower::FUNCTIONS.contains(&n.as_str()) {
        return Err(src
            .error(name.span(), format!("`{n}` is a reserved name"))
            .with_label("built in")
            .with_help("`k`, `N`, `pi` and the function names cannot be declared; choose another name"));
    }
    if taken.iter().any(|t| t == n) {
        return Err(src
            .error(name.span(), format!("`{n}` is declared twice"))
            .with_label("second declaration")
            .with_help("parameters, definitions and variables share one namespace"));
    }
    Ok(())
}

/// Compiles a parsed spec.
pub fn compile(src: &SourceFile, raw: RawSpec) -> Result<ProblemTemplate, Diagnostic> {
    let problem = raw.problem.get_ref();
    let name = &problem.name;
    let lower_ident = name
        .get_ref()
        .chars()
        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && name.get_ref().chars().next().is_some_and(|c| c.is_ascii_lowercase());
    if !lower_ident {
        return Err(src
            .error(
                name.span(),
                format!("problem name `{}` is not a snake_case identifier", name.get_ref()),
            )
            .with_label("becomes the generated module's name")
            .with_help("use lowercase letters, digits and `_`, starting with a letter, e.g. `landing_n150`"));
    }
    let n = *problem.stages.get_ref();
    if !(1..=100_000).contains(&n) {
        return Err(src
            .error(problem.stages.span(), format!("`stages = {n}` is out of range"))
            .with_label("the horizon length N")
            .with_help("N must be between 1 and 100000"));
    }
    let options = compile_options(src, raw.options.as_ref())?;

    let mut taken: Vec<String> = Vec::new();
    let mut params = Vec::new();
    for (key, p) in &raw.parameters.0 {
        check_ident(src, key, "parameter", &taken)?;
        taken.push(key.get_ref().clone());
        params.push(compile_param(src, key, p, n)?);
    }
    let mut vars = Vec::new();
    for (key, v) in &raw.variables.0 {
        check_ident(src, key, "variable", &taken)?;
        taken.push(key.get_ref().clone());
        let r = v.get_ref();
        let dim = match &r.dim {
            Some(d) if *d.get_ref() < 1 || *d.get_ref() > 64 => {
                return Err(src
                    .error(d.span(), format!("`dim = {}` is out of range", d.get_ref()))
                    .with_label("components per stage")
                    .with_help("a variable has 1 to 64 components per stage"));
            }
            Some(d) => *d.get_ref() as usize,
            None => 1,
        };
        vars.push(VarDecl {
            name: key.get_ref().clone(),
            span: key.span(),
            dim,
            stages: stages::parse(src, r.stages.get_ref(), r.stages.span(), n)?,
            unit: r.unit.clone(),
            doc: r.doc.clone(),
        });
    }
    let def_names: Vec<String> = raw.definitions.0.iter().map(|(k, _)| k.get_ref().clone()).collect();
    let mut defs: Vec<(String, Node)> = Vec::new();
    for (key, text) in &raw.definitions.0 {
        check_ident(src, key, "definition", &taken)?;
        taken.push(key.get_ref().clone());
        let node = parse_node(src, text)?;
        let what = format!("definition `{}`", key.get_ref());
        let scope = Scope {
            src,
            n,
            params: &params,
            defs: &defs,
            def_names: &def_names,
            vars: &vars,
            allow_vars: false,
            k: Some(StageRange { first: 0, last: n }),
            check_stages: false,
            nonlinear: false,
            what: &what,
        };
        scope.lower(&node)?;
        defs.push((key.get_ref().clone(), node));
    }

    let ctx = Ctx {
        src,
        n,
        params: &params,
        defs: &defs,
        def_names: &def_names,
        vars: &vars,
        scalar: options.scalar,
    };
    let mut constraints = Vec::new();
    let all = raw
        .dynamics
        .iter()
        .map(|c| (Section::Dynamics, c))
        .chain(raw.constraints.iter().map(|c| (Section::Constraints, c)));
    for (section, c) in all {
        let cname = c.get_ref().name.get_ref();
        if constraints.iter().any(|p: &Constraint| &p.name == cname) {
            return Err(src
                .error(
                    c.get_ref().name.span(),
                    format!("a constraint named `{cname}` already exists"),
                )
                .with_label("second use of the name")
                .with_help("constraint names identify rows in reports and errors; make them unique"));
        }
        constraints.push(ctx.constraint(section, c.get_ref())?);
    }
    let mut objective = Vec::new();
    for (i, t) in raw.objective.iter().enumerate() {
        objective.push(ctx.objective(i, t)?);
    }
    let mut outputs = Vec::new();
    for (key, o) in &raw.outputs.0 {
        let o = o.get_ref();
        let what = format!("output `{}`", key.get_ref());
        let stages = o
            .stages
            .as_ref()
            .map(|s| stages::parse(src, s.get_ref(), s.span(), n))
            .transpose()?;
        let node = parse_node(src, &o.expr)?;
        let exprs = ctx.scope(stages, true, &what).lower(&node)?;
        outputs.push(Output {
            name: key.get_ref().clone(),
            exprs,
            stages,
            unit: o.unit.clone(),
            doc: o.doc.clone(),
        });
    }

    let layout = Layout::stage_major(&vars, n);
    let blocks = ProblemTemplate::order_blocks(&constraints);
    let template = ProblemTemplate {
        name: name.get_ref().clone(),
        doc: problem.doc.clone(),
        stages: n,
        source: src.clone(),
        options,
        params,
        vars,
        layout,
        constraints,
        objective,
        outputs,
        blocks,
    };
    check_every_column_used(&template)?;
    Ok(template)
}

fn compile_options(src: &SourceFile, raw: Option<&Spanned<super::raw::RawOptions>>) -> Result<Options, Diagnostic> {
    let mut o = Options::default();
    let Some(raw) = raw else { return Ok(o) };
    let r = raw.get_ref();
    if let Some(s) = &r.scalar {
        o.scalar = match s.get_ref().as_str() {
            "f64" => Scalar::F64,
            "f32" => Scalar::F32,
            other => {
                return Err(src
                    .error(s.span(), format!("unknown scalar type `{other}`"))
                    .with_label("expected `f64` or `f32`"));
            }
        };
    }
    if let Some(s) = &r.strategy {
        o.strategy = match s.get_ref().as_str() {
            "auto" => Strategy::Auto,
            "full" => Strategy::Full,
            "stage" => Strategy::Stage,
            other => {
                return Err(src
                    .error(s.span(), format!("unknown unroll strategy `{other}`"))
                    .with_label("expected `auto`, `full` or `stage`"));
            }
        };
    }
    for (field, slot) in [
        (&r.tol_gap_abs, &mut o.tol_gap_abs),
        (&r.tol_gap_rel, &mut o.tol_gap_rel),
        (&r.tol_feas, &mut o.tol_feas),
    ] {
        if let Some(v) = field {
            if !(v.get_ref().is_finite() && *v.get_ref() > 0.0 && *v.get_ref() < 1.0) {
                return Err(src
                    .error(v.span(), "a tolerance must be a number between 0 and 1")
                    .with_label("out of range"));
            }
            *slot = Some(*v.get_ref());
        }
    }
    if let Some(m) = &r.max_iter {
        if !(1..=10_000).contains(m.get_ref()) {
            return Err(src
                .error(m.span(), "`max_iter` must be between 1 and 10000")
                .with_label("out of range"));
        }
        o.max_iter = Some(*m.get_ref() as u32);
    }
    Ok(o)
}

fn compile_param(
    src: &SourceFile,
    key: &Spanned<String>,
    p: &Spanned<super::raw::RawParam>,
    n: i64,
) -> Result<ParamDecl, Diagnostic> {
    let r = p.get_ref();
    let stages = r
        .stages
        .as_ref()
        .map(|s| stages::parse(src, s.get_ref(), s.span(), n))
        .transpose()?;
    let default = r.default.get_ref();
    let inferred = match default {
        toml::Value::Array(items) => match items.first() {
            Some(toml::Value::Array(row)) if stages.is_some() => Some((row.len(), true)),
            _ => Some((items.len(), true)),
        },
        toml::Value::Integer(_) | toml::Value::Float(_) => Some((1, false)),
        _ => None,
    };
    let Some((inferred_dim, is_vector)) = inferred else {
        return Err(src
            .error(
                r.default.span(),
                format!(
                    "the default of `{}` must be a number or a list of numbers",
                    key.get_ref()
                ),
            )
            .with_label(format!("found {}", crate::params::a_type(default)))
            .with_help("write a number such as `1.5` or a list such as `[1.0, 2.0]`, without quotes"));
    };
    let dim = match &r.dim {
        Some(d) if *d.get_ref() < 1 || *d.get_ref() > 4096 => {
            return Err(src
                .error(d.span(), format!("`dim = {}` is out of range", d.get_ref()))
                .with_label("components")
                .with_help("a parameter has 1 to 4096 components"));
        }
        Some(d) => *d.get_ref() as usize,
        None => inferred_dim.max(1),
    };
    for (which, bound) in [("min", &r.min), ("max", &r.max)] {
        if let Some(b) = bound
            && b.get_ref().is_nan()
        {
            return Err(src
                .error(b.span(), format!("`{which} = nan` is not a bound"))
                .with_label("NaN")
                .with_help(format!("give a number, or leave `{which}` out for no bound")));
        }
    }
    if let (Some(lo), Some(hi)) = (&r.min, &r.max)
        && lo.get_ref() > hi.get_ref()
    {
        return Err(src
            .error(
                lo.span(),
                format!("`min = {}` is above `max = {}`", lo.get_ref(), hi.get_ref()),
            )
            .with_label("empty range")
            .with_help("`min` must not be above `max`; swap them?"));
    }
    let mut decl = ParamDecl {
        name: key.get_ref().clone(),
        span: key.span(),
        dim,
        is_vector: is_vector || dim > 1 || stages.is_some(),
        stages,
        default: Vec::new(),
        min: r.min.as_ref().map(|v| *v.get_ref()),
        max: r.max.as_ref().map(|v| *v.get_ref()),
        unit: r.unit.clone(),
        doc: r.doc.clone(),
    };
    if stages.is_none()
        && let toml::Value::Array(items) = default
        && items.iter().any(toml::Value::is_array)
    {
        return Err(src
            .error(
                r.default.span(),
                format!("the default of `{}` is a list of lists", key.get_ref()),
            )
            .with_label("one row per stage needs `stages`")
            .with_help(format!(
                "write a flat list such as `[1.0, 2.0]`, or give `{}` a `stages = \"...\"` range for one row per stage",
                key.get_ref()
            )));
    }
    decl.default = decl.values_from(default).map_err(|e| {
        let help = if e.contains("minimum") || e.contains("maximum") {
            "change the default, or the declared `min`/`max`".to_string()
        } else {
            format!("write {}", decl.shape())
        };
        src.error(r.default.span(), format!("bad default for `{}`: {e}", key.get_ref()))
            .with_label(crate::params::label_for(&e, &decl))
            .with_help(help)
    })?;
    Ok(decl)
}

struct Ctx<'a> {
    src: &'a SourceFile,
    n: i64,
    params: &'a [ParamDecl],
    defs: &'a [(String, Node)],
    def_names: &'a [String],
    vars: &'a [VarDecl],
    /// The solver's scalar: the 2-D cone becomes two rows in f64 only.
    scalar: Scalar,
}

fn uses_k(syms: &[Sym]) -> bool {
    syms.iter().any(Sym::mentions_k)
}

impl<'a> Ctx<'a> {
    fn scope<'s>(&'s self, k: Option<StageRange>, nonlinear: bool, what: &'s str) -> Scope<'s> {
        Scope {
            src: self.src,
            n: self.n,
            params: self.params,
            defs: self.defs,
            def_names: self.def_names,
            vars: self.vars,
            allow_vars: true,
            k,
            check_stages: true,
            nonlinear,
            what,
        }
    }

    fn stages(&self, s: &Option<Spanned<String>>) -> Result<Option<StageRange>, Diagnostic> {
        s.as_ref()
            .map(|s| stages::parse(self.src, s.get_ref(), s.span(), self.n))
            .transpose()
    }

    fn rows(&self, syms: &[Sym], negate: bool, what: &str) -> Result<Vec<Row>, Diagnostic> {
        syms.iter()
            .map(|s| {
                let lin = Lin::of(s).map_err(|e| {
                    self.src
                        .error(e.span, format!("{} in {what}", e.reason))
                        .with_label("not affine in the variables")
                        .with_help("constraints and objective terms must be affine in the variables, apart from `norm(...) <= ...` cones and `sum_squares`")
                })?;
                for c in lin.terms.iter().map(|(_, c)| c).chain([&lin.constant]) {
                    if let Some(v) = c.as_num()
                        && !v.is_finite()
                    {
                        let kind = if v.is_nan() { "NaN" } else { "infinite" };
                        return Err(self
                            .src
                            .error(c.span.clone(), format!("a coefficient of {what} is {kind}"))
                            .with_label(format!("evaluates to {kind}"))
                            .with_help("a logarithm or square root of a negative number, or a division by zero, gives NaN or infinity; fix the constants"));
                    }
                }
                // Canonical form a·x + s = b: for s = lin (cones, inequalities)
                // a = -coeffs, b = constant; for equalities lin = 0 gives
                // a = coeffs, b = -constant.
                Ok(if negate {
                    Row {
                        a: lin.terms.into_iter().map(|(v, c)| (v, c.negate())).collect(),
                        b: lin.constant,
                    }
                } else {
                    Row {
                        a: lin.terms,
                        b: lin.constant.negate(),
                    }
                })
            })
            .collect()
    }

    fn constraint(&self, section: Section, c: &RawConstraint) -> Result<Constraint, Diagnostic> {
        let what = format!("constraint `{}`", c.name.get_ref());
        let stages = self.stages(&c.stages)?;
        let rel = parse_rel(self.src, &c.expr)?;
        let scope = self.scope(stages, false, &what);
        let expr_span = c.expr.span();
        let Some((op, op_span, rhs)) = rel.rel else {
            return Err(self
                .src
                .error(expr_span, format!("{what} has no relation"))
                .with_label("expected `==`, `<=` or `>=`")
                .with_help("write e.g. `r[k][1] >= 0` or `norm(u[k]) <= sigma[k]`"));
        };
        let is_norm = |n: &Node| matches!(&n.kind, NodeKind::Call { name, .. } if name == "norm");
        let (cone, syms, negate) = match op {
            RelOp::Eq => {
                if is_norm(&rel.lhs) || is_norm(&rhs) {
                    return Err(self
                        .src
                        .error(op_span, format!("{what}: an equality with `norm` is not convex"))
                        .with_label("norm(...) == ... describes a cone's surface, not a convex set")
                        .with_help("write `norm(x) <= t`; in a minimisation it is often tight at the optimum"));
                }
                let (l, r) = (scope.lower(&rel.lhs)?, scope.lower(&rhs)?);
                let diff = self.sub(l, r, &rel.lhs, &rhs)?;
                (ConeKind::Zero, diff, false)
            }
            RelOp::Le | RelOp::Ge => {
                let (small, big) = if op == RelOp::Le {
                    (&rel.lhs, &rhs)
                } else {
                    (&rhs, &rel.lhs)
                };
                if is_norm(big) {
                    return Err(self
                        .src
                        .error(big.span.clone(), format!("{what}: a norm bounded from below is not convex"))
                        .with_label("`norm(...)` on the larger side")
                        .with_help("only `norm(x) <= t` (a second-order cone) is convex; `norm(x) >= t` needs a non-convex solver or a linearisation, e.g. `dot(d, x) >= t` with a fixed direction d"));
                }
                if let NodeKind::Call { args, .. } = &small.kind
                    && is_norm(small)
                {
                    let t = scope.scalar(big, "the bound of a cone")?;
                    let mut w = Vec::new();
                    for a in args {
                        w.extend(scope.lower(a)?);
                    }
                    if let ([x], Scalar::F64) = (w.as_slice(), self.scalar) {
                        // |x| <= t: the two-dimensional cone is two
                        // half-planes, t - x >= 0 and t + x >= 0 (an exact
                        // rewrite, as CVXPY's for `abs`); nonnegative rows
                        // have diagonal scalings and take fewer iterations
                        // (landing_n150: 21 against 24, both solvers). Not
                        // in f32, whose rows t ± x lose to rounding what the
                        // cone keeps (landing_f32_n150 with the rows: 66 of
                        // 200 draws AlmostSolved against 32, 101 over
                        // clarabel's iterations against 72)
                        let lo = Sym::bin(BinOp::Sub, t.clone(), x.clone());
                        let hi = Sym::bin(BinOp::Add, t, x.clone());
                        (ConeKind::Nonneg, vec![lo, hi], true)
                    } else {
                        let mut syms = vec![t];
                        syms.extend(w);
                        (ConeKind::Soc, syms, true)
                    }
                } else {
                    let (s, b) = (scope.lower(small)?, scope.lower(big)?);
                    let diff = self.sub(b, s, big, small)?;
                    (ConeKind::Nonneg, diff, true)
                }
            }
        };
        if section == Section::Dynamics && cone != ConeKind::Zero {
            return Err(self
                .src
                .error(op_span, format!("dynamics `{}` must be an equality", c.name.get_ref()))
                .with_label("not `==`")
                .with_help("put inequalities and cones under [[constraints]]"));
        }
        if stages.is_some() && !uses_k(&syms) {
            return Err(self
                .src
                .error(
                    c.stages.as_ref().map_or(expr_span.clone(), |s| s.span()),
                    format!("{what} has `stages` but never uses `k`"),
                )
                .with_label("every stage would repeat the same rows")
                .with_help("use `k` in the expression (e.g. `x[k]`), or remove `stages` for a one-off constraint"));
        }
        let rows = self.rows(&syms, negate, &what)?;
        if rows.iter().all(|r| r.a.is_empty()) {
            return Err(self
                .src
                .error(expr_span, format!("{what} involves no variable"))
                .with_label("a condition on parameters only")
                .with_help("constraints must involve decision variables; check parameter values with `min`/`max` in [parameters]"));
        }
        Ok(Constraint {
            name: c.name.get_ref().clone(),
            section,
            span: c.expr.span(),
            cone,
            stages,
            rows,
            thesis: c.thesis.clone(),
            doc: c.doc.clone(),
        })
    }

    fn sub(&self, a: Vec<Sym>, b: Vec<Sym>, an: &Node, bn: &Node) -> Result<Vec<Sym>, Diagnostic> {
        match (a.len(), b.len()) {
            (l, r) if l == r || l == 1 || r == 1 => {
                let n = l.max(r);
                Ok((0..n)
                    .map(|i| {
                        Sym::bin(
                            BinOp::Sub,
                            a[if l == 1 { 0 } else { i }].clone(),
                            b[if r == 1 { 0 } else { i }].clone(),
                        )
                    })
                    .collect())
            }
            (l, r) => {
                let span = an.span.start.min(bn.span.start)..an.span.end.max(bn.span.end);
                let (left, right) = if an.span.start <= bn.span.start { (l, r) } else { (r, l) };
                Err(self
                    .src
                    .error(
                        span,
                        format!("dimension mismatch: the left side has {left} components, the right side {right}"),
                    )
                    .with_label(format!("left side has {left}, right side has {right}"))
                    .with_help("both sides of a relation need the same number of components, or one side a scalar"))
            }
        }
    }

    fn objective(&self, i: usize, t: &Spanned<RawObjective>) -> Result<ObjectiveTerm, Diagnostic> {
        let r = t.get_ref();
        let name = r
            .name
            .as_ref()
            .map_or_else(|| format!("term {}", i + 1), |n| n.get_ref().clone());
        let what = format!("objective `{name}`");
        let stages = self.stages(&r.stages)?;
        let scope = self.scope(stages, false, &what);
        let without_k = |syms: &[Sym]| {
            let s = r.stages.as_ref().filter(|_| !uses_k(syms))?;
            Some(
                self.src
                    .error(s.span(), format!("{what} has `stages` but never uses `k`"))
                    .with_label("every stage would add the same term")
                    .with_help(
                        "use `k` in the expression (e.g. `dt * sigma[k]`), or remove `stages` for a one-off term",
                    ),
            )
        };
        let (expr, kind) = match (&r.minimize, &r.sum_squares) {
            (Some(e), None) => {
                let node = parse_node(self.src, e)?;
                let s = scope.scalar(&node, "a `minimize` term")?;
                if let Some(err) = without_k(std::slice::from_ref(&s)) {
                    return Err(err);
                }
                let mut rows = self.rows(std::slice::from_ref(&s), true, &what)?;
                (e, ObjectiveKind::Linear(rows.remove(0)))
            }
            (None, Some(e)) => {
                let node = parse_node(self.src, e)?;
                let syms = scope.lower(&node)?;
                if let Some(err) = without_k(&syms) {
                    return Err(err);
                }
                (e, ObjectiveKind::SumSquares(self.rows(&syms, true, &what)?))
            }
            _ => {
                return Err(self
                    .src
                    .error(
                        t.span(),
                        format!("{what} needs exactly one of `minimize` or `sum_squares`"),
                    )
                    .with_label("objective term")
                    .with_help(
                        "`minimize = \"dt*sigma[k]\"` adds a linear term; `sum_squares = \"w*u[k]\"` adds ‖w·u[k]‖²",
                    ));
            }
        };
        Ok(ObjectiveTerm {
            name,
            span: expr.span(),
            stages,
            kind,
            doc: r.doc.clone(),
        })
    }
}

fn check_every_column_used(t: &ProblemTemplate) -> Result<(), Diagnostic> {
    let mut used = vec![false; t.layout.n];
    let mut mark = |rows: &[Row], k: i64| {
        for r in rows {
            for (v, _) in &r.a {
                if let Some(c) = t.layout.col(&t.vars, v.var, v.stage.at(k), v.comp) {
                    used[c] = true;
                }
            }
        }
    };
    for &(ci, k) in &t.blocks {
        mark(&t.constraints[ci].rows, k);
    }
    for o in &t.objective {
        let rows: &[Row] = match &o.kind {
            ObjectiveKind::Linear(r) => std::slice::from_ref(r),
            ObjectiveKind::SumSquares(r) => r,
        };
        match o.stages {
            Some(st) => st.iter().for_each(|k| mark(rows, k)),
            None => mark(rows, 0),
        }
    }
    for (vi, v) in t.vars.iter().enumerate() {
        for s in v.stages.iter() {
            for c in 0..v.dim {
                let col = t.layout.col(&t.vars, vi, s, c).unwrap_or(0);
                if !used[col] {
                    let comp = if v.dim > 1 {
                        format!(" component {c}")
                    } else {
                        String::new()
                    };
                    return Err(t
                        .source
                        .error(
                            v.span.clone(),
                            format!(
                                "`{}`{comp} at stage {s} appears in no constraint and no objective term",
                                v.name
                            ),
                        )
                        .with_label(format!("declared on stages {}", v.stages))
                        .with_help(
                            "an unused variable makes the problem ill-posed; narrow its `stages` or constrain it",
                        ));
                }
            }
        }
    }
    Ok(())
}
