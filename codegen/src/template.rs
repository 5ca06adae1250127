//! The compiled spec: a stage-structured parametric SOCP whose sparsity is
//! fixed and whose coefficients are expressions of the parameters.

use crate::diag::{SourceFile, Span};
use crate::expr::sym::{Sym, VarRef};
use crate::params::ParamDecl;
use crate::spec::stages::StageRange;

/// Scalar type of the generated solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scalar {
    /// 64-bit floats (default).
    F64,
    /// 32-bit floats.
    F32,
}

/// How the generated factorisation is unrolled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Let the generator choose by size.
    Auto,
    /// Straight-line code for the whole factorisation.
    Full,
    /// A loop over stages around one stage's unrolled block.
    Stage,
}

/// Generator options from `[options]`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Options {
    /// Scalar type.
    pub scalar: Scalar,
    /// Unrolling strategy.
    pub strategy: Strategy,
    /// The generated solver's default absolute gap tolerance (its
    /// `SETTINGS`), if the spec sets one; else the runtime's for the scalar.
    pub tol_gap_abs: Option<f64>,
    /// Default relative gap tolerance, if the spec sets one.
    pub tol_gap_rel: Option<f64>,
    /// Default feasibility tolerance, if the spec sets one.
    pub tol_feas: Option<f64>,
    /// Default iteration limit, if the spec sets one.
    pub max_iter: Option<u32>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            scalar: Scalar::F64,
            strategy: Strategy::Auto,
            tol_gap_abs: None,
            tol_gap_rel: None,
            tol_feas: None,
            max_iter: None,
        }
    }
}

/// A declared per-stage variable.
#[derive(Clone, Debug, PartialEq)]
pub struct VarDecl {
    /// Name.
    pub name: String,
    /// Where it is declared.
    pub span: Span,
    /// Components per stage.
    pub dim: usize,
    /// The stages it exists on.
    pub stages: StageRange,
    /// Unit, for reports.
    pub unit: Option<String>,
    /// What it is.
    pub doc: Option<String>,
}

/// The cone a constraint's rows belong to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum ConeKind {
    /// Equalities: s = 0.
    Zero,
    /// Inequalities: s ≥ 0, one row each.
    Nonneg,
    /// A second-order cone: s₀ ≥ ‖s₁..‖.
    Soc,
}

/// One row `a·x + s = b` of the canonical form, `a` and `b` as expressions.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Coefficients of A in this row, sorted by variable, none repeated.
    pub a: Vec<(VarRef, Sym)>,
    /// The right-hand side.
    pub b: Sym,
}

/// Whether an entry came from `[[dynamics]]` or `[[constraints]]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Section {
    /// `[[dynamics]]`
    Dynamics,
    /// `[[constraints]]`
    Constraints,
}

/// A compiled constraint: its rows for a generic stage `k`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// Name from the spec.
    pub name: String,
    /// Which section it came from.
    pub section: Section,
    /// The span of the expression (for data errors).
    pub span: Span,
    /// The cone of its rows (a SOC constraint is one cone of `rows.len()`).
    pub cone: ConeKind,
    /// Stages it is instantiated at; `None` means once, with no `k`.
    pub stages: Option<StageRange>,
    /// The rows, in cone order.
    pub rows: Vec<Row>,
    /// The thesis table 3.1 id, if given.
    pub thesis: Option<String>,
    /// What it is.
    pub doc: Option<String>,
}

/// A compiled objective term.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectiveTerm {
    /// Name, for reports.
    pub name: String,
    /// The span of the expression.
    pub span: Span,
    /// Stages it is summed over; `None` means once.
    pub stages: Option<StageRange>,
    /// Linear or least-squares.
    pub kind: ObjectiveKind,
    /// What it is.
    pub doc: Option<String>,
}

/// The two kinds of objective terms.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectiveKind {
    /// `minimize = "c·x + d"`: the affine scalar `a·x + b` (in `Row` form,
    /// `b` the constant).
    Linear(Row),
    /// `sum_squares = "F x + f"`: ‖F x + f‖², one `Row` per component.
    SumSquares(Vec<Row>),
}

