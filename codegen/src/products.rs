//! The static plan of the products with A: its stored entries cut into
//! stage segments (the entries of the rows of one stage, in blocks of
//! consecutively stored entries: one block per constraint, as the values
//! are stored constraint by constraint), each written relative to its
//! blocks, first column and first row, so that repeating segments are
//! emitted as one loop body, as [`crate::schedule`] does for the
//! factorisation.
//!
//! The products are the two the interior-point iterations take together in
//! one pass over A: `yc ← yc − Aᵀ xr` and `yr ← yr ± A xc` (the residuals
//! of every iteration and of every checked KKT solve). In triplet form each
//! entry costs its row and column indices, two bounds checks and a branch
//! on whether the row or column changed; here the indices are constants.

use std::collections::BTreeMap;

use crate::eval::EvalProgram;
use crate::runs::{Run, runs};

/// The entries of one segment, relative to its bases.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Segment {
    /// Length of each block of consecutively stored entries.
    pub blocks: Vec<usize>,
    /// (block, position in the block, row, column) of each entry, in
    /// storage order.
    pub entries: Vec<(usize, usize, usize, usize)>,
    /// Columns touched: `0..cols`.
    pub cols: usize,
    /// Rows touched: `0..rows`.
    pub rows: usize,
}

/// A run of consecutive segments with the same shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SegmentRun {
    /// Index into [`Products::segments`].
    pub segment: usize,
    /// First stored entry of each block, in the first segment.
    pub block_base: Vec<usize>,
    /// Stride of each block's first entry between segments.
    pub block_stride: Vec<usize>,
    /// First column and row of the first segment.
    pub base: [usize; 2],
    /// Column and row strides between segments.
    pub stride: [usize; 2],
    /// Number of segments.
    pub count: usize,
}

/// The whole plan.
#[derive(Clone, Debug)]
pub struct Products {
    /// Distinct segment shapes.
    pub segments: Vec<Segment>,
    /// Runs, in stage order.
    pub runs: Vec<SegmentRun>,
    /// Stored entries of A.
    pub nnz: usize,
}

impl Products {
    /// Plans the products with the A of `prog`: one segment per stage of
    /// the rows (a row's stage is the earliest among its variables').
    pub fn new(prog: &EvalProgram) -> Self {
        let entries = &prog.a_entries;
        let mut by_stage: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
        for (e, &(r, _)) in entries.iter().enumerate() {
            let stage = prog.row_stage.get(r).copied().unwrap_or(0);
            by_stage.entry(stage).or_default().push(e);
        }
        let mut items = Vec::new();
        for es in by_stage.into_values() {
            let r0 = es.iter().map(|&e| entries[e].0).min().unwrap_or(0);
            let c0 = es.iter().map(|&e| entries[e].1).min().unwrap_or(0);
            let mut blocks: Vec<usize> = Vec::new();
            let mut bases: Vec<usize> = Vec::new();
            let mut rel = Vec::with_capacity(es.len());
            for (i, &e) in es.iter().enumerate() {
                if i == 0 || es[i - 1] + 1 != e {
                    blocks.push(0);
                    bases.push(e);
                }
                let b = blocks.len() - 1;
                let (r, c) = entries[e];
                rel.push((b, blocks[b], r - r0, c - c0));
                blocks[b] += 1;
            }
            let shape = Segment {
                blocks,
                cols: rel.iter().map(|e| e.3 + 1).max().unwrap_or(0),
                rows: rel.iter().map(|e| e.2 + 1).max().unwrap_or(0),
                entries: rel,
            };
            // each block's first value, then the first column and row
            bases.extend([c0, r0]);
            items.push((shape, bases));
        }
        let (segments, plain) = runs(items);
        let runs = plain
            .into_iter()
            .map(|r| {
                let nb = r.base.len() - 2;
                SegmentRun {
                    segment: r.shape,
                    block_base: r.base[..nb].to_vec(),
                    block_stride: r.stride[..nb].to_vec(),
                    base: [r.base[nb], r.base[nb + 1]],
                    stride: [r.stride[nb], r.stride[nb + 1]],
                    count: r.count,
                }
            })
            .collect();
        Self {
            segments,
            runs,
            nnz: entries.len(),
        }
    }

