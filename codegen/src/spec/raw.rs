//! The spec file as TOML sees it, with spans, before any checking.

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{MapAccess, Visitor};
use toml::Spanned;

/// A TOML table kept in file order (the order of parameters and variables
/// is the order of the generated API).
#[derive(Debug)]
pub struct Ordered<V>(pub Vec<(Spanned<String>, V)>);

impl<V> Default for Ordered<V> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V_<V>(PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for V_<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<Spanned<String>, V>()? {
                    out.push((k, v));
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(V_(PhantomData))
    }
}

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    pub problem: Spanned<RawProblem>,
    #[serde(default)]
    pub options: Option<Spanned<RawOptions>>,
    #[serde(default)]
    pub parameters: Ordered<Spanned<RawParam>>,
    #[serde(default)]
    pub definitions: Ordered<Spanned<String>>,
    #[serde(default)]
    pub variables: Ordered<Spanned<RawVar>>,
    #[serde(default)]
    pub dynamics: Vec<Spanned<RawConstraint>>,
    #[serde(default)]
    pub constraints: Vec<Spanned<RawConstraint>>,
    #[serde(default)]
    pub objective: Vec<Spanned<RawObjective>>,
    #[serde(default)]
    pub outputs: Ordered<Spanned<RawOutput>>,
}

/// `[problem]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProblem {
    pub name: Spanned<String>,
    pub stages: Spanned<i64>,
    #[serde(default)]
    pub doc: Option<String>,
}

/// `[options]`: generator settings.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOptions {
    #[serde(default)]
    pub scalar: Option<Spanned<String>>,
    #[serde(default)]
    pub strategy: Option<Spanned<String>>,
    #[serde(default)]
    pub tol_gap_abs: Option<Spanned<f64>>,
    #[serde(default)]
    pub tol_gap_rel: Option<Spanned<f64>>,
    #[serde(default)]
    pub tol_feas: Option<Spanned<f64>>,
    #[serde(default)]
    pub max_iter: Option<Spanned<i64>>,
}

/// One entry of `[parameters]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawParam {
    pub default: Spanned<toml::Value>,
    #[serde(default)]
    pub dim: Option<Spanned<i64>>,
    #[serde(default)]
    pub stages: Option<Spanned<String>>,
    #[serde(default)]
    pub min: Option<Spanned<f64>>,
    #[serde(default)]
    pub max: Option<Spanned<f64>>,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub doc: Option<String>,
}

/// One entry of `[variables]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVar {
    #[serde(default)]
    pub dim: Option<Spanned<i64>>,
    pub stages: Spanned<String>,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub doc: Option<String>,
}

/// One `[[dynamics]]` or `[[constraints]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraint {
    pub name: Spanned<String>,
    #[serde(rename = "expr")]
    pub expr: Spanned<String>,
    #[serde(default)]
    pub stages: Option<Spanned<String>>,
    #[serde(default)]
    pub thesis: Option<String>,
    #[serde(default)]
    pub doc: Option<String>,
}

/// One `[[objective]]` term.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObjective {
    #[serde(default)]
    pub name: Option<Spanned<String>>,
    #[serde(default)]
    pub minimize: Option<Spanned<String>>,
    #[serde(default)]
    pub sum_squares: Option<Spanned<String>>,
    #[serde(default)]
    pub stages: Option<Spanned<String>>,
    #[serde(default)]
    pub doc: Option<String>,
}

/// One entry of `[outputs]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub expr: Spanned<String>,
    #[serde(default)]
    pub stages: Option<Spanned<String>>,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub doc: Option<String>,
}
