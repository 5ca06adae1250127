//! A plan: the solver's answer as the vehicle flies it — thrust
//! acceleration held over each step (zero-order hold), with the predicted
//! states and masses.

use super::problem::{Phase, STAGES};
use crate::plant::{G0, PointMass2, State2};

/// Propellant a plan burns, and how much of it its thrust does not account
/// for.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Burn {
    /// Propellant burned, kg.
    pub burned: f64,
    /// Of it, the part burned beyond the thrust, kg: where the slack σ of
    /// the convexification exceeds the thrust acceleration |u|, the planned
    /// mass falls faster than the planned thrust makes it fall (the
    /// relaxation is not lossless there; a plant that burns propellant only
    /// for thrust ends up heavier than planned).
    pub unthrusted: f64,
}

/// A thrust plan over [`STAGES`] equal steps starting at `t0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Phase the plan flies.
    pub phase: Phase,
    /// Flight time at stage 0, s.
    pub t0: f64,
    /// Step, s.
    pub dt: f64,
    /// Thrust acceleration T/m per stage (x, z), m/s².
    pub accel: [[f64; 2]; STAGES],
    /// Predicted positions, m (stages 0..=N).
    pub r: [[f64; 2]; STAGES + 1],
    /// Predicted velocities, m/s.
    pub v: [[f64; 2]; STAGES + 1],
    /// Predicted masses, kg.
    pub mass: [f64; STAGES + 1],
}

impl Plan {
    /// An empty landing plan at t = 0 (all zero).
    pub const EMPTY: Plan = Plan {
        phase: Phase::Landing,
        t0: 0.0,
        dt: 0.0,
        accel: [[0.0; 2]; STAGES],
        r: [[0.0; 2]; STAGES + 1],
        v: [[0.0; 2]; STAGES + 1],
        mass: [0.0; STAGES + 1],
    };

    /// Flight time at the plan's last stage, s.
    pub fn t_end(&self) -> f64 {
        self.t0 + self.dt * STAGES as f64
    }

    /// Stage whose step holds time `t`; `None` before `t0`, at or after the
    /// end, or for an empty plan.
    pub fn stage_at(&self, t: f64) -> Option<usize> {
        if self.dt.is_nan() || self.dt <= 0.0 || t.is_nan() || t < self.t0 {
            return None;
        }
        let k = libm::floor((t - self.t0) / self.dt);
        if k < STAGES as f64 { Some(k as usize) } else { None }
    }

    /// Start time of the step after the one holding `t` (the next instant the
    /// command changes): the plan's start before it (a plan that begins
    /// after an engines-off coast); `None` past its end.
    pub fn next_switch(&self, t: f64) -> Option<f64> {
        if t < self.t0 && self.dt > 0.0 {
            return Some(self.t0);
        }
        let k = self.stage_at(t)?;
        Some(self.t0 + self.dt * (k + 1) as f64)
    }

    /// Commanded thrust acceleration at `t`: zero outside the plan.
    pub fn accel_at(&self, t: f64) -> [f64; 2] {
        match self.stage_at(t).and_then(|k| self.accel.get(k)) {
            Some(a) => *a,
            None => [0.0; 2],
        }
    }

    /// Predicted mass at `t`, linear between stages, held outside the plan.
    pub fn mass_at(&self, t: f64) -> f64 {
        if self.dt.is_nan() || self.dt <= 0.0 {
            return self.mass[0];
        }
        let s = ((t - self.t0) / self.dt).clamp(0.0, STAGES as f64);
        let k = (libm::floor(s) as usize).min(STAGES - 1);
        let w = s - k as f64;
        let (a, b) = (self.mass[k], self.mass[k + 1]);
        a + w * (b - a)
    }

    /// Predicted position, velocity and mass at `t`, linear between stages,
    /// held outside the plan.
    pub fn state_at(&self, t: f64) -> ([f64; 2], [f64; 2], f64) {
        if self.dt.is_nan() || self.dt <= 0.0 {
            return (self.r[0], self.v[0], self.mass[0]);
        }
        let s = ((t - self.t0) / self.dt).clamp(0.0, STAGES as f64);
        let k = (libm::floor(s) as usize).min(STAGES - 1);
        let w = s - k as f64;
        let lerp = |a: f64, b: f64| a + w * (b - a);
        let (r0, r1, v0, v1) = (self.r[k], self.r[k + 1], self.v[k], self.v[k + 1]);
        (
            [lerp(r0[0], r1[0]), lerp(r0[1], r1[1])],
            [lerp(v0[0], v1[0]), lerp(v0[1], v1[1])],
            lerp(self.mass[k], self.mass[k + 1]),
        )
    }

    /// The acceleration `model` predicts (drag and lift over mass) at the
    /// middle of each step of a new plan starting at `t0` with step `dt`,
    /// along this plan's states: the `a_ext` of the next solve. The body
    /// axis is taken upright (as the plant takes it with the engine off), not
    /// along the planned thrust: the aerodynamic force then depends on the
    /// planned states only, so successive plans cannot feed on the
    /// thrust direction of the last one (a sideways thrust would predict
    /// broadside drag, the next plan would use it, and so on).
    pub fn predicted_aero(&self, model: &PointMass2, t0: f64, dt: f64) -> [[f64; 2]; STAGES] {
        let mut a = [[0.0; 2]; STAGES];
        for (k, ak) in a.iter_mut().enumerate() {
            let t = t0 + dt * (k as f64 + 0.5);
            let (r, v, m) = self.state_at(t);
            if m.is_nan() || m <= 0.0 {
                continue;
            }
            let state = State2 {
                x: r[0],
                z: r[1],
                vx: v[0],
                vz: v[1],
                m,
            };
            let f = model.aero_force(&state, [0.0; 2]);
            *ak = [f[0] / m, f[1] / m];
        }
        a
    }

