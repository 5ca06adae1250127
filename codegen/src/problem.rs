//! The canonical conic problem for one parameter set:
//! minimise ½xᵀPx + qᵀx + c subject to Ax + s = b, s ∈ K.

use crate::diag::Diagnostic;
use crate::expr::sym::{Env, Sym};
use crate::params::ParamValues;
use crate::template::{ConeKind, ObjectiveKind, ProblemTemplate, Row};

/// A compressed-sparse-column matrix. Structural entries are kept even
/// when their value is zero, so the pattern depends only on the spec.
#[derive(Clone, Debug, PartialEq)]
pub struct CscMatrix {
    /// Rows.
    pub nrows: usize,
    /// Columns.
    pub ncols: usize,
    /// Column starts, `ncols + 1` entries.
    pub colptr: Vec<usize>,
    /// Row of each entry, increasing within a column.
    pub rowval: Vec<usize>,
    /// Value of each entry.
    pub nzval: Vec<f64>,
}

impl CscMatrix {
    /// Builds from (row, col, value) triplets, summing duplicates.
    pub fn from_triplets(nrows: usize, ncols: usize, mut t: Vec<(usize, usize, f64)>) -> Self {
        t.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0; ncols + 1];
        let mut rowval: Vec<usize> = Vec::with_capacity(t.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
        let mut last: Option<(usize, usize)> = None;
        for (r, c, v) in t {
            if last == Some((r, c)) {
                if let Some(x) = nzval.last_mut() {
                    *x += v;
                }
                continue;
            }
            last = Some((r, c));
            rowval.push(r);
            nzval.push(v);
            colptr[c + 1] += 1;
        }
        for c in 0..ncols {
            colptr[c + 1] += colptr[c];
        }
        Self {
            nrows,
            ncols,
            colptr,
            rowval,
            nzval,
        }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }

    /// y += M x.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for (c, xc) in x.iter().enumerate().take(self.ncols) {
            for i in self.colptr[c]..self.colptr[c + 1] {
                y[self.rowval[i]] += self.nzval[i] * xc;
            }
        }
    }
}

/// One cone of K, by dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Cone {
    /// {0}ⁿ
    Zero(usize),
    /// ℝ₊ⁿ
    Nonneg(usize),
    /// {(t, x) : ‖x‖ ≤ t}
    Soc(usize),
}

impl Cone {
    /// Dimension.
    pub fn dim(&self) -> usize {
        match *self {
            Self::Zero(d) | Self::Nonneg(d) | Self::Soc(d) => d,
        }
    }
}

/// The conic problem handed to a solver.
#[derive(Clone, Debug, PartialEq)]
pub struct ConicProblem {
    /// Upper triangle of P.
    pub p: CscMatrix,
    /// Linear cost.
    pub q: Vec<f64>,
    /// Constant cost (from `sum_squares` and constant `minimize` terms).
    pub c: f64,
    /// Constraint matrix.
    pub a: CscMatrix,
    /// Right-hand side.
    pub b: Vec<f64>,
    /// Cones, in row order; consecutive zero and nonnegative blocks merged.
    pub cones: Vec<Cone>,
}

struct Values<'a>(&'a ParamValues);

impl Env for Values<'_> {
    fn param(&self, param: usize, comp: usize, stage: Option<i64>) -> f64 {
        self.0.get(param, comp, stage)
    }
    fn var(&self, _var: usize, _stage: i64, _comp: usize) -> f64 {
        f64::NAN
    }
}

impl ProblemTemplate {
    fn eval_checked(&self, s: &Sym, env: &Values, k: i64, what: &dyn Fn() -> String) -> Result<f64, Diagnostic> {
        let v = s.eval(env, k);
        if v.is_finite() {
            return Ok(v);
        }
        let kind = if v.is_nan() { "NaN" } else { "infinite" };
        Err(self
            .source
            .error(s.span.clone(), format!("{} evaluates to {kind} with these parameter values", what()))
            .with_label(format!("{kind} here"))
            .with_help("check the parameter values: a logarithm or square root of a negative number, or a division by zero, gives NaN or infinity"))
    }

