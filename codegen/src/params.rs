//! Runtime parameters: their declarations and a set of values.
//!
//! Values come from the spec's defaults, overridden by a parameter file
//! (`--params FILE.toml`, entries `name = value`) and by `--param
//! NAME=VALUE` arguments, in that order. Every value is checked: its shape
//! against the declaration, finiteness, and the declared `min`/`max`.

use crate::diag::{Diagnostic, SourceFile, Span, did_you_mean};
use crate::spec::stages::StageRange;

/// A declared parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// Name, a valid identifier.
    pub name: String,
    /// Where it is declared.
    pub span: Span,
    /// Number of components (1 for a scalar).
    pub dim: usize,
    /// Whether the spec wrote it as a vector (`[1.0]` has dim 1 but is a vector).
    pub is_vector: bool,
    /// Stages, for a parameter with one value per stage.
    pub stages: Option<StageRange>,
    /// The default value, stage-major for per-stage parameters.
    pub default: Vec<f64>,
    /// Smallest allowed value of every component.
    pub min: Option<f64>,
    /// Largest allowed value of every component.
    pub max: Option<f64>,
    /// Unit, for reports.
    pub unit: Option<String>,
    /// What it is.
    pub doc: Option<String>,
}

impl ParamDecl {
    /// Number of stored values: `dim`, times the number of stages for
    /// per-stage parameters.
    pub fn len(&self) -> usize {
        self.dim * self.stages.map_or(1, |s| s.len())
    }

    /// Whether the parameter stores no values (never true for a valid spec).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A human description of the expected shape.
    pub fn shape(&self) -> String {
        match (self.stages, self.dim, self.is_vector) {
            (Some(s), d, _) => format!("{d} component{} at each of stages {s}", plural(d)),
            (None, 1, false) => "a number".to_string(),
            (None, d, _) => format!("a vector of {d} component{}", plural(d)),
        }
    }

    /// The declared range, e.g. `between 0 and 10`, `at least 0`.
    pub fn range(&self) -> Option<String> {
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => Some(format!("between {lo} and {hi}")),
            (Some(lo), None) => Some(format!("at least {lo}")),
            (None, Some(hi)) => Some(format!("at most {hi}")),
            (None, None) => None,
        }
    }

    /// The default in TOML syntax (one stage's row for per-stage
    /// parameters), as an example value for messages.
    pub fn example(&self) -> String {
        let row = &self.default[..self.dim.min(self.default.len())];
        match row {
            [x] if !self.is_vector => format!("{x:?}"),
            _ => format!(
                "[{}]",
                row.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ")
            ),
        }
    }

    /// What to write instead of a refused value: shape, range and an
    /// example, `sep` joining name and value (`=` or ` = `).
    pub fn hint(&self, prefix: &str, sep: &str) -> String {
        let rows = if self.stages.is_some() {
            " (one row for all stages, or a list of one row per stage)"
        } else {
            ""
        };
        let range = self.range().map(|r| format!(" ({r})")).unwrap_or_default();
        format!(
            "`{}` takes {}{range}{rows}, e.g. `{prefix}{}{sep}{}`",
            self.name,
            self.shape(),
            self.name,
            self.example()
        )
    }

    /// Converts a TOML value into this parameter's values, checking shape,
    /// finiteness and bounds. The error says what was expected.
    pub fn values_from(&self, v: &toml::Value) -> Result<Vec<f64>, String> {
        let vals = match (self.stages, v) {
            (None, v) => flat(v, self.dim, &self.shape())?,
            (Some(stages), toml::Value::Array(items)) if items.iter().all(|i| i.is_array()) => {
                if items.len() != stages.len() {
                    return Err(format!("expected {}, got a list of {} rows", self.shape(), items.len()));
                }
                let mut out = Vec::with_capacity(self.len());
                for row in items {
                    out.extend(flat(row, self.dim, &self.shape())?);
                }
                out
            }
            (Some(stages), v) => {
                let row = flat(v, self.dim, &self.shape())?;
                row.iter().copied().cycle().take(row.len() * stages.len()).collect()
            }
        };
        for (i, x) in vals.iter().enumerate() {
            let at = if self.len() > 1 {
                format!(" (component {i})")
            } else {
                String::new()
            };
            if x.is_nan() {
                return Err(format!("the value{at} is NaN; parameters must be finite numbers"));
            }
            if x.is_infinite() {
                return Err(format!("the value{at} is infinite; parameters must be finite numbers"));
            }
            if let Some(min) = self.min
                && *x < min
            {
                return Err(format!(
                    "the value{at} {} is below the minimum {} declared in the spec",
                    human(*x),
                    human(min)
                ));
            }
            if let Some(max) = self.max
                && *x > max
            {
                return Err(format!(
                    "the value{at} {} is above the maximum {} declared in the spec",
                    human(*x),
                    human(max)
                ));
            }
        }
        Ok(vals)
    }
}

