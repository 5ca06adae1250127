//! The scalar type of a generated solver: f64 by default, f32 on request.

use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Floating-point operations the solver needs, for f32 and f64.
pub trait Float:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Machine epsilon.
    const EPSILON: Self;
    /// +∞.
    const INFINITY: Self;
    /// Largest finite value.
    const MAX: Self;
    /// A quiet NaN.
    const NAN: Self;
    /// Blue's 2-norm thresholds (LAPACK's `la_constants`): values below
    /// `NORM_SMALL` are squared after scaling up by `NORM_SMALL_SCALE`,
    /// values above `NORM_BIG` after scaling down by `NORM_BIG_SCALE`
    /// (powers of two, so the scalings are exact).
    const NORM_SMALL: Self;
    /// See [`Float::NORM_SMALL`].
    const NORM_BIG: Self;
    /// See [`Float::NORM_SMALL`].
    const NORM_SMALL_SCALE: Self;
    /// See [`Float::NORM_SMALL`].
    const NORM_BIG_SCALE: Self;
    /// Whether the interior-point loop keeps a copy of the iterate each
    /// step leaves, to go back to it exactly, rather than taking the step
    /// back (x − αΔx after x + αΔx), which restores x only up to ε·|αΔx|.
    /// f32 keeps the copy: a step that grew τ by ~10⁸, taken back for going
    /// backwards, left τ ≈ 0 and landing_f32_n150's solution infinite under
    /// an AlmostSolved status (MC1 with `--solver generated-f32`: three
    /// crashes, session 19). f64 takes the step back: its ε leaves the
    /// previous iterate within 10⁻⁸ of itself up to steps 10⁸ times longer
    /// than it, and the copy would cost 1.4 % of a Cortex-M7 solve's
    /// instructions (`cargo xtask pil landing_n150`, median 62.3 → 63.1 ms).
    const KEEPS_ITERATE: bool;
    /// The scalar of the KKT factorisation and its triangular solves: f64
    /// for both scalar types. The quasi-definite factorisation of the
    /// landing problems eliminates equality rows whose pivots are the static
    /// regularisation δ alone, and its Schur complements cancel terms of
    /// size |A|²/δ down to values of order one: seven digits cannot hold
    /// that (an all-f32 landing_n150 solver stopped `Solved` at 2.4 times
    /// the optimal propellant, README "Flight software"), so an f32 solver
    /// stores its iterates, data and scalings in f32 and factorises in f64.
    type Wide: Float;
    /// Conversion to [`Float::Wide`] (exact).
    fn widen(self) -> Self::Wide;
    /// Conversion from [`Float::Wide`] (rounding for f32).
    fn narrow(w: Self::Wide) -> Self;
    /// Conversion from f64 (rounding for f32).
    fn from_f64(v: f64) -> Self;
    /// Conversion to f64.
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;
    /// x^y.
    fn powf(self, y: Self) -> Self;
    /// The default [`Settings`](super::Settings) of this scalar type.
    fn default_settings() -> super::Settings<Self>;

    /// NaN.
    #[inline(always)]
    #[allow(clippy::eq_op)]
    fn is_nan(self) -> bool {
        self != self
    }
    /// Larger of two values; a NaN argument yields the other one (as `f64::max`).
    #[inline(always)]
    fn fmax(self, other: Self) -> Self {
        if other > self || self.is_nan() { other } else { self }
    }
    /// Larger of two values, NaN if either is (as clarabel's norms).
    #[inline(always)]
    fn max_nan(self, other: Self) -> Self {
        if self.is_nan() || other.is_nan() {
            Self::NAN
        } else {
            self.fmax(other)
        }
    }
    /// Smaller of two values; a NaN argument yields the other one (as `f64::min`).
    #[inline(always)]
    fn fmin(self, other: Self) -> Self {
        if other < self || self.is_nan() { other } else { self }
    }
    /// 1/x.
    #[inline(always)]
    fn recip(self) -> Self {
        Self::ONE / self
    }
}

impl Float for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f64::EPSILON;
    const INFINITY: Self = f64::INFINITY;
    const MAX: Self = f64::MAX;
    const NAN: Self = f64::NAN;
    const NORM_SMALL: Self = f64::from_bits(0x2000_0000_0000_0000); // 2^-511
    const NORM_BIG: Self = f64::from_bits(0x5E50_0000_0000_0000); // 2^486
    const NORM_SMALL_SCALE: Self = f64::from_bits(0x6180_0000_0000_0000); // 2^537
    const NORM_BIG_SCALE: Self = f64::from_bits(0x1E50_0000_0000_0000); // 2^-538
    const KEEPS_ITERATE: bool = false;
    type Wide = f64;
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
    #[inline(always)]
    fn narrow(w: f64) -> Self {
        w
    }
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        super::sqrt::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn powf(self, y: Self) -> Self {
        libm::pow(self, y)
    }
    fn default_settings() -> super::Settings<Self> {
        super::Settings::<f64>::new()
    }
}

impl Float for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f32::EPSILON;
    const INFINITY: Self = f32::INFINITY;
    const MAX: Self = f32::MAX;
    const NAN: Self = f32::NAN;
    const NORM_SMALL: Self = f32::from_bits(0x2000_0000); // 2^-63
    const NORM_BIG: Self = f32::from_bits(0x5980_0000); // 2^52
    const NORM_SMALL_SCALE: Self = f32::from_bits(0x6500_0000); // 2^75
    const NORM_BIG_SCALE: Self = f32::from_bits(0x1980_0000); // 2^-76
    const KEEPS_ITERATE: bool = true;
    type Wide = f64;
    #[inline(always)]
    fn widen(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn narrow(w: f64) -> Self {
        w as f32
    }
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        super::sqrt::sqrtf(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn powf(self, y: Self) -> Self {
        libm::powf(self, y)
    }
    fn default_settings() -> super::Settings<Self> {
        super::Settings::<f32>::new()
    }
}