    fn eval_row(
        &self,
        row: &Row,
        env: &Values,
        k: i64,
        what: &str,
        triplets: &mut Vec<(usize, usize, f64)>,
        r: usize,
    ) -> Result<f64, Diagnostic> {
        let at = |stage: i64| {
            if stage == k {
                format!("k = {k}")
            } else {
                format!("stage {stage}")
            }
        };
        for (v, coef) in &row.a {
            let stage = v.stage.at(k);
            let col = self.layout.col(&self.vars, v.var, stage, v.comp).ok_or_else(|| {
                Diagnostic::new(format!(
                    "internal error: `{}` has no column at stage {stage}",
                    self.vars[v.var].name
                ))
            })?;
            let var = &self.vars[v.var];
            let comp = if var.dim > 1 {
                format!("[{}]", v.comp)
            } else {
                String::new()
            };
            let name = format!("{}[{stage}]{comp}", var.name);
            let x = self.eval_checked(coef, env, k, &|| {
                format!("the coefficient of `{name}` in {what} at {}", at(k))
            })?;
            triplets.push((r, col, x));
        }
        self.eval_checked(&row.b, env, k, &|| format!("the constant term of {what} at {}", at(k)))
    }

    /// Evaluates every coefficient for `values` and assembles the problem.
    /// A coefficient that evaluates to NaN or infinity is an error naming
    /// the constraint, the stage and the expression.
    pub fn instantiate(&self, values: &ParamValues) -> Result<ConicProblem, Diagnostic> {
        let env = Values(values);
        let m = self.num_rows();
        let n = self.num_cols();
        let mut at = Vec::new();
        let mut b = Vec::with_capacity(m);
        let mut cones: Vec<Cone> = Vec::new();
        for &(ci, k) in &self.blocks {
            let c = &self.constraints[ci];
            let what = format!("constraint `{}`", c.name);
            for row in &c.rows {
                let r = b.len();
                b.push(self.eval_row(row, &env, k, &what, &mut at, r)?);
            }
            let d = c.rows.len();
            match (c.cone, cones.last_mut()) {
                (ConeKind::Zero, Some(Cone::Zero(prev))) | (ConeKind::Nonneg, Some(Cone::Nonneg(prev))) => *prev += d,
                (ConeKind::Zero, _) => cones.push(Cone::Zero(d)),
                (ConeKind::Nonneg, _) => cones.push(Cone::Nonneg(d)),
                (ConeKind::Soc, _) => cones.push(Cone::Soc(d)),
            }
        }
        let mut q = vec![0.0; n];
        let mut pt = Vec::new();
        let mut constant = 0.0;
        for term in &self.objective {
            let what = format!("objective `{}`", term.name);
            let ks: Vec<i64> = term.stages.map_or_else(|| vec![0], |s| s.iter().collect());
            for k in ks {
                match &term.kind {
                    ObjectiveKind::Linear(row) => {
                        let mut t = Vec::new();
                        // Row form is a·x + s = b with a = -c; the cost is c·x + b.
                        constant += self.eval_row(row, &env, k, &what, &mut t, 0)?;
                        for (_, col, v) in t {
                            q[col] -= v;
                        }
                    }
                    ObjectiveKind::SumSquares(rows) => {
                        for row in rows {
                            let mut t = Vec::new();
                            let f = self.eval_row(row, &env, k, &what, &mut t, 0)?;
                            // residual e = F x + f with F = -a.
                            for &(_, ci, vi) in &t {
                                q[ci] += -2.0 * f * vi;
                                for &(_, cj, vj) in &t {
                                    if ci <= cj {
                                        pt.push((ci, cj, 2.0 * vi * vj));
                                    }
                                }
                            }
                            constant += f * f;
                        }
                    }
                }
            }
        }
        Ok(ConicProblem {
            p: CscMatrix::from_triplets(n, n, pt),
            q,
            c: constant,
            a: CscMatrix::from_triplets(m, n, at),
            b,
            cones,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triplets_sum_duplicates_and_keep_zeros() {
        let m = CscMatrix::from_triplets(2, 2, vec![(1, 0, 1.0), (0, 0, 2.0), (1, 0, 3.0), (0, 1, 0.0)]);
        assert_eq!(m.colptr, vec![0, 2, 3]);
        assert_eq!(m.rowval, vec![0, 1, 0]);
        assert_eq!(m.nzval, vec![2.0, 4.0, 0.0]);
        let mut y = vec![0.0; 2];
        m.mul_add(&[1.0, 5.0], &mut y);
        assert_eq!(y, vec![2.0, 4.0]);
    }
}
