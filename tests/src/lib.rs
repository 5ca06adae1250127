//! Shared helpers for the integration tests in this directory.

use std::path::{Path, PathBuf};

use codegen::diag::{Diagnostic, SourceFile};
use codegen::oracle::{self, OracleResult, OracleSettings};
use codegen::params::ParamValues;
use codegen::problem::ConicProblem;
use codegen::template::ProblemTemplate;

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Loads `spec/<name>.toml`, panicking with the rendered diagnostic.
pub fn spec(name: &str) -> ProblemTemplate {
    let path = root().join("spec").join(format!("{name}.toml"));
    codegen::spec::load(&path).unwrap_or_else(|d| panic!("{d}"))
}

/// The spec's defaults, then `spec/params/<file>.toml` files, then
/// `NAME=VALUE` overrides.
pub fn values(t: &ProblemTemplate, files: &[&str], overrides: &[&str]) -> ParamValues {
    let mut v = ParamValues::defaults(&t.params);
    for f in files {
        let path = root().join("spec/params").join(format!("{f}.toml"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        v.apply_file(&t.params, &SourceFile::new(format!("spec/params/{f}.toml"), text))
            .unwrap_or_else(|d: Diagnostic| panic!("{d}"));
    }
    for o in overrides {
        v.apply_arg(&t.params, o).unwrap_or_else(|d| panic!("{d}"));
    }
    v
}

/// A solved instance: template, parameter values, problem and result.
pub struct Solved {
    /// The compiled spec.
    pub t: ProblemTemplate,
    /// Parameter values used.
    pub values: ParamValues,
    /// The conic problem.
    pub prob: ConicProblem,
    /// clarabel's answer at reference tolerances.
    pub res: OracleResult,
}

impl Solved {
    /// Values of variable `name` at each of its stages.
    pub fn var(&self, name: &str) -> Vec<Vec<f64>> {
        let i = self.t.var_index(name).unwrap_or_else(|| panic!("no variable `{name}`"));
        self.t.var_values(i, &self.res.x)
    }

    /// The value of parameter `name` (all components).
    pub fn param(&self, name: &str) -> Vec<f64> {
        let i = self
            .t
            .params
            .iter()
            .position(|p| p.name == name)
            .unwrap_or_else(|| panic!("no parameter `{name}`"));
        self.values.values[i].clone()
    }
}

/// Solves `spec/<name>.toml` with parameter files and overrides, with
/// clarabel at reference tolerances (1e-10).
pub fn solve(name: &str, files: &[&str], overrides: &[&str]) -> Solved {
    let t = spec(name);
    let values = values(&t, files, overrides);
    let prob = t.instantiate(&values).unwrap_or_else(|d| panic!("{d}"));
    let res = oracle::solve(&prob, &OracleSettings::reference());
    Solved { t, values, prob, res }
}

/// Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