    /// The plan's masses at the stages of a new plan starting at `t0` with
    /// step `dt`: the tangent points (`m_ref`) for the next solve.
    pub fn reference_masses(&self, t0: f64, dt: f64) -> [f64; STAGES] {
        let mut m = [0.0; STAGES];
        for (k, mk) in m.iter_mut().enumerate() {
            *mk = self.mass_at(t0 + dt * k as f64);
        }
        m
    }

    /// The propellant of the steps starting before `until` and how much of
    /// it the thrust accounts for, with specific impulse `isp`. Each step's
    /// σ is read back from its masses (the specs' mass dynamics
    /// η₊ = η − dt·σ/(Isp·g₀) hold exactly in a solved plan).
    pub fn burn(&self, isp: f64, until: f64) -> Burn {
        let mut b = Burn::default();
        let rate = isp * G0;
        if !(self.dt > 0.0 && rate > 0.0) {
            return b;
        }
        for (k, (a, m)) in self.accel.iter().zip(self.mass.windows(2)).enumerate() {
            if self.t0 + self.dt * k as f64 >= until {
                break;
            }
            let [m0, m1] = [m[0], m[1]];
            if !(m0 > m1 && m1 > 0.0) {
                continue;
            }
            let sigma = libm::log(m0 / m1) * rate / self.dt;
            let u = libm::hypot(a[0], a[1]);
            let dm = m0 - m1;
            b.burned += dm;
            b.unthrusted += dm * (1.0 - (u / sigma).min(1.0));
        }
        b
    }

    /// Thrust magnitude at stage `k` for the predicted mass, N.
    pub fn thrust(&self, k: usize) -> f64 {
        match (self.accel.get(k), self.mass.get(k)) {
            (Some(a), Some(m)) => libm::hypot(a[0], a[1]) * m,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        let mut p = Plan::EMPTY;
        p.t0 = 10.0;
        p.dt = 0.5;
        for k in 0..STAGES {
            p.accel[k] = [k as f64, 1.0];
        }
        for k in 0..=STAGES {
            p.mass[k] = 1000.0 - k as f64;
        }
        p
    }

    #[test]
    fn stages_are_found_by_time() {
        let p = plan();
        assert_eq!(p.stage_at(9.99), None);
        assert_eq!(p.stage_at(10.0), Some(0));
        assert_eq!(p.stage_at(10.74), Some(1));
        assert_eq!(p.stage_at(p.t_end() - 1e-9), Some(STAGES - 1));
        assert_eq!(p.stage_at(p.t_end()), None);
        assert_eq!(p.accel_at(11.2), [2.0, 1.0]);
        assert_eq!(p.accel_at(p.t_end() + 1.0), [0.0, 0.0]);
        assert_eq!(p.next_switch(10.1), Some(10.5));
        assert_eq!(Plan::EMPTY.stage_at(0.0), None);
    }

    #[test]
    fn masses_interpolate_and_hold() {
        let p = plan();
        assert_eq!(p.mass_at(10.25), 999.5);
        assert_eq!(p.mass_at(0.0), 1000.0);
        assert_eq!(p.mass_at(1e6), 1000.0 - STAGES as f64);
        let m = p.reference_masses(11.0, 1.0);
        assert_eq!((m[0], m[1]), (998.0, 996.0));
        assert_eq!(m[STAGES - 1], 1000.0 - STAGES as f64);
    }

    #[test]
    fn the_burn_beyond_the_thrust_is_what_sigma_burns_past_u() {
        let (isp, dt) = (300.0, 0.5);
        let mut p = Plan::EMPTY;
        p.t0 = 2.0;
        p.dt = dt;
        p.mass[0] = 1000.0;
        // stage k: σ = 10 m/s², thrust |u| = 10 on even stages, 4 on odd ones
        for k in 0..STAGES {
            p.accel[k] = if k % 2 == 0 { [6.0, 8.0] } else { [0.0, 4.0] };
            p.mass[k + 1] = p.mass[k] * (-dt * 10.0 / (isp * G0)).exp();
        }
        let b = p.burn(isp, p.t0 + 2.0 * dt);
        let (d0, d1) = (p.mass[0] - p.mass[1], p.mass[1] - p.mass[2]);
        assert!((b.burned - (d0 + d1)).abs() < 1e-9, "{b:?}");
        assert!((b.unthrusted - 0.6 * d1).abs() < 1e-9, "{b:?}");
        let all = p.burn(isp, f64::INFINITY);
        assert!((all.burned - (p.mass[0] - p.mass[STAGES])).abs() < 1e-9);
        assert_eq!(Plan::EMPTY.burn(isp, f64::INFINITY), Burn::default());
    }
}
