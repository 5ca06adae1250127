//! The static schedule of the numeric LDLᵀ factorisation and the
//! triangular solves: every operation, grouped by stage, with repeating
//! stages detected so they can be emitted as one loop body.
//!
//! The factorisation is right-looking on the factor storage (each column's
//! diagonal, then its strictly lower entries): for pivot column j, the
//! pivot d is guarded, its inverse stored on the diagonal, every entry t of
//! the column scaled to l = t/d, and the trailing entries updated by
//! −l_b·t_a. Operations of a stage are written relative to the stage's first
//! storage position and first pivot, so two stages with the same relative
//! operations share one emitted body.

use std::ops::Range;

use crate::kkt::{Kkt, Symbolic};
use crate::runs;

/// The factorisation of one pivot column, positions relative to its group.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Column {
    /// Pivot position (relative).
    pub pivot: usize,
    /// Storage position of the diagonal.
    pub diag: usize,
    /// Whether the pivot must be positive (a variable) or negative (a row).
    pub positive: bool,
    /// (pivot row, storage position) of each strictly lower entry.
    pub entries: Vec<(usize, usize)>,
    /// (target position, a, b): target −= l_b · t_a, indices into `entries`.
    pub updates: Vec<(usize, usize, usize)>,
}

/// Where the solve keeps one pivot's entry: the solves work on the vector
/// in KKT order, the permutation folded into their indices, so each pivot
/// of a group's window is an entry of the variables' half (x) or of the
/// rows' half (z), relative to the group's base in that half.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slot {
    /// Variable `x_base + i`.
    X(usize),
    /// Row `z_base + i`.
    Z(usize),
}

/// The operations of one group of pivots, relative to its bases.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Shape {
    /// Columns in pivot order.
    pub columns: Vec<Column>,
    /// Storage positions touched: `0..f_window`.
    pub f_window: usize,
    /// Slot of each pivot position the group touches (from its first).
    pub slots: Vec<Slot>,
    /// Variables touched: `x_base..x_base + x_window`.
    pub x_window: usize,
    /// Rows touched: `z_base..z_base + z_window`.
    pub z_window: usize,
}

/// A run of consecutive groups with the same shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// Index into [`Schedule::shapes`].
    pub shape: usize,
    /// Storage base of the first group.
    pub f_base: usize,
    /// First variable of the first group's window.
    pub x_base: usize,
    /// First row of the first group's window.
    pub z_base: usize,
    /// Storage stride between groups.
    pub f_stride: usize,
    /// Variable stride between groups.
    pub x_stride: usize,
    /// Row stride between groups.
    pub z_stride: usize,
    /// Number of groups.
    pub count: usize,
}

/// The whole schedule.
#[derive(Clone, Debug)]
pub struct Schedule {
    /// Distinct shapes.
    pub shapes: Vec<Shape>,
    /// Runs, in pivot order.
    pub runs: Vec<Run>,
    /// Length of the factor storage.
    pub factor_len: usize,
    /// KKT dimension.
    pub dim: usize,
    /// Variables: the solve vector's x half is `0..n`, its z half `n..dim`.
    pub n: usize,
}

impl Schedule {
    /// Schedules the factor of `kkt`. With `loops`, its stage groups, and
    /// consecutive groups of the same shape become one run; without, the
    /// whole matrix is one group (straight-line code).
    pub fn new(kkt: &Kkt, loops: bool) -> Self {
        let sym = &kkt.symbolic;
        let dim = sym.dim();
        let groups: Vec<Range<usize>> = if loops {
            kkt.groups.clone()
        } else {
            std::iter::once(0..dim).collect()
        };
        let items = groups.into_iter().map(|g| {
            let f_base = sym.col_ptr[g.start];
            let (shape, x_base, z_base) = shape_of(kkt, sym, g, f_base);
            (shape, vec![f_base, x_base, z_base])
        });
        // consecutive groups of one shape are a shape's length apart in
        // pivots; their storage, x and z bases must move by constant strides
        let (shapes, plain) = runs::runs(items);
        let runs = plain
            .into_iter()
            .map(|r| Run {
                shape: r.shape,
                f_base: r.base[0],
                x_base: r.base[1],
                z_base: r.base[2],
                f_stride: r.stride[0],
                x_stride: r.stride[1],
                z_stride: r.stride[2],
                count: r.count,
            })
            .collect();
        Self {
            shapes,
            runs,
            factor_len: sym.row_idx.len(),
            dim,
            n: kkt.n,
        }
    }

    /// Straight-line operations emitted: one per update, scaling and pivot,
    /// counting each shape once.
    pub fn emitted_ops(&self) -> usize {
        self.shapes
            .iter()
            .map(|s| {
                s.columns
                    .iter()
                    .map(|c| 1 + c.entries.len() + c.updates.len())
                    .sum::<usize>()
            })
            .sum()
    }
}

/// The shape of group `g` and its bases in the x and z halves.
fn shape_of(kkt: &Kkt, sym: &Symbolic, g: Range<usize>, f_base: usize) -> (Shape, usize, usize) {
    let mut columns = Vec::with_capacity(g.len());
    let mut f_max = 0;
    let mut y_max = 0;
    for j in g.clone() {
        let start = sym.col_ptr[j];
        let rows = &sym.row_idx[start + 1..sym.col_ptr[j + 1]];
        let entries: Vec<(usize, usize)> = rows
            .iter()
            .enumerate()
            .map(|(o, &r)| (r - g.start, start + 1 + o - f_base))
            .collect();
        let mut updates = Vec::new();
        for a in 0..rows.len() {
            for b in a..rows.len() {
                let (ra, rb) = (rows[a], rows[b]);
                let cs = sym.col_ptr[ra];
                let col = &sym.row_idx[cs..sym.col_ptr[ra + 1]];
                // The pattern of L is closed under this update: the entry exists.
                let o = col
                    .binary_search(&rb)
                    .unwrap_or_else(|_| panic!("L pattern misses ({rb}, {ra})"));
                updates.push((cs + o - f_base, a, b));
            }
        }
        for &(r, p) in &entries {
            y_max = y_max.max(r);
            f_max = f_max.max(p);
        }
        for &(t, _, _) in &updates {
            f_max = f_max.max(t);
        }
        f_max = f_max.max(start - f_base);
        y_max = y_max.max(j - g.start);
        columns.push(Column {
            pivot: j - g.start,
            diag: start - f_base,
            positive: sym.perm[j] < kkt.n,
            entries,
            updates,
        });
    }
    let y_window = y_max + 1;
    let kkt_of = |j: usize| sym.perm[g.start + j];
    let (xs, zs): (Vec<usize>, Vec<usize>) = (0..y_window).map(kkt_of).partition(|&k| k < kkt.n);
    let x_base = xs.iter().copied().min().unwrap_or(0);
    let z_base = zs.iter().map(|&k| k - kkt.n).min().unwrap_or(0);
    let x_window = xs.iter().map(|&k| k - x_base + 1).max().unwrap_or(0);
    let z_window = zs.iter().map(|&k| k - kkt.n - z_base + 1).max().unwrap_or(0);
    let slots = (0..y_window)
        .map(|j| match kkt_of(j) {
            k if k < kkt.n => Slot::X(k - x_base),
            k => Slot::Z(k - kkt.n - z_base),
        })
        .collect();
    let shape = Shape {
        columns,
        f_window: f_max + 1,
        slots,
        x_window,
        z_window,
    };
    (shape, x_base, z_base)
}