/// A named output: an expression of the solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Name.
    pub name: String,
    /// Components (nonlinear expressions of variables are allowed).
    pub exprs: Vec<Sym>,
    /// Stages, for an output evaluated at every stage of a range.
    pub stages: Option<StageRange>,
    /// Unit, for reports.
    pub unit: Option<String>,
    /// What it is.
    pub doc: Option<String>,
}

/// Where each (variable, stage) block of the solution vector lives.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// `base[var][stage - first]`: the column of component 0.
    pub base: Vec<Vec<usize>>,
    /// Total number of columns.
    pub n: usize,
}

impl Layout {
    /// Stage-major layout: all variables of stage 0, then stage 1, …
    pub fn stage_major(vars: &[VarDecl], stages: i64) -> Self {
        let mut base: Vec<Vec<usize>> = vars.iter().map(|v| Vec::with_capacity(v.stages.len())).collect();
        let mut n = 0;
        for s in 0..=stages {
            for (i, v) in vars.iter().enumerate() {
                if v.stages.contains(s) {
                    base[i].push(n);
                    n += v.dim;
                }
            }
        }
        Self { base, n }
    }

    /// The column of `var` component `comp` at `stage`, if it exists.
    pub fn col(&self, vars: &[VarDecl], var: usize, stage: i64, comp: usize) -> Option<usize> {
        let v = vars.get(var)?;
        if !v.stages.contains(stage) || comp >= v.dim {
            return None;
        }
        Some(self.base[var][(stage - v.stages.first) as usize] + comp)
    }
}

/// A spec compiled against its parameters: everything needed to build the
/// conic problem for any parameter values, and to generate a solver.
#[derive(Clone, Debug)]
pub struct ProblemTemplate {
    /// Problem name (the generated module's name).
    pub name: String,
    /// Description from `[problem] doc`.
    pub doc: Option<String>,
    /// Number of stages N; stage indices run 0..=N.
    pub stages: i64,
    /// The spec file.
    pub source: SourceFile,
    /// Generator options.
    pub options: Options,
    /// Parameters in declaration order.
    pub params: Vec<ParamDecl>,
    /// Variables in declaration order.
    pub vars: Vec<VarDecl>,
    /// Column layout.
    pub layout: Layout,
    /// Dynamics first, then constraints, in spec order.
    pub constraints: Vec<Constraint>,
    /// Objective terms.
    pub objective: Vec<ObjectiveTerm>,
    /// Outputs.
    pub outputs: Vec<Output>,
    /// Row blocks in row order: (constraint index, k).
    pub blocks: Vec<(usize, i64)>,
}

impl ProblemTemplate {
    /// The stage a constraint instance is filed under for row ordering:
    /// its `k`, or for a one-off constraint the first stage it touches.
    pub(crate) fn order_blocks(constraints: &[Constraint]) -> Vec<(usize, i64)> {
        let mut keyed: Vec<(i64, usize, i64)> = Vec::new();
        for (ci, c) in constraints.iter().enumerate() {
            match c.stages {
                Some(r) => keyed.extend(r.iter().map(|k| (k, ci, k))),
                None => {
                    let first = c
                        .rows
                        .iter()
                        .flat_map(|r| r.a.iter().map(|(v, _)| v.stage.at(0)))
                        .min()
                        .unwrap_or(0);
                    keyed.push((first, ci, 0));
                }
            }
        }
        keyed.sort_by_key(|&(s, ci, _)| (s, ci));
        keyed.into_iter().map(|(_, ci, k)| (ci, k)).collect()
    }

    /// Number of rows of A.
    pub fn num_rows(&self) -> usize {
        self.blocks.iter().map(|&(c, _)| self.constraints[c].rows.len()).sum()
    }

    /// Number of columns (decision variables).
    pub fn num_cols(&self) -> usize {
        self.layout.n
    }

    /// Index of the variable called `name`.
    pub fn var_index(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }
}