    /// Entries in the emitted bodies (each segment shape once).
    pub fn emitted(&self) -> usize {
        self.segments.iter().map(|s| s.entries.len()).sum()
    }
}

/// The values of A written into the KKT factor storage (each entry's
/// position in it fixed by the symbolic analysis): the segments of
/// [`Products`] again, each with the positions of its entries relative to
/// the first, so that segments whose positions repeat at a constant stride
/// are emitted as one loop body. In triplet form each entry costs a load of
/// its position and a bounds check; here both are constants of the body.
#[derive(Clone, Debug)]
pub struct Scatter {
    /// Distinct shapes: a segment's blocks and relative positions.
    pub shapes: Vec<ScatterShape>,
    /// Runs, in stage order; each base is the first value of each block,
    /// then the first position of the factor window.
    pub runs: Vec<Run>,
}

/// The entries of one scattered segment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScatterShape {
    /// Length of each block of consecutively stored values.
    pub blocks: Vec<usize>,
    /// (block, position in the block, position in the factor window) of
    /// each entry.
    pub entries: Vec<(usize, usize, usize)>,
    /// Length of the factor window: `0..span`.
    pub span: usize,
}

/// The diagonal of the KKT matrix in the factor storage, stage by stage
/// (the static regularisation: +δ on the variables', −δ on the rows'),
/// as [`Scatter`] plans A's values.
#[derive(Clone, Debug)]
pub struct Diagonal {
    /// Distinct shapes.
    pub shapes: Vec<DiagonalShape>,
    /// Runs, in stage order; the base is the first position of the window.
    pub runs: Vec<Run>,
}

/// The diagonal entries of one stage.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DiagonalShape {
    /// (position in the window, whether it is a row's) of each entry.
    pub entries: Vec<(usize, bool)>,
    /// Length of the window: `0..span`.
    pub span: usize,
}

/// `positions` relative to their least, and that least (0 for none).
fn relative(positions: &[usize]) -> (Vec<usize>, usize) {
    let base = positions.iter().copied().min().unwrap_or(0);
    (positions.iter().map(|&q| q - base).collect(), base)
}

impl Scatter {
    /// Plans the scatter of `p`'s entries to the factor positions `pos`
    /// (by stored entry); `None` if an entry has no position.
    pub fn new(p: &Products, pos: impl Fn(usize) -> Option<usize>) -> Option<Self> {
        let mut items = Vec::new();
        for run in &p.runs {
            let seg = &p.segments[run.segment];
            for i in 0..run.count {
                let mut bases: Vec<usize> = run
                    .block_base
                    .iter()
                    .zip(&run.block_stride)
                    .map(|(&b, &s)| b + i * s)
                    .collect();
                let at = seg
                    .entries
                    .iter()
                    .map(|&(b, o, _, _)| pos(bases[b] + o))
                    .collect::<Option<Vec<usize>>>()?;
                let (rel, base) = relative(&at);
                let shape = ScatterShape {
                    blocks: seg.blocks.clone(),
                    entries: seg
                        .entries
                        .iter()
                        .zip(&rel)
                        .map(|(&(b, o, _, _), &q)| (b, o, q))
                        .collect(),
                    span: rel.iter().map(|&q| q + 1).max().unwrap_or(0),
                };
                bases.push(base);
                items.push((shape, bases));
            }
        }
        let (shapes, runs) = runs(items);
        Some(Self { shapes, runs })
    }
}

