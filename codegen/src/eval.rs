//! The coefficient program of a generated solver: every entry of P, q, A
//! and b as an expression of the parameters and the stage index, grouped by
//! constraint (or objective term) so the emitted code loops over stages.
//!
//! Entries of A are stored constraint by constraint, stage by stage, row by
//! row (not in CSC order): the entries of one constraint then sit at
//! `first + (k - k0)·per_stage + j`, an affine function of `k`, and the
//! emitted loop needs no index table. Rows of A (and so b and the cones) are
//! in the same order as [`ProblemTemplate::instantiate`]'s.

use std::collections::HashMap;

use crate::diag::Diagnostic;
use crate::expr::sym::{Sym, VarRef};
use crate::template::{ConeKind, ObjectiveKind, ProblemTemplate};

/// Where one coefficient goes, stage by stage.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Targets(pub Vec<usize>);

impl Targets {
    /// `(base, stride)` when the target is `base + i·stride` for loop
    /// iteration `i`, with a nonzero stride or a single iteration.
    pub fn affine(&self) -> Option<(usize, usize)> {
        let v = &self.0;
        let first = *v.first()?;
        if v.len() == 1 {
            return Some((first, 0));
        }
        let stride = v[1].checked_sub(first)?;
        if stride == 0 {
            return None;
        }
        v.windows(2)
            .all(|w| w[1].checked_sub(w[0]) == Some(stride))
            .then_some((first, stride))
    }
}

/// A coefficient and where it is added, stage by stage.
#[derive(Clone, Debug)]
pub struct Coef {
    /// Its value.
    pub value: Sym,
    /// The entry it is added to, at each stage of the loop.
    pub targets: Targets,
}

/// One constraint of the spec, for all its stages.
#[derive(Clone, Debug)]
pub struct ConstraintEval {
    /// Index in the template's constraints.
    pub constraint: usize,
    /// The stages `k` of the loop, ascending and contiguous.
    pub stages: Vec<i64>,
    /// Entries of A (added to `a`).
    pub a: Vec<Coef>,
    /// Right-hand sides (stored into `b`).
    pub b: Vec<Coef>,
}

/// A pair of coefficients of a `sum_squares` row whose product enters P.
#[derive(Clone, Debug)]
pub struct Pair {
    /// Index of the first coefficient in the row.
    pub i: usize,
    /// Index of the second.
    pub j: usize,
    /// Entry of P at each stage.
    pub targets: Targets,
}

/// One row of a `sum_squares` term: residual e = F x + f.
#[derive(Clone, Debug)]
pub struct SquareRow {
    /// Coefficients of the row form (−F), each with the column of q it
    /// adds −2·f·v to.
    pub coefs: Vec<Coef>,
    /// The constant f.
    pub f: Sym,
    /// Products 2·vᵢ·vⱼ added to P.
    pub pairs: Vec<Pair>,
}

/// One objective term, for all its stages.
#[derive(Clone, Debug)]
pub struct ObjectiveEval {
    /// Index in the template's objective.
    pub term: usize,
    /// Stages of the loop.
    pub stages: Vec<i64>,
    /// Linear coefficients of the row form: q[col] −= value.
    pub linear: Vec<Coef>,
    /// `sum_squares` rows.
    pub squares: Vec<SquareRow>,
}

/// One cone of K.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConeBlock {
    /// Kind.
    pub kind: ConeKind,
    /// First row.
    pub offset: usize,
    /// Rows.
    pub dim: usize,
}

/// The whole program.
#[derive(Clone, Debug)]
pub struct EvalProgram {
    /// Variables.
    pub n: usize,
    /// Rows of A.
    pub m: usize,
    /// (row, column) of each stored entry of A.
    pub a_entries: Vec<(usize, usize)>,
    /// (row, column), row ≤ column, of each stored entry of P.
    pub p_entries: Vec<(usize, usize)>,
    /// Constraints.
    pub constraints: Vec<ConstraintEval>,
    /// Objective terms.
    pub objective: Vec<ObjectiveEval>,
    /// Cones, consecutive zero and nonnegative blocks merged.
    pub cones: Vec<ConeBlock>,
    /// Stage of each column.
    pub col_stage: Vec<i64>,
    /// Stage of each row: the earliest stage among its variables.
    pub row_stage: Vec<i64>,
}

