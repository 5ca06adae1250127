//! A read-only view of the (equilibrated) problem data during the iterations.

use super::linalg::Triplets;
use super::{AKernels, Cone, Data, Float, Structure};

/// Pattern and values of one problem instance.
pub(super) struct Problem<'a, T: Float> {
    pub(super) st: &'a Structure<T>,
    /// Upper triangle of P.
    pub(super) p: Triplets<'a, T>,
    pub(super) a: Triplets<'a, T>,
    pub(super) q: &'a [T],
    pub(super) b: &'a [T],
}

impl<'a, T: Float> Problem<'a, T> {
    /// The view of `data` with the pattern of `st`.
    pub(super) fn new(st: &'a Structure<T>, data: &'a Data<'_, T>) -> Self {
        Self {
            st,
            p: Triplets {
                row: st.p_row,
                col: st.p_col,
                val: &*data.p,
            },
            a: Triplets {
                row: st.a_row,
                col: st.a_col,
                val: &*data.a,
            },
            q: &*data.q,
            b: &*data.b,
        }
    }

    /// Both products with A in one pass: `yc ← yc − Aᵀ xr` and
    /// `yr ← yr ± A xc` (− if `SUB_ROWS`), by the spec's generated kernel
    /// when it has one.
    #[inline]
    pub(super) fn a_both<const SUB_ROWS: bool>(&self, yc: &mut [T], xr: &[T], yr: &mut [T], xc: &[T]) {
        match self.st.a_products {
            Some(AKernels { both: [add, sub], .. }) => (if SUB_ROWS { sub } else { add })(self.a.val, yc, xr, yr, xc),
            None => self.a.both::<SUB_ROWS>(yc, xr, yr, xc),
        }
    }

    /// Cones of K.
    #[inline]
    pub(super) fn cones(&self) -> &'a [Cone] {
        self.st.cones
    }
}
