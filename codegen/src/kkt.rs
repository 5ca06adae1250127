//! KKT analysis: the pattern of the quasi-definite KKT matrix
//! [P + δI, Aᵀ; A, −(WᵀW + δI)] (dense blocks for second-order cones), a
//! fill-reducing pivot order, and the symbolic LDLᵀ factor from faer.
//!
//! The pivot order is stage-wise, rows first: for each stage its inequality
//! and cone rows, then its variables, then its equality rows. Its factor is
//! about as sparse as AMD's and its pattern repeats stage after stage, which
//! is what lets [`crate::schedule`] emit one loop body per repeating stage.
//! faer's AMD is computed beside it as a check and used when the spec has
//! no stage structure to exploit.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::SymbolicSparseColMat;
use faer::sparse::linalg::{amd, cholesky::simplicial};

use crate::diag::Diagnostic;
use crate::eval::EvalProgram;
use crate::template::ConeKind;

/// Which pivot order a factor uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Ordering {
    /// Stage-wise, inequality and cone rows first, then variables, then
    /// equality rows of each stage.
    Stage,
    /// faer's approximate minimum degree.
    Amd,
}

/// The symbolic factor of the permuted KKT matrix.
#[derive(Clone, Debug)]
pub struct Symbolic {
    /// The order.
    pub ordering: Ordering,
    /// `perm[p]`: the KKT index at pivot position `p`.
    pub perm: Vec<usize>,
    /// `iperm[i]`: the pivot position of KKT index `i`.
    pub iperm: Vec<usize>,
    /// Start of each column of L in the factor storage (dimension + 1).
    pub col_ptr: Vec<usize>,
    /// Row (pivot position) of each stored entry; each column starts with
    /// its diagonal, then the strictly lower rows in increasing order.
    pub row_idx: Vec<usize>,
    /// Elimination tree: parent of each pivot position, `None` at roots.
    pub etree: Vec<Option<usize>>,
}

impl Symbolic {
    /// KKT dimension.
    pub fn dim(&self) -> usize {
        self.perm.len()
    }

    /// Entries of L below the diagonal.
    pub fn nnz_l(&self) -> usize {
        self.row_idx.len() - self.dim()
    }

    /// Multiply-adds of one numeric factorisation: Σ c(c+1)/2 over the
    /// strictly lower column counts c, plus one division per entry.
    pub fn flops(&self) -> usize {
        (0..self.dim())
            .map(|j| {
                let c = self.col_ptr[j + 1] - self.col_ptr[j] - 1;
                c * (c + 1) / 2 + c
            })
            .sum()
    }

    /// Position in the factor storage of KKT entry (i, j), either triangle.
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let (pi, pj) = (self.iperm[i], self.iperm[j]);
        let (row, col) = if pi >= pj { (pi, pj) } else { (pj, pi) };
        let start = self.col_ptr[col];
        let rows = &self.row_idx[start..self.col_ptr[col + 1]];
        rows.binary_search(&row).ok().map(|o| start + o)
    }
}

/// The KKT pattern of one spec and its symbolic factor.
#[derive(Clone, Debug)]
pub struct Kkt {
    /// Variables.
    pub n: usize,
    /// Rows of A.
    pub m: usize,
    /// Strictly lower entries (i > j) of the KKT matrix, original indices.
    pub lower: Vec<(usize, usize)>,
    /// The factor used.
    pub symbolic: Symbolic,
    /// AMD's factor, for comparison.
    pub amd: Symbolic,
    /// Stage-wise factor, for comparison (also when AMD is used).
    pub stage: Symbolic,
    /// Pivot positions of each stage group, in order (one group for AMD).
    pub groups: Vec<std::ops::Range<usize>>,
}

impl Kkt {
    /// Analyses the KKT matrix of `prog`.
    pub fn analyse(prog: &EvalProgram) -> Result<Self, Diagnostic> {
        let (n, m) = (prog.n, prog.m);
        let dim = n + m;
        let mut lower: Vec<(usize, usize)> = Vec::new();
        for &(r, c) in &prog.p_entries {
            if r != c {
                lower.push((c.max(r), c.min(r)));
            }
        }
        for &(r, c) in &prog.a_entries {
            lower.push((n + r, c));
        }
        for cone in prog.cones.iter().filter(|c| c.kind == ConeKind::Soc) {
            for i in 0..cone.dim {
                for j in 0..i {
                    lower.push((n + cone.offset + i, n + cone.offset + j));
                }
            }
        }
        lower.sort_unstable();
        lower.dedup();

        let stage_perm = stage_order(prog);
        let stage = symbolic(dim, &lower, stage_perm, Ordering::Stage)?;
        let amd = symbolic(dim, &lower, amd_order(dim, &lower)?, Ordering::Amd)?;
        let stages_exist = prog.col_stage.iter().any(|&s| s != prog.col_stage[0]);
        let use_stage = stages_exist && stage.flops() <= amd.flops() * 2;
        let symbolic = if use_stage { stage.clone() } else { amd.clone() };
        let groups = if use_stage {
            stage_groups(prog, &symbolic.perm)
        } else {
            std::iter::once(0..dim).collect()
        };
        Ok(Self {
            n,
            m,
            lower,
            symbolic,
            amd,
            stage,
            groups,
        })
    }

    /// KKT dimension.
    pub fn dim(&self) -> usize {
        self.n + self.m
    }
}

