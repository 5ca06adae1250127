//! Vector kernels and products with the triplet-stored P and A.
//!
//! Long reductions (dot products, 2-norms) run in four interleaved partial
//! sums, which lets them pipeline (and vectorise) while staying
//! deterministic: the order of operations depends only on the lengths.

use super::Float;

/// The common prefix of `x` and `y`.
#[inline(always)]
fn pair<'a, 'b, T>(x: &'a [T], y: &'b [T]) -> (&'a [T], &'b [T]) {
    let n = x.len().min(y.len());
    (x.get(..n).unwrap_or(&[]), y.get(..n).unwrap_or(&[]))
}

/// xᵀy in four partial sums.
#[inline]
pub(super) fn dot<T: Float>(x: &[T], y: &[T]) -> T {
    let (x, y) = pair(x, y);
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail = dot_seq(xc.remainder(), yc.remainder());
    let mut acc = [T::ZERO; 4];
    for (a, b) in xc.zip(yc) {
        for ((s, &p), &q) in acc.iter_mut().zip(a).zip(b) {
            *s += p * q;
        }
    }
    let [a0, a1, a2, a3] = acc;
    ((a0 + a1) + (a2 + a3)) + tail
}

/// xᵀy accumulated left to right (for the short vectors of one cone).
#[inline(always)]
pub(super) fn dot_seq<T: Float>(x: &[T], y: &[T]) -> T {
    x.iter().zip(y).fold(T::ZERO, |acc, (&a, &b)| acc + a * b)
}

/// ‖x‖∞ in four partial maxima; NaN if any entry is NaN.
///
/// The maxima are taken by compare and select beside four sums of v·0,
/// which stay zero exactly when every entry is finite; only otherwise (an
/// infinity or a NaN) does [`norm_inf_exact`] look again, with a NaN flag
/// per entry.
#[inline]
pub(super) fn norm_inf<T: Float>(x: &[T]) -> T {
    let chunks = x.chunks_exact(4);
    let mut out = [T::ZERO; 4];
    let mut chk = [T::ZERO; 4];
    let mut tail = T::ZERO;
    let mut tail_chk = T::ZERO;
    for &v in chunks.remainder() {
        let a = v.abs();
        tail = if a > tail { a } else { tail };
        tail_chk += v * T::ZERO;
    }
    for c in chunks {
        for ((o, k), &v) in out.iter_mut().zip(chk.iter_mut()).zip(c) {
            let a = v.abs();
            *o = if a > *o { a } else { *o };
            *k += v * T::ZERO;
        }
    }
    let [k0, k1, k2, k3] = chk;
    if ((k0 + k1) + (k2 + k3)) + tail_chk != T::ZERO {
        return norm_inf_exact(x);
    }
    let [a, b, c, d] = out;
    a.fmax(b).fmax(c.fmax(d)).fmax(tail)
}

/// [`norm_inf`] with a NaN flag per entry, for vectors with an infinity or
/// a NaN.
#[inline(never)]
fn norm_inf_exact<T: Float>(x: &[T]) -> T {
    let chunks = x.chunks_exact(4);
    let mut out = [T::ZERO; 4];
    let mut nan = false;
    let mut tail = T::ZERO;
    for &v in chunks.remainder() {
        let a = v.abs();
        nan |= a.is_nan();
        tail = if a > tail { a } else { tail };
    }
    for c in chunks {
        for (o, &v) in out.iter_mut().zip(c) {
            let a = v.abs();
            nan |= a.is_nan();
            *o = if a > *o { a } else { *o };
        }
    }
    let [a, b, c, d] = out;
    let m = a.fmax(b).fmax(c.fmax(d)).fmax(tail);
    if nan { T::NAN } else { m }
}

/// Whether every entry is finite: x·0 is ±0 for a finite x and NaN
/// otherwise, so four partial sums of them stay zero exactly when all are
/// (two floating-point instructions an entry, where the flag of
/// `is_finite` took eight integer ones on the Cortex-M7).
#[inline]
pub(super) fn all_finite<T: Float>(v: &[T]) -> bool {
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder().iter().fold(T::ZERO, |acc, &x| acc + x * T::ZERO);
    let mut acc = [T::ZERO; 4];
    for c in chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += x * T::ZERO;
        }
    }
    let [a, b, c, d] = acc;
    ((a + b) + (c + d)) + tail == T::ZERO
}

