//! Seeded parameter draws around a spec's defaults, for `cargo xtask
//! verify`, `cargo xtask bench` and the agreement tests.
//!
//! Draw `i` of seed `s` is always the same. Draws cycle through four kinds:
//! mild (every value ±5 %), strong (±30 %, often infeasible), one parameter
//! scaled by a power of ten between 10⁻² and 10² (badly scaled, often
//! infeasible), and the defaults themselves with ±1 % noise. Values are
//! clamped to the declared range, so every draw is a valid parameter set.

use crate::params::{ParamDecl, ParamValues};

/// splitmix64: small, fast, good enough for test draws.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9e37_79b9_7f4a_7c15)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−1, 1).
    pub fn sym(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
}

/// What kind of draw `i` is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawKind {
    /// ±5 % on every value.
    Mild,
    /// ±30 % on every value.
    Strong,
    /// One parameter scaled by 10^u, u ∈ [−2, 2].
    Scaled,
    /// ±1 % on every value.
    Near,
}

impl DrawKind {
    /// The kind of draw `i`.
    pub fn of(i: usize) -> Self {
        match i % 4 {
            0 => Self::Mild,
            1 => Self::Strong,
            2 => Self::Scaled,
            _ => Self::Near,
        }
    }
}

fn clamp(d: &ParamDecl, v: f64) -> f64 {
    let v = d.min.map_or(v, |lo| v.max(lo));
    d.max.map_or(v, |hi| v.min(hi))
}

/// Draw `i` of `seed` for parameters `decls`.
pub fn draw(decls: &[ParamDecl], seed: u64, i: usize) -> ParamValues {
    let mut rng = Rng::new(seed.wrapping_mul(0x1000_0000_01b3).wrapping_add(i as u64));
    let mut values = ParamValues::defaults(decls);
    let kind = DrawKind::of(i);
    let scaled = (rng.next_u64() % decls.len().max(1) as u64) as usize;
    let factor = 10f64.powf(2.0 * rng.sym());
    for (pi, (d, vals)) in decls.iter().zip(values.values.iter_mut()).enumerate() {
        for v in vals.iter_mut() {
            let r = rng.sym();
            let x = match kind {
                DrawKind::Mild => *v * (1.0 + 0.05 * r),
                DrawKind::Strong => *v * (1.0 + 0.3 * r),
                DrawKind::Near => *v * (1.0 + 0.01 * r),
                DrawKind::Scaled if pi == scaled => *v * factor,
                DrawKind::Scaled => *v,
            };
            *v = clamp(d, x);
        }
    }
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_reproducible_and_in_range() {
        let t = crate::spec::from_text("t.toml", include_str!("../../spec/tiny_n3.toml")).unwrap();
        let a = draw(&t.params, 7, 5);
        assert_eq!(a.values, draw(&t.params, 7, 5).values);
        assert_ne!(a.values, draw(&t.params, 7, 6).values);
        for i in 0..40 {
            let v = draw(&t.params, 1, i);
            for (d, vals) in t.params.iter().zip(&v.values) {
                for x in vals {
                    assert!(d.min.is_none_or(|lo| *x >= lo) && d.max.is_none_or(|hi| *x <= hi));
                }
            }
        }
    }
}
