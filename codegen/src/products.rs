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
        let mut segments: Vec<Segment> = Vec::new();
        let mut runs: Vec<SegmentRun> = Vec::new();
        for es in by_stage.into_values() {
            let r0 = es.iter().map(|&e| entries[e].0).min().unwrap_or(0);
            let c0 = es.iter().map(|&e| entries[e].1).min().unwrap_or(0);
            let mut blocks: Vec<usize> = Vec::new();
            let mut block_base: Vec<usize> = Vec::new();
            let mut rel = Vec::with_capacity(es.len());
            for (i, &e) in es.iter().enumerate() {
                if i == 0 || es[i - 1] + 1 != e {
                    blocks.push(0);
                    block_base.push(e);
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
            let id = match segments.iter().position(|s| *s == shape) {
                Some(i) => i,
                None => {
                    segments.push(shape);
                    segments.len() - 1
                }
            };
            let base = [c0, r0];
            if let Some(last) = runs.last_mut()
                && last.segment == id
                && last.extend(&block_base, base)
            {
                continue;
            }
            runs.push(SegmentRun {
                segment: id,
                block_stride: vec![0; block_base.len()],
                block_base,
                base,
                stride: [0; 2],
                count: 1,
            });
        }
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

impl SegmentRun {
    /// Appends a segment of the same shape at these bases if they continue
    /// the run's strides (any strides, if the run has one segment).
    fn extend(&mut self, block_base: &[usize], base: [usize; 2]) -> bool {
        let c = self.count;
        let d = |new: usize, old: usize| new.checked_sub(old);
        let Some(bs) = block_base
            .iter()
            .zip(&self.block_base)
            .map(|(&n, &o)| d(n, o))
            .collect::<Option<Vec<usize>>>()
        else {
            return false;
        };
        let (Some(dc), Some(dr)) = (d(base[0], self.base[0]), d(base[1], self.base[1])) else {
            return false;
        };
        if c == 1 {
            self.block_stride = bs;
            self.stride = [dc, dr];
        } else {
            let same_blocks = bs.iter().zip(&self.block_stride).all(|(&b, &s)| b == s * c);
            if !same_blocks || [dc, dr] != self.stride.map(|s| s * c) {
                return false;
            }
        }
        self.count += 1;
        true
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
}
