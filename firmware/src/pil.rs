//! Phase-1 processor-in-the-loop wire format: a guidance [`Problem`] as a
//! flat list of `f64` words, and a fingerprint of a [`Plan`].
//!
//! `cargo xtask pil` records the problems the host's case-B flight asks the
//! generated solver, sends each to the QEMU controller image
//! (`firmware/qemu-controller`) as [`PROBLEM_WORDS`] words, and compares the
//! image's answer with its own solve through [`plan_hash`]. Both sides use
//! this one module, so the field order cannot drift between them. Phase 2
//! (the closed loop over the framed board link) replaces it.

use crate::guidance::{Limits, Model, Phase, Plan, Problem, STAGES, Target};

/// Scalars before the per-stage arrays in [`problem_to_words`].
const SCALARS: usize = 21;

/// Words of one problem: 21 scalars, then `m_ref` (one per stage), then
/// `a_ext` (two per stage).
pub const PROBLEM_WORDS: usize = SCALARS + 3 * STAGES;

/// The words of `p`, in the order [`problem_from_words`] reads them. The
/// phase travels apart ([`phase_code`]); `model.drag` does not travel (the
/// solvers never read it: the guidance turns it into `a_ext`).
pub fn problem_to_words(p: &Problem) -> [f64; PROBLEM_WORDS] {
    let mut w = [0.0; PROBLEM_WORDS];
    let scalars = [
        p.r0[0],
        p.r0[1],
        p.v0[0],
        p.v0[1],
        p.m0,
        p.horizon,
        p.target.r[0],
        p.target.r[1],
        p.target.v[0],
        p.target.v[1],
        p.model.g,
        p.model.isp,
        p.model.t_max,
        p.model.t_reserve,
        p.model.t_min,
        p.model.m_dry,
        p.limits.glide_slope,
        p.limits.glide_slope_share,
        p.limits.rate_max,
        p.limits.tilt_max,
        p.limits.v_max,
    ];
    let (head, tail) = w.split_at_mut(SCALARS);
    head.copy_from_slice(&scalars);
    let (m_ref, a_ext) = tail.split_at_mut(STAGES);
    m_ref.copy_from_slice(&p.m_ref);
    for (d, a) in a_ext.chunks_exact_mut(2).zip(&p.a_ext) {
        d.copy_from_slice(a);
    }
    w
}

/// The problem of `phase` whose words are `w` (see [`problem_to_words`]),
/// planned in vacuum as far as `model.drag` goes.
pub fn problem_from_words(phase: Phase, w: &[f64; PROBLEM_WORDS]) -> Problem {
    let s = |i: usize| w.get(i).copied().unwrap_or(f64::NAN);
    let mut p = Problem {
        phase,
        r0: [s(0), s(1)],
        v0: [s(2), s(3)],
        m0: s(4),
        horizon: s(5),
        target: Target {
            r: [s(6), s(7)],
            v: [s(8), s(9)],
        },
        model: Model {
            g: s(10),
            isp: s(11),
            t_max: s(12),
            t_reserve: s(13),
            t_min: s(14),
            m_dry: s(15),
            drag: None,
        },
        limits: Limits {
            glide_slope: s(16),
            glide_slope_share: s(17),
            rate_max: s(18),
            tilt_max: s(19),
            v_max: s(20),
        },
        m_ref: [0.0; STAGES],
        a_ext: [[0.0; 2]; STAGES],
    };
    let tail = w.get(SCALARS..).unwrap_or(&[]);
    let (m_ref, a_ext) = tail.split_at(tail.len().min(STAGES));
    p.m_ref.iter_mut().zip(m_ref).for_each(|(d, m)| *d = *m);
    for (d, a) in p.a_ext.iter_mut().zip(a_ext.chunks_exact(2)) {
        *d = [a[0], a.get(1).copied().unwrap_or(f64::NAN)];
    }
    p
}

/// The wire code of a phase: 0 landing, 1 launch, 2 coast.
pub const fn phase_code(phase: Phase) -> u8 {
    match phase {
        Phase::Landing => 0,
        Phase::Launch => 1,
        Phase::Coast => 2,
    }
}

/// The phase of a wire code ([`phase_code`]).
pub const fn phase_from_code(code: u8) -> Option<Phase> {
    match code {
        0 => Some(Phase::Landing),
        1 => Some(Phase::Launch),
        2 => Some(Phase::Coast),
        _ => None,
    }
}

/// 64-bit FNV-1a over the bits of every number of `plan` (`t0`, `dt`,
/// then per stage `accel`, `r`, `v`, `mass`) and its phase: equal hashes
/// mean the plans agree bit for bit (up to a 2⁻⁶⁴ collision).
pub fn plan_hash(plan: &Plan) -> u64 {
    let mut h = Fnv::new();
    h.word(u64::from(phase_code(plan.phase)));
    h.f(plan.t0);
    h.f(plan.dt);
    for a in &plan.accel {
        h.f(a[0]);
        h.f(a[1]);
    }
    for (r, (v, m)) in plan.r.iter().zip(plan.v.iter().zip(&plan.mass)) {
        h.f(r[0]);
        h.f(r[1]);
        h.f(v[0]);
        h.f(v[1]);
        h.f(*m);
    }
    h.0
}

/// FNV-1a, 64 bits, fed little-endian words.
struct Fnv(u64);

impl Fnv {
    const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn f(&mut self, x: f64) {
        self.word(x.to_bits());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_problem_survives_the_words() {
        let mut p = problem_from_words(Phase::Landing, &[0.0; PROBLEM_WORDS]);
        p.r0 = [1.0, 2.0];
        p.v0 = [3.0, -4.0];
        p.m0 = 5.0e4;
        p.horizon = 31.5;
        p.target.v = [0.5, 0.25];
        p.model.isp = 282.0;
        p.model.m_dry = 2.2e4;
        p.limits.v_max = 350.0;
        p.m_ref[149] = 7.0;
        p.a_ext[0] = [0.125, -9.0];
        p.a_ext[149] = [1.0, 2.0];
        let back = problem_from_words(Phase::Landing, &problem_to_words(&p));
        assert_eq!(back, p);
        assert_eq!(phase_from_code(phase_code(Phase::Launch)), Some(Phase::Launch));
    }

    #[test]
    fn the_hash_sees_one_bit() {
        let a = Plan::EMPTY;
        let mut b = a;
        b.mass[150] = f64::from_bits(1);
        assert_ne!(plan_hash(&a), plan_hash(&b));
        assert_eq!(plan_hash(&a), plan_hash(&Plan::EMPTY));
    }
}
