//! A solution read back through the spec: variables by stage, outputs,
//! and how well the constraints hold.

use crate::expr::sym::Env;
use crate::params::ParamValues;
use crate::problem::{Cone, ConicProblem};
use crate::template::ProblemTemplate;

/// One output's value: a vector, or one vector per stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutputValue {
    /// Name from the spec.
    pub name: String,
    /// Unit, if declared.
    pub unit: Option<String>,
    /// First stage, for per-stage outputs.
    pub first_stage: Option<i64>,
    /// Values: one row (no stages) or one row per stage.
    pub values: Vec<Vec<f64>>,
}

struct SolEnv<'a> {
    t: &'a ProblemTemplate,
    params: &'a ParamValues,
    x: &'a [f64],
}

impl Env for SolEnv<'_> {
    fn param(&self, param: usize, comp: usize, stage: Option<i64>) -> f64 {
        self.params.get(param, comp, stage)
    }
    fn var(&self, var: usize, stage: i64, comp: usize) -> f64 {
        self.t
            .layout
            .col(&self.t.vars, var, stage, comp)
            .and_then(|c| self.x.get(c).copied())
            .unwrap_or(f64::NAN)
    }
}

impl ProblemTemplate {
    /// The values of variable `var` at each of its stages.
    pub fn var_values(&self, var: usize, x: &[f64]) -> Vec<Vec<f64>> {
        let v = &self.vars[var];
        v.stages
            .iter()
            .map(|s| {
                (0..v.dim)
                    .map(|c| {
                        self.layout
                            .col(&self.vars, var, s, c)
                            .and_then(|i| x.get(i).copied())
                            .unwrap_or(f64::NAN)
                    })
                    .collect()
            })
            .collect()
    }

    /// Evaluates every output on the solution `x`.
    pub fn outputs(&self, params: &ParamValues, x: &[f64]) -> Vec<OutputValue> {
        let env = SolEnv { t: self, params, x };
        self.outputs
            .iter()
            .map(|o| {
                let row = |k: i64| o.exprs.iter().map(|e| e.eval(&env, k)).collect::<Vec<f64>>();
                OutputValue {
                    name: o.name.clone(),
                    unit: o.unit.clone(),
                    first_stage: o.stages.map(|s| s.first),
                    values: match o.stages {
                        Some(s) => s.iter().map(row).collect(),
                        None => vec![row(0)],
                    },
                }
            })
            .collect()
    }
}

/// The largest violation of Ax + s = b, s ∈ K by the point x, with s chosen
/// as b − Ax: equality rows count |b − Ax|, inequality rows max(0, Ax − b),
/// cones ‖s₁..‖ − s₀ when positive. Absolute, in the problem's units.
pub fn primal_residual(prob: &ConicProblem, x: &[f64]) -> f64 {
    let mut ax = vec![0.0; prob.b.len()];
    prob.a.mul_add(x, &mut ax);
    let s: Vec<f64> = prob.b.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let mut worst: f64 = 0.0;
    let mut at = 0;
    for cone in &prob.cones {
        let block = &s[at..at + cone.dim()];
        let v = match cone {
            Cone::Zero(_) => block.iter().fold(0.0_f64, |m, v| m.max(v.abs())),
            Cone::Nonneg(_) => block.iter().fold(0.0_f64, |m, v| m.max(-v)),
            Cone::Soc(_) => {
                let n = block[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
                (n - block[0]).max(0.0)
            }
        };
        worst = worst.max(v);
        at += cone.dim();
    }
    worst
}

/// The objective ½xᵀPx + qᵀx + c at `x`.
pub fn objective(prob: &ConicProblem, x: &[f64]) -> f64 {
    let mut px = vec![0.0; x.len()];
    // P is stored upper-triangular: add both halves.
    for c in 0..prob.p.ncols {
        for i in prob.p.colptr[c]..prob.p.colptr[c + 1] {
            let r = prob.p.rowval[i];
            let v = prob.p.nzval[i];
            px[r] += v * x[c];
            if r != c {
                px[c] += v * x[r];
            }
        }
    }
    let quad: f64 = x.iter().zip(&px).map(|(a, b)| a * b).sum();
    let lin: f64 = x.iter().zip(&prob.q).map(|(a, b)| a * b).sum();
    0.5 * quad + lin + prob.c
}