/// An overflow- and underflow-safe 2-norm accumulator (Blue's algorithm,
/// as LAPACK's `dnrm2`): squares of mid-range values are summed directly,
/// tiny and huge ones after an exact power-of-two scaling. NaN propagates.
#[derive(Clone, Copy)]
pub(super) struct Norm2<T> {
    small: T,
    mid: T,
    big: T,
}

impl<T: Float> Norm2<T> {
    /// Empty sum.
    #[inline(always)]
    pub(super) fn new() -> Self {
        Self {
            small: T::ZERO,
            mid: T::ZERO,
            big: T::ZERO,
        }
    }

    /// Adds v².
    #[inline(always)]
    pub(super) fn add(&mut self, v: T) {
        let a = v.abs();
        // one well-predicted branch: `&`, `|` do not short-circuit
        if (a <= T::NORM_BIG) & ((a >= T::NORM_SMALL) | (a == T::ZERO)) {
            self.mid += a * a;
        } else {
            *self = self.add_extreme(a);
        }
    }

    /// The slow path, by value so that the accumulator can stay in
    /// registers on the fast one.
    #[inline(never)]
    fn add_extreme(self, a: T) -> Self {
        let mut n = self;
        if a > T::NORM_BIG {
            let t = a * T::NORM_BIG_SCALE;
            n.big += t * t;
        } else if a < T::NORM_SMALL {
            let t = a * T::NORM_SMALL_SCALE;
            n.small += t * t;
        } else {
            // NaN
            n.mid += a;
        }
        n
    }

    /// √(sum of squares).
    pub(super) fn value(self) -> T {
        let Self { small, mid, big } = self;
        if big > T::ZERO {
            let mut big = big;
            if mid > T::ZERO || mid.is_nan() {
                big += (mid * T::NORM_BIG_SCALE) * T::NORM_BIG_SCALE;
            }
            return big.sqrt() / T::NORM_BIG_SCALE;
        }
        if small > T::ZERO {
            if mid > T::ZERO || mid.is_nan() {
                let m = mid.sqrt();
                let s = small.sqrt() / T::NORM_SMALL_SCALE;
                let (lo, hi) = if s > m { (m, s) } else { (s, m) };
                let r = lo / hi;
                return hi * (T::ONE + r * r).sqrt();
            }
            return small.sqrt() / T::NORM_SMALL_SCALE;
        }
        mid.sqrt()
    }
}

/// ‖x‖₂ of a short vector (one cone): √(xᵀx) when the plain sum of
/// squares is safely inside the normal range (2^-485 … 2^972 in f64), which
/// is then what Blue's algorithm computes too, bit for bit, unless some
/// entry is below 2^-511; otherwise Blue's algorithm ([`Norm2`]).
#[inline(always)]
pub(super) fn norm<T: Float>(x: &[T]) -> T {
    if let [v] = x {
        return v.abs();
    }
    let s = dot_seq(x, x);
    if s >= T::NORM_SMALL * T::NORM_SMALL * T::NORM_SMALL_SCALE && s <= T::NORM_BIG * T::NORM_BIG {
        return s.sqrt();
    }
    let mut n = Norm2::new();
    for &v in x {
        n.add(v);
    }
    n.value()
}

/// y ← c·y.
#[inline]
pub(super) fn scale<T: Float>(y: &mut [T], c: T) {
    for yi in y.iter_mut() {
        *yi *= c;
    }
}

/// y ← x.
///
/// In blocks of eight, each copied as a fixed-size array whose source
/// passes through [`black_box`](core::hint::black_box), so the copy is
/// inline loads and stores rather than a `memcpy` call: on the Cortex-M7,
/// compiler-builtins' `memcpy` moves one 32-bit word per five instructions.
#[inline]
pub(super) fn copy<T: Float>(y: &mut [T], x: &[T]) {
    let (y, x) = {
        let n = y.len().min(x.len());
        (y.get_mut(..n).unwrap_or(&mut []), x.get(..n).unwrap_or(&[]))
    };
    let mut yc = y.chunks_exact_mut(8);
    let mut xc = x.chunks_exact(8);
    for (a, b) in (&mut yc).zip(&mut xc) {
        if let (Ok(a), Ok(b)) = (
            <&mut [T; 8]>::try_from(a),
            <&[T; 8]>::try_from(core::hint::black_box(b)),
        ) {
            *a = *b;
        }
    }
    for (a, &b) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *a = b;
    }
}