/// A number as a person writes it: `1e-300`, not three hundred zeros.
fn human(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn flat(v: &toml::Value, dim: usize, shape: &str) -> Result<Vec<f64>, String> {
    match v {
        toml::Value::Array(items) => {
            if items.len() != dim {
                return Err(format!(
                    "expected {shape}, got {} component{}",
                    items.len(),
                    plural(items.len())
                ));
            }
            items
                .iter()
                .map(|i| number(i).ok_or_else(|| format!("expected {shape}, found {}", a_type(i))))
                .collect()
        }
        other => match number(other) {
            Some(x) if dim == 1 => Ok(vec![x]),
            Some(_) => Err(format!("expected {shape}, got a single number")),
            None => Err(format!("expected {shape}, found {}", a_type(other))),
        },
    }
}

/// One value per declared parameter, in declaration order.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamValues {
    /// The values of each parameter, stage-major for per-stage ones.
    pub values: Vec<Vec<f64>>,
    /// The first stage of each per-stage parameter (0 otherwise), and dims.
    layout: Vec<(i64, usize)>,
}

impl ParamValues {
    /// The defaults declared in the spec.
    pub fn defaults(decls: &[ParamDecl]) -> Self {
        Self {
            values: decls.iter().map(|d| d.default.clone()).collect(),
            layout: decls.iter().map(|d| (d.stages.map_or(0, |s| s.first), d.dim)).collect(),
        }
    }

    /// Component `comp` of parameter `param`, at `stage` for per-stage ones.
    /// Out-of-range requests give NaN (the front end checks stages, so this
    /// only happens on a broken internal contract, and NaN is then caught by
    /// the data check).
    pub fn get(&self, param: usize, comp: usize, stage: Option<i64>) -> f64 {
        let Some(vals) = self.values.get(param) else {
            return f64::NAN;
        };
        let (first, dim) = self.layout[param];
        let i = match stage {
            Some(s) => match usize::try_from(s.saturating_sub(first)) {
                Ok(i) => i.saturating_mul(dim).saturating_add(comp),
                Err(_) => return f64::NAN,
            },
            None => comp,
        };
        vals.get(i).copied().unwrap_or(f64::NAN)
    }

    /// The index of parameter `name`, or a one-line reason and a hint.
    fn find(decls: &[ParamDecl], name: &str) -> Result<usize, (String, String)> {
        decls.iter().position(|d| d.name == name).ok_or_else(|| {
            let help = did_you_mean(name, decls.iter().map(|d| d.name.as_str())).unwrap_or_else(|| {
                let names: Vec<String> = decls.iter().map(|d| format!("`{}`", d.name)).collect();
                format!("the spec's parameters are {}", names.join(", "))
            });
            (format!("the spec has no parameter `{name}`"), help)
        })
    }

    /// Sets parameter `name` from `value`; the error is a one-line reason.
    pub fn set(&mut self, decls: &[ParamDecl], name: &str, value: &toml::Value) -> Result<(), String> {
        let i = Self::find(decls, name).map_err(|(e, hint)| format!("{e}; {hint}"))?;
        self.values[i] = decls[i]
            .values_from(value)
            .map_err(|e| format!("parameter `{name}`: {e}"))?;
        Ok(())
    }

