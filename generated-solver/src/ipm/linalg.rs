//! Vector kernels and products with the triplet-stored P and A, written to
//! round as clarabel's (`algebra/vecmath.rs`, `algebra/csc/matrix_math.rs`)
//! when the triplets are in CSC order.

use super::Float;

/// xᵀy, accumulated left to right.
#[inline]
pub(super) fn dot<T: Float>(x: &[T], y: &[T]) -> T {
    x.iter().zip(y).fold(T::ZERO, |acc, (&a, &b)| acc + a * b)
}

/// ‖x‖∞; NaN if any entry is NaN.
pub(super) fn norm_inf<T: Float>(x: &[T]) -> T {
    let mut out = T::ZERO;
    for &v in x {
        if v.is_nan() {
            return v;
        }
        out = out.fmax(v.abs());
    }
    out
}

/// Overflow-safe 2-norm of the values of `it` (clarabel's `stable_norm`).
pub(super) fn stable_norm<T: Float, I: Iterator<Item = T>>(it: I) -> T {
    let (scale, sumsq) = it
        .filter(|&v| v != T::ZERO)
        .fold((T::ZERO, T::ONE), |(scale, sumsq), v| {
            let a = v.abs();
            if scale < a {
                let r = scale / a;
                (a, T::ONE + sumsq * r * r)
            } else {
                let r = a / scale;
                (scale, sumsq + r * r)
            }
        });
    scale * sumsq.sqrt()
}

/// ‖x‖₂.
#[inline]
pub(super) fn norm<T: Float>(x: &[T]) -> T {
    stable_norm(x.iter().copied())
}

/// ‖x ∘ v‖₂.
#[inline]
pub(super) fn norm_scaled<T: Float>(x: &[T], v: &[T]) -> T {
    stable_norm(x.iter().zip(v).map(|(&a, &b)| a * b))
}

/// y ← a·x + b·y.
#[inline]
pub(super) fn axpby<T: Float>(y: &mut [T], a: T, x: &[T], b: T) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = a * xi + b * *yi;
    }
}

/// y ← c·y.
#[inline]
pub(super) fn scale<T: Float>(y: &mut [T], c: T) {
    for yi in y.iter_mut() {
        *yi *= c;
    }
}

/// y ← x.
#[inline]
pub(super) fn copy<T: Float>(y: &mut [T], x: &[T]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = xi;
    }
}

/// y ← c.
#[inline]
pub(super) fn fill<T: Float>(y: &mut [T], c: T) {
    for yi in y.iter_mut() {
        *yi = c;
    }
}

/// Clamps `v` to [lo, hi] (NaN passes through, as clarabel's `clip`).
#[inline]
pub(super) fn clip<T: Float>(v: T, lo: T, hi: T) -> T {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// All entries finite.
pub(super) fn all_finite<T: Float>(x: &[T]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// A sparse matrix as parallel arrays of rows, columns and values.
#[derive(Clone, Copy)]
pub(super) struct Triplets<'a, T> {
    pub(super) row: &'a [u32],
    pub(super) col: &'a [u32],
    pub(super) val: &'a [T],
}

impl<'a, T: Float> Triplets<'a, T> {
    /// (row, column, value) of every entry, in storage order.
    #[inline]
    pub(super) fn iter(&self) -> impl Iterator<Item = (usize, usize, T)> + 'a {
        self.row
            .iter()
            .zip(self.col)
            .zip(self.val)
            .map(|((&r, &c), &v)| (r as usize, c as usize, v))
    }

    /// y ← y + M x (y[row] += v·x[col]).
    pub(super) fn gemv_add(&self, y: &mut [T], x: &[T]) {
        for (r, c, v) in self.iter() {
            if let (Some(yr), Some(&xc)) = (y.get_mut(r), x.get(c)) {
                *yr += v * xc;
            }
        }
    }

    /// y ← y − Mᵀ x (y[col] −= v·x[row]).
    pub(super) fn gemv_t_sub(&self, y: &mut [T], x: &[T]) {
        for (r, c, v) in self.iter() {
            if let (Some(yc), Some(&xr)) = (y.get_mut(c), x.get(r)) {
                *yc -= v * xr;
            }
        }
    }

    /// y ← y + Mᵀ x (y[col] += v·x[row]).
    pub(super) fn gemv_t_add(&self, y: &mut [T], x: &[T]) {
        for (r, c, v) in self.iter() {
            if let (Some(yc), Some(&xr)) = (y.get_mut(c), x.get(r)) {
                *yc += v * xr;
            }
        }
    }

    /// y ← y + S x, S the symmetric matrix whose upper triangle `self` holds.
    pub(super) fn symv_add(&self, y: &mut [T], x: &[T]) {
        for (r, c, v) in self.iter() {
            if let (Some(yr), Some(&xc)) = (y.get_mut(r), x.get(c)) {
                *yr += v * xc;
            }
            if r != c
                && let (Some(yc), Some(&xr)) = (y.get_mut(c), x.get(r))
            {
                *yc += v * xr;
            }
        }
    }

    /// yᵀ S x, S the symmetric matrix whose upper triangle `self` holds
    /// (clarabel's `quad_form`, grouped by column).
    pub(super) fn quad_form(&self, y: &[T], x: &[T]) -> T {
        let at = |v: &[T], i: usize| v.get(i).copied().unwrap_or(T::ZERO);
        let mut out = T::ZERO;
        let mut cur: Option<usize> = None;
        let (mut t1, mut t2) = (T::ZERO, T::ZERO);
        for (r, c, v) in self.iter() {
            if cur != Some(c) {
                if let Some(cc) = cur {
                    out += t1 * at(y, cc) + t2 * at(x, cc);
                }
                t1 = T::ZERO;
                t2 = T::ZERO;
                cur = Some(c);
            }
            if r < c {
                t1 += v * at(x, r);
                t2 += v * at(y, r);
            } else if r == c {
                out += v * at(x, c) * at(y, c);
            }
        }
        if let Some(cc) = cur {
            out += t1 * at(y, cc) + t2 * at(x, cc);
        }
        out
    }
}