impl EvalProgram {
    /// Builds the program of `t`.
    pub fn new(t: &ProblemTemplate) -> Result<Self, Diagnostic> {
        let n = t.num_cols();
        let col = |v: &VarRef, k: i64| -> Result<usize, Diagnostic> {
            let stage = v.stage.at(k);
            t.layout.col(&t.vars, v.var, stage, v.comp).ok_or_else(|| {
                Diagnostic::new(format!(
                    "internal error: `{}` has no column at stage {stage}",
                    t.vars[v.var].name
                ))
            })
        };
        let mut col_stage = vec![0; n];
        for (vi, v) in t.vars.iter().enumerate() {
            for s in v.stages.iter() {
                for c in 0..v.dim {
                    if let Some(j) = t.layout.col(&t.vars, vi, s, c) {
                        col_stage[j] = s;
                    }
                }
            }
        }

        // Row of the first row of each block, and the cones.
        let mut block_row: HashMap<(usize, i64), usize> = HashMap::new();
        let mut cones: Vec<ConeBlock> = Vec::new();
        let mut m = 0;
        for &(ci, k) in &t.blocks {
            let c = &t.constraints[ci];
            block_row.insert((ci, k), m);
            let d = c.rows.len();
            match (c.cone, cones.last_mut()) {
                (ConeKind::Zero, Some(prev)) | (ConeKind::Nonneg, Some(prev))
                    if prev.kind == c.cone && prev.kind != ConeKind::Soc =>
                {
                    prev.dim += d
                }
                _ => cones.push(ConeBlock {
                    kind: c.cone,
                    offset: m,
                    dim: d,
                }),
            }
            m += d;
        }

        let mut a_entries = Vec::new();
        let mut row_stage = vec![i64::MAX; m];
        let mut constraints = Vec::new();
        for (ci, c) in t.constraints.iter().enumerate() {
            let stages: Vec<i64> = match c.stages {
                Some(r) => r.iter().collect(),
                None => vec![0],
            };
            let per_row: usize = c.rows.iter().map(|r| r.a.len()).sum();
            let mut a: Vec<Coef> = Vec::with_capacity(per_row);
            let mut b: Vec<Coef> = c
                .rows
                .iter()
                .map(|r| Coef {
                    value: r.b.clone(),
                    targets: Targets(Vec::new()),
                })
                .collect();
            for row in &c.rows {
                for (_, coef) in &row.a {
                    a.push(Coef {
                        value: coef.clone(),
                        targets: Targets(Vec::new()),
                    });
                }
            }
            for &k in &stages {
                let r0 = *block_row
                    .get(&(ci, k))
                    .ok_or_else(|| Diagnostic::new(format!("internal error: no block for `{}` at {k}", c.name)))?;
                let mut seen: HashMap<(usize, usize), usize> = HashMap::new();
                let mut j = 0;
                for (ri, row) in c.rows.iter().enumerate() {
                    let r = r0 + ri;
                    b[ri].targets.0.push(r);
                    for (v, _) in &row.a {
                        let cj = col(v, k)?;
                        row_stage[r] = row_stage[r].min(col_stage[cj]);
                        let e = *seen.entry((r, cj)).or_insert_with(|| {
                            a_entries.push((r, cj));
                            a_entries.len() - 1
                        });
                        a[j].targets.0.push(e);
                        j += 1;
                    }
                }
            }
            constraints.push(ConstraintEval {
                constraint: ci,
                stages,
                a,
                b,
            });
        }
        for s in &mut row_stage {
            if *s == i64::MAX {
                *s = 0;
            }
        }

        let mut p_index: HashMap<(usize, usize), usize> = HashMap::new();
        let mut p_entries = Vec::new();
        let mut objective = Vec::new();
        for (ti, term) in t.objective.iter().enumerate() {
            let stages: Vec<i64> = term.stages.map_or_else(|| vec![0], |s| s.iter().collect());
            let mut ev = ObjectiveEval {
                term: ti,
                stages: stages.clone(),
                linear: Vec::new(),
                squares: Vec::new(),
            };
            match &term.kind {
                ObjectiveKind::Linear(row) => {
                    for (v, coef) in &row.a {
                        let targets = stages.iter().map(|&k| col(v, k)).collect::<Result<Vec<_>, _>>()?;
                        ev.linear.push(Coef {
                            value: coef.clone(),
                            targets: Targets(targets),
                        });
                    }
                }
                ObjectiveKind::SumSquares(rows) => {
                    for row in rows {
                        let mut coefs = Vec::new();
                        let mut cols: Vec<Vec<usize>> = Vec::new();
                        for (v, coef) in &row.a {
                            let targets = stages.iter().map(|&k| col(v, k)).collect::<Result<Vec<_>, _>>()?;
                            cols.push(targets.clone());
                            coefs.push(Coef {
                                value: coef.clone(),
                                targets: Targets(targets),
                            });
                        }
                        let mut pairs = Vec::new();
                        for i in 0..cols.len() {
                            for j in 0..cols.len() {
                                let mut targets = Vec::with_capacity(stages.len());
                                for (&ci, &cj) in cols[i].iter().zip(&cols[j]) {
                                    // Same rule as `instantiate`: pairs with ci ≤ cj; a
                                    // stage where the pair is skipped gets no target.
                                    if ci > cj {
                                        targets.push(usize::MAX);
                                        continue;
                                    }
                                    let e = *p_index.entry((ci, cj)).or_insert_with(|| {
                                        p_entries.push((ci, cj));
                                        p_entries.len() - 1
                                    });
                                    targets.push(e);
                                }
                                let keep = targets.iter().any(|&e| e != usize::MAX);
                                if keep {
                                    pairs.push(Pair {
                                        i,
                                        j,
                                        targets: Targets(targets),
                                    });
                                }
                            }
                        }
                        ev.squares.push(SquareRow {
                            coefs,
                            f: row.b.clone(),
                            pairs,
                        });
                    }
                }
            }
            objective.push(ev);
        }
        Ok(Self {
            n,
            m,
            a_entries,
            p_entries,
            constraints,
            objective,
            cones,
            col_stage,
            row_stage,
        })
    }
}