impl Diagonal {
    /// Plans the diagonal of `prog`'s KKT matrix at the factor positions
    /// `pos` (by KKT index: variables, then rows), one item per stage (a
    /// variable's stage and a row's as `prog` has them); `None` if an
    /// index has no position.
    pub fn new(prog: &EvalProgram, pos: impl Fn(usize) -> Option<usize>) -> Option<Self> {
        let mut by_stage: BTreeMap<i64, Vec<(usize, bool)>> = BTreeMap::new();
        for j in 0..prog.n {
            let stage = prog.col_stage.get(j).copied().unwrap_or(0);
            by_stage.entry(stage).or_default().push((pos(j)?, false));
        }
        for i in 0..prog.m {
            let stage = prog.row_stage.get(i).copied().unwrap_or(0);
            by_stage.entry(stage).or_default().push((pos(prog.n + i)?, true));
        }
        let items = by_stage.into_values().map(|es| {
            let at: Vec<usize> = es.iter().map(|e| e.0).collect();
            let (rel, base) = relative(&at);
            let shape = DiagonalShape {
                span: rel.iter().map(|&q| q + 1).max().unwrap_or(0),
                entries: rel.into_iter().zip(es.iter().map(|e| e.1)).collect(),
            };
            (shape, vec![base])
        });
        let (shapes, runs) = runs(items);
        Some(Self { shapes, runs })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::EvalProgram;
    use crate::spec;

    /// Every entry is covered exactly once, at its own row and column.
    #[test]
    fn runs_cover_every_entry_once() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        for name in ["tiny_n3", "landing_n150"] {
            let path = root.join("spec").join(format!("{name}.toml"));
            let t = spec::load(&path).expect("spec loads");
            let prog = EvalProgram::new(&t).expect("program");
            let plan = Products::new(&prog);
            assert!(plan.emitted() <= plan.nnz, "{name}");
            let mut seen = Vec::new();
            for run in &plan.runs {
                let seg = &plan.segments[run.segment];
                for i in 0..run.count {
                    let [c, r] = [0, 1].map(|k| run.base[k] + i * run.stride[k]);
                    for &(b, o, dr, dc) in &seg.entries {
                        let e = run.block_base[b] + i * run.block_stride[b] + o;
                        seen.push((e, r + dr, c + dc));
                    }
                }
            }
            seen.sort_unstable();
            let want: Vec<_> = prog
                .a_entries
                .iter()
                .enumerate()
                .map(|(e, &(r, c))| (e, r, c))
                .collect();
            assert_eq!(seen, want, "{name}");
            if name == "landing_n150" {
                // stage bodies, not one per entry
                assert!(
                    plan.emitted() * 20 < plan.nnz,
                    "{name}: {} of {} entries emitted",
                    plan.emitted(),
                    plan.nnz
                );
            }
        }
    }

    /// The scatter stores every entry of A once, at its factor position,
    /// and the diagonal plan visits every KKT index once, rows negated;
    /// both repeat their stage bodies.
    #[test]
    fn scatter_and_diagonal_cover_their_positions_once() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        for name in ["tiny_n3", "landing_n150"] {
            let path = root.join("spec").join(format!("{name}.toml"));
            let t = spec::load(&path).expect("spec loads");
            let prog = EvalProgram::new(&t).expect("program");
            let kkt = crate::kkt::Kkt::analyse(&prog).expect("kkt");
            let at = |i: usize, j: usize| kkt.symbolic.position(i, j);
            let plan = Products::new(&prog);
            let sc = Scatter::new(&plan, |e| at(kkt.n + prog.a_entries[e].0, prog.a_entries[e].1)).expect("scatter");
            let mut seen = Vec::new();
            for run in &sc.runs {
                let shape = &sc.shapes[run.shape];
                let nb = shape.blocks.len();
                for i in 0..run.count {
                    let base = |k: usize| run.base[k] + i * run.stride[k];
                    for &(b, o, q) in &shape.entries {
                        seen.push((base(b) + o, base(nb) + q));
                    }
                }
            }
            seen.sort_unstable();
            let want: Vec<_> = prog
                .a_entries
                .iter()
                .enumerate()
                .map(|(e, &(r, c))| (e, at(kkt.n + r, c).expect("position")))
                .collect();
            assert_eq!(seen, want, "{name}");

            let diag = Diagonal::new(&prog, |j| at(j, j)).expect("diagonal");
            let mut seen = Vec::new();
            for run in &diag.runs {
                for i in 0..run.count {
                    for &(q, row) in &diag.shapes[run.shape].entries {
                        seen.push((run.base[0] + i * run.stride[0] + q, row));
                    }
                }
            }
            seen.sort_unstable();
            let mut want: Vec<_> = (0..kkt.dim())
                .map(|j| (at(j, j).expect("position"), j >= kkt.n))
                .collect();
            want.sort_unstable();
            assert_eq!(seen, want, "{name}");
            if name == "landing_n150" {
                assert!(
                    sc.runs.len() <= 4 && diag.runs.len() <= 4,
                    "{name}: {} and {} runs",
                    sc.runs.len(),
                    diag.runs.len()
                );
            }
        }
    }
}