/// Stage of each KKT index and its rank inside the stage: inequality and
/// cone rows (0), variables (1), equality rows (2).
fn stage_key(prog: &EvalProgram, i: usize) -> (i64, u8) {
    if i < prog.n {
        return (prog.col_stage[i], 1);
    }
    let r = i - prog.n;
    let zero = prog
        .cones
        .iter()
        .any(|c| c.kind == ConeKind::Zero && (c.offset..c.offset + c.dim).contains(&r));
    (prog.row_stage[r], if zero { 2 } else { 0 })
}

fn stage_order(prog: &EvalProgram) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..prog.n + prog.m).collect();
    perm.sort_by_key(|&i| (stage_key(prog, i), i));
    perm
}

fn stage_groups(prog: &EvalProgram, perm: &[usize]) -> Vec<std::ops::Range<usize>> {
    let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
    let mut last = None;
    for (p, &i) in perm.iter().enumerate() {
        let s = stage_key(prog, i).0;
        if last == Some(s) {
            if let Some(g) = groups.last_mut() {
                g.end = p + 1;
            }
        } else {
            groups.push(p..p + 1);
            last = Some(s);
        }
    }
    groups
}

fn internal(what: &str, e: impl std::fmt::Debug) -> Diagnostic {
    Diagnostic::new(format!("internal error in the KKT analysis ({what}): {e:?}"))
}

/// Upper triangle (row ≤ column) of the matrix permuted by `perm`, CSC.
fn permuted_upper(dim: usize, lower: &[(usize, usize)], iperm: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut cols: Vec<Vec<usize>> = (0..dim).map(|j| vec![j]).collect();
    for &(i, j) in lower {
        let (pi, pj) = (iperm[i], iperm[j]);
        cols[pi.max(pj)].push(pi.min(pj));
    }
    let mut col_ptr = Vec::with_capacity(dim + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for mut c in cols {
        c.sort_unstable();
        row_idx.extend(c);
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

fn amd_order(dim: usize, lower: &[(usize, usize)]) -> Result<Vec<usize>, Diagnostic> {
    let ident: Vec<usize> = (0..dim).collect();
    let (col_ptr, row_idx) = permuted_upper(dim, lower, &ident);
    let nnz = row_idx.len();
    let a = SymbolicSparseColMat::<usize>::new_checked(dim, dim, col_ptr, None, row_idx);
    let mut perm = vec![0usize; dim];
    let mut perm_inv = vec![0usize; dim];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(dim, nnz)).map_err(|e| internal("AMD scratch", e))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        a.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| internal("AMD", e))?;
    Ok(perm)
}

fn symbolic(
    dim: usize,
    lower: &[(usize, usize)],
    perm: Vec<usize>,
    ordering: Ordering,
) -> Result<Symbolic, Diagnostic> {
    let mut iperm = vec![0; dim];
    for (p, &i) in perm.iter().enumerate() {
        iperm[i] = p;
    }
    let (col_ptr, row_idx) = permuted_upper(dim, lower, &iperm);
    let nnz = row_idx.len();
    let a = SymbolicSparseColMat::<usize>::new_checked(dim, dim, col_ptr, None, row_idx);
    let mut mem = MemBuffer::try_new(StackReq::any_of(&[
        simplicial::prefactorize_symbolic_cholesky_scratch::<usize>(dim, nnz),
        simplicial::factorize_simplicial_symbolic_cholesky_scratch::<usize>(dim),
    ]))
    .map_err(|e| internal("symbolic scratch", e))?;
    let mut etree = vec![0isize; dim];
    let mut counts = vec![0usize; dim];
    let tree = simplicial::prefactorize_symbolic_cholesky(&mut etree, &mut counts, a.as_ref(), MemStack::new(&mut mem));
    let sym = simplicial::factorize_simplicial_symbolic_cholesky(a.as_ref(), tree, &counts, MemStack::new(&mut mem))
        .map_err(|e| internal("symbolic factor", e))?;
    let l_ptr = sym.col_ptr().to_vec();
    let mut l_idx = sym.row_idx().to_vec();
    for j in 0..dim {
        let col = &mut l_idx[l_ptr[j]..l_ptr[j + 1]];
        col.sort_unstable();
        if col.first() != Some(&j) {
            return Err(internal(
                "factor pattern",
                format!("column {j} does not start at its diagonal"),
            ));
        }
    }
    let etree = etree.iter().map(|&p| usize::try_from(p).ok()).collect();
    Ok(Symbolic {
        ordering,
        perm,
        iperm,
        col_ptr: l_ptr,
        row_idx: l_idx,
        etree,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn analyse(name: &str) -> Kkt {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let t = crate::spec::load(&root.join("spec").join(name)).unwrap();
        Kkt::analyse(&EvalProgram::new(&t).unwrap()).unwrap()
    }

    #[test]
    fn stage_order_is_as_sparse_as_amd_on_the_landing() {
        let k = analyse("landing_n150.toml");
        eprintln!(
            "dim {} stage nnz(L) {} flops {} | amd nnz(L) {} flops {} | groups {}",
            k.dim(),
            k.stage.nnz_l(),
            k.stage.flops(),
            k.amd.nnz_l(),
            k.amd.flops(),
            k.groups.len()
        );
        assert_eq!(k.symbolic.ordering, Ordering::Stage);
        assert!(k.stage.nnz_l() <= k.amd.nnz_l() * 11 / 10);
        assert_eq!(k.groups.len(), 151);
    }
}