    /// Applies a parameter file (`name = value` lines, TOML).
    pub fn apply_file(&mut self, decls: &[ParamDecl], src: &SourceFile) -> Result<(), Diagnostic> {
        let spanned = toml::from_str::<crate::spec::raw::Ordered<toml::Spanned<toml::Value>>>(src.text())
            .map_err(|e| toml_error(src, &e))?
            .0;
        for (key, value) in spanned {
            let name = key.get_ref();
            let i = Self::find(decls, name).map_err(|(e, help)| {
                src.error(key.span(), e)
                    .with_label("not a parameter of the spec")
                    .with_help(help)
            })?;
            self.values[i] = decls[i].values_from(value.get_ref()).map_err(|e| {
                src.error(value.span(), format!("parameter `{name}`: {e}"))
                    .with_label(label_for(&e, &decls[i]))
                    .with_help(decls[i].hint("", " = "))
            })?;
        }
        Ok(())
    }

    /// Applies one `NAME=VALUE` command-line argument; VALUE is TOML
    /// (`3.5`, `[1, 2]`).
    pub fn apply_arg(&mut self, decls: &[ParamDecl], arg: &str) -> Result<(), Diagnostic> {
        let Some((name, value)) = arg.split_once('=') else {
            return Err(
                Diagnostic::new(format!("`--param {arg}` is not of the form NAME=VALUE"))
                    .with_help("write e.g. `--param dt=0.5` or `--param r0=[100, 2000]`"),
            );
        };
        let name = name.trim();
        let text = value.trim();
        let i = Self::find(decls, name)
            .map_err(|(e, help)| Diagnostic::new(format!("`--param {arg}`: {e}")).with_help(help))?;
        let parsed = parse_value(text).ok_or_else(|| {
            Diagnostic::new(format!(
                "`--param {arg}`: `{text}` is not a number or a list of numbers"
            ))
            .with_help(decls[i].hint("--param ", "="))
        })?;
        self.values[i] = decls[i].values_from(&parsed).map_err(|e| {
            Diagnostic::new(format!("`--param {arg}`: parameter `{name}`: {e}"))
                .with_help(decls[i].hint("--param ", "="))
        })?;
        Ok(())
    }
}

/// The few words under a refused value, from the reason it was refused.
pub(crate) fn label_for(reason: &str, decl: &ParamDecl) -> String {
    if reason.contains("NaN") || reason.contains("infinite") {
        "not a finite number".to_string()
    } else if reason.contains("minimum") || reason.contains("maximum") {
        match decl.range() {
            Some(r) => format!("allowed: {r}"),
            None => "out of the declared range".to_string(),
        }
    } else {
        format!("expected {}", decl.shape())
    }
}

/// Parses a command-line value: a TOML number or array, or NaN / infinity
/// spelled the usual ways (so they can be refused with a clear message).
fn parse_value(text: &str) -> Option<toml::Value> {
    match text.to_ascii_lowercase().as_str() {
        "nan" | "+nan" | "-nan" => return Some(toml::Value::Float(f64::NAN)),
        "inf" | "+inf" | "infinity" => return Some(toml::Value::Float(f64::INFINITY)),
        "-inf" | "-infinity" => return Some(toml::Value::Float(f64::NEG_INFINITY)),
        _ => {}
    }
    let table: toml::Table = toml::from_str(&format!("v = {text}")).ok()?;
    table.get("v").cloned()
}

/// Turns a TOML parse error into a located diagnostic.
pub fn toml_error(src: &SourceFile, e: &toml::de::Error) -> Diagnostic {
    let msg = e.message().trim().to_string();
    let first = msg.lines().next().unwrap_or("invalid TOML").to_string();
    let snippet = e.span().and_then(|s| src.text().get(s)).unwrap_or("");
    let help = toml_help(&first, snippet);
    let d = match e.span() {
        Some(span) => src.error(span, first).with_label("here"),
        None => src.error(0..0, first).with_label("in this file"),
    };
    match help {
        Some(h) => d.with_help(h),
        None => d,
    }
}