/// y ← x in the factor's precision (exact).
#[inline(always)]
pub(super) fn widen_into<T: Float>(y: &mut [T::Wide], x: &[T]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = xi.widen();
    }
}

/// y ← x rounded to `T`.
#[inline(always)]
pub(super) fn narrow_into<T: Float>(y: &mut [T], x: &[T::Wide]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = T::narrow(xi);
    }
}

/// y ← c.
///
/// `c` passes through [`black_box`](core::hint::black_box), so the loop
/// stays a loop of stores instead of becoming a `memset` call: on the
/// Cortex-M7, compiler-builtins' `__aeabi_memclr8` stores one 32-bit word
/// per four instructions, where this loop stores a double per
/// instruction or two (zeroing the KKT factor every iteration was 5 % of
/// an emulated landing_n150 solve).
#[inline]
pub(super) fn fill<T: Float>(y: &mut [T], c: T) {
    let c = core::hint::black_box(c);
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

    /// No stored entries.
    #[inline]
    pub(super) fn is_empty(&self) -> bool {
        self.val.is_empty()
    }

    /// Both products with M in one pass: `yc ← yc − Mᵀ xr` and
    /// `yr ← yr + σ M xc` with σ = −1 if `SUB_ROWS`, else +1. A run of
    /// consecutive entries in one row (or one column) is summed in a
    /// register before it reaches `yr` (or `yc`), which keeps dependent
    /// read-modify-writes of one element apart; any order is correct.
    #[inline]
    pub(super) fn both<const SUB_ROWS: bool>(&self, yc: &mut [T], xr: &[T], yr: &mut [T], xc: &[T]) {
        let flush_r = |yr: &mut [T], i: usize, acc: T| {
            if let Some(y) = yr.get_mut(i) {
                if SUB_ROWS {
                    *y -= acc;
                } else {
                    *y += acc;
                }
            }
        };
        let flush_c = |yc: &mut [T], i: usize, acc: T| {
            if let Some(y) = yc.get_mut(i) {
                *y -= acc;
            }
        };
        let gx = |x: &[T], i: usize| x.get(i).copied().unwrap_or(T::ZERO);
        let (mut cur_r, mut acc_r, mut x_r) = (usize::MAX, T::ZERO, T::ZERO);
        let (mut cur_c, mut acc_c, mut x_c) = (usize::MAX, T::ZERO, T::ZERO);
        for (r, c, v) in self.iter() {
            if r != cur_r {
                flush_r(yr, cur_r, acc_r);
                cur_r = r;
                acc_r = T::ZERO;
                x_r = gx(xr, r);
            }
            if c != cur_c {
                flush_c(yc, cur_c, acc_c);
                cur_c = c;
                acc_c = T::ZERO;
                x_c = gx(xc, c);
            }
            acc_r += v * x_c;
            acc_c += v * x_r;
        }
        flush_r(yr, cur_r, acc_r);
        flush_c(yc, cur_c, acc_c);
    }

    /// y ← y + σ S x (σ = −1 if `SUB`), S the symmetric matrix whose upper
    /// triangle `self` holds.
    pub(super) fn symv<const SUB: bool>(&self, y: &mut [T], x: &[T]) {
        for (r, c, v) in self.iter() {
            let v = if SUB { -v } else { v };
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

#[cfg(test)]
mod tests {
    use super::norm_inf;

    #[test]
    fn norm_inf_takes_the_largest_magnitude_and_propagates_nan() {
        assert_eq!(norm_inf::<f64>(&[]), 0.0);
        // seven entries: one chunk of four and a tail of three
        let v = [1.0, -7.5, 3.0, 2.0, -0.5, 6.0, 7.0];
        assert_eq!(norm_inf(&v), 7.5);
        for i in 0..v.len() {
            let mut w = v;
            w[i] = f64::NEG_INFINITY;
            assert_eq!(norm_inf(&w), f64::INFINITY, "infinity at {i}");
            w[(i + 3) % v.len()] = f64::NAN;
            assert!(norm_inf(&w).is_nan(), "NaN beside an infinity at {i}");
            let mut n = v;
            n[i] = f64::NAN;
            assert!(norm_inf(&n).is_nan(), "NaN at {i}");
        }
    }
}