/// What to change, for the TOML errors where we can tell.
fn toml_help(msg: &str, snippet: &str) -> Option<String> {
    let quoted = |s: &str| -> Vec<String> { s.split('`').skip(1).step_by(2).map(str::to_string).collect() };
    if let Some(rest) = msg.strip_prefix("unknown field ") {
        let (field, expected) = rest.split_once(", expected").unwrap_or((rest, ""));
        let field = field.trim_matches('`');
        let expected = quoted(expected);
        return Some(
            did_you_mean(field, expected.iter().map(String::as_str))
                .unwrap_or_else(|| format!("remove `{field}`, or use one of the fields listed")),
        );
    }
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        let (found, expected) = rest.rsplit_once(", expected ")?;
        if found.starts_with("map") && expected.contains("sequence") {
            let name = snippet.trim().trim_matches(['[', ']']).trim();
            let name = if name.is_empty() { "constraints" } else { name };
            return Some(format!(
                "a list of tables is written with double brackets, `[[{name}]]`, once per entry"
            ));
        }
        let what = match expected.trim() {
            "i64" | "i32" | "u32" | "u64" | "usize" | "an integer" => "a whole number here, without quotes",
            "f64" | "f32" | "a float" => "a number here, without quotes",
            "a string" => "text in double quotes here",
            "a sequence" => "a list `[...]` here",
            "a boolean" => "`true` or `false` here",
            _ => return None,
        };
        return Some(format!("write {what}"));
    }
    if let Some(rest) = msg.strip_prefix("missing field ") {
        let field = rest.trim().trim_matches('`');
        return Some(if field == "problem" {
            "a spec starts with a `[problem]` table giving `name` and `stages`".to_string()
        } else {
            format!("add `{field} = ...` to this table")
        });
    }
    None
}

/// `a string`, `an array`: a TOML type with its article, for messages.
pub(crate) fn a_type(v: &toml::Value) -> String {
    let t = v.type_str();
    let article = if t.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {t}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decl(dim: usize, stages: Option<StageRange>) -> ParamDecl {
        ParamDecl {
            name: "p".into(),
            span: 0..1,
            dim,
            is_vector: dim > 1,
            stages,
            default: vec![0.0; dim * stages.map_or(1, |s| s.len())],
            min: Some(-10.0),
            max: Some(10.0),
            unit: None,
            doc: None,
        }
    }

    fn v(t: &str) -> toml::Value {
        parse_value(t).unwrap()
    }

    #[test]
    fn shapes_and_bounds() {
        let d = decl(2, None);
        assert_eq!(d.values_from(&v("[1, 2.5]")).unwrap(), vec![1.0, 2.5]);
        assert!(d.values_from(&v("[1, 2, 3]")).unwrap_err().contains("got 3 components"));
        assert!(d.values_from(&v("1")).unwrap_err().contains("single number"));
        assert!(d.values_from(&v("[1, nan]")).unwrap_err().contains("NaN"));
        assert!(d.values_from(&v("[1, 11]")).unwrap_err().contains("above the maximum"));
        assert_eq!(human(1e-300), "1e-300");
        assert_eq!(human(2.5), "2.5");
        let s = decl(1, None);
        assert!(s.values_from(&v("-inf")).unwrap_err().contains("infinite"));
        let st = decl(2, Some(StageRange { first: 0, last: 2 }));
        assert_eq!(
            st.values_from(&v("[1, 2]")).unwrap(),
            vec![1.0, 2.0, 1.0, 2.0, 1.0, 2.0]
        );
        assert_eq!(st.values_from(&v("[[1, 2], [3, 4], [5, 6]]")).unwrap().len(), 6);
        assert!(st.values_from(&v("[[1, 2]]")).unwrap_err().contains("1 rows"));
    }

    #[test]
    fn per_stage_lookup() {
        let decls = [decl(2, Some(StageRange { first: 1, last: 3 }))];
        let mut vals = ParamValues::defaults(&decls);
        vals.set(&decls, "p", &v("[[1, 2], [3, 4], [5, 6]]")).unwrap();
        assert_eq!(vals.get(0, 1, Some(2)), 4.0);
        assert!(vals.get(0, 0, Some(9)).is_nan());
        let e = vals.set(&decls, "q", &v("1")).unwrap_err();
        assert!(e.contains("no parameter `q`"), "{e}");
    }
}
