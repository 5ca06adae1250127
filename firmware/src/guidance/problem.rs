//! What the guidance asks a solver: one phase's optimal-control problem
//! from the current state, and its translation into the parameters of the
//! generated solvers (`spec/landing_n150.toml`, `spec/launch_n150.toml`).

use generated_solver::ipm::Float;
use generated_solver::{landing_f32_n150, landing_limits_n150, landing_n150, launch_n150};

use crate::plant::PointMass2;

/// Stages of every guidance problem (the specs' `N`).
pub const STAGES: usize = 150;

/// Flight phase a problem belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Powered ascent to a target point with a least final velocity
    /// (thesis table 3.1, column launch; `spec/launch_n150.toml`).
    Launch,
    /// Engines off until the apogee.
    Coast,
    /// Powered descent to the pad at rest (`spec/landing_n150.toml`).
    Landing,
}

impl Phase {
    /// Lower-case name, as in logs and CSV files.
    pub const fn name(self) -> &'static str {
        match self {
            Phase::Launch => "launch",
            Phase::Coast => "coast",
            Phase::Landing => "landing",
        }
    }
}

/// The vehicle and planet as the guidance models them. Kept apart from the
/// plant's data on purpose: the optimiser's model (no aerodynamics, constant
/// gravity) is not the plant, and studies may perturb one and not the other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Gravity, m/s².
    pub g: f64,
    /// Specific impulse, s.
    pub isp: f64,
    /// Maximum thrust the guidance plans with, N (below the engine's, for
    /// a margin).
    pub t_max: f64,
    /// Thrust above `t_max` held in reserve, N: the arrival-time search
    /// plans with `t_max + t_reserve` only when no plan exists at `t_max`
    /// (0: never).
    pub t_reserve: f64,
    /// Minimum thrust while the engine burns, N.
    pub t_min: f64,
    /// Dry mass, kg.
    pub m_dry: f64,
    /// The aerodynamics the guidance predicts along its previous plan and
    /// hands to the solver as a known acceleration per stage (`a_ext` in the
    /// specs); `None` plans in vacuum.
    pub drag: Option<PointMass2>,
}

/// The target of a phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Final position (x, z), m.
    pub r: [f64; 2],
    /// Final velocity (landing: exactly; launch: the least value per
    /// component), m/s.
    pub v: [f64; 2],
}

/// Constraint settings particular to one phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Landing: minimum elevation of the vehicle seen from the pad, rad.
    pub glide_slope: f64,
    /// Landing without a fixed cone (`glide_slope` 0): each solve uses a
    /// cone of this share of the vehicle's current elevation seen from the
    /// pad (at most [`Limits::DEFAULT`]'s 5°), so a start anywhere above
    /// the ground stays inside it and no plan skims the ground far from the
    /// pad; 0 for none (then only z ≥ 0 at the plan's nodes).
    pub glide_slope_share: f64,
    /// Launch, and landing with the direction limits
    /// ([`Problem::landing_limits_params`]): maximum turn rate of the thrust
    /// direction, rad/s.
    pub rate_max: f64,
    /// Landing with the direction limits: largest angle between the thrust
    /// and the vertical, rad.
    pub tilt_max: f64,
    /// Landing with the direction limits: largest speed, m/s.
    pub v_max: f64,
}

impl Limits {
    /// The specs' defaults: 5° glide slope, 0.1 rad/s turn rate, tilt up to
    /// 40° (`aoa_max` of `spec/landing_limits_n150.toml` about the vertical),
    /// 350 m/s.
    pub const DEFAULT: Limits = Limits {
        glide_slope: 0.087_266_462_6,
        glide_slope_share: 0.0,
        rate_max: 0.1,
        tilt_max: 0.698_131_700_8,
        v_max: 350.0,
    };

    /// The cone a landing solve from `r` to the pad `rf` uses, rad.
    pub fn glide_slope_from(&self, r: [f64; 2], rf: [f64; 2]) -> f64 {
        if self.glide_slope > 0.0 || self.glide_slope_share <= 0.0 {
            return self.glide_slope;
        }
        let elevation = libm::atan2(r[1] - rf[1], libm::fabs(r[0] - rf[0]));
        let cone = self.glide_slope_share * elevation;
        // NaN (a broken estimate) falls to 0, the solver rejects the rest.
        if cone > 0.0 {
            cone.min(Self::DEFAULT.glide_slope)
        } else {
            0.0
        }
    }
}

/// One guidance problem: fly `phase` from `r0, v0, m0` to `target` in
/// `horizon` seconds, with [`STAGES`] equal steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem {
    /// Landing or launch ([`Phase::Coast`] has no problem).
    pub phase: Phase,
    /// Position now, m.
    pub r0: [f64; 2],
    /// Velocity now, m/s.
    pub v0: [f64; 2],
    /// Mass now, kg.
    pub m0: f64,
    /// Time to the target, s.
    pub horizon: f64,
    /// Where to go.
    pub target: Target,
    /// Vehicle and planet.
    pub model: Model,
    /// Phase constraints.
    pub limits: Limits,
    /// Tangent point of the thrust-bound linearisation at each stage, kg
    /// (the previous plan's mass; zeros for the Açıkmeşe–Ploen least-mass
    /// profile).
    pub m_ref: [f64; STAGES],
    /// Known extra acceleration at each stage (x, z), m/s² (drag and lift
    /// predicted along the previous plan; zeros in vacuum).
    pub a_ext: [[f64; 2]; STAGES],
}

/// Sets the parameters every generated guidance spec shares (step,
/// vehicle, planet, boundary conditions, tangent masses) in `$p` from the
/// problem `$s`, each value rounded to the spec's scalar `$r`
/// ([`Float::from_f64`]: the value itself in f64, the nearest f32 in f32,
/// where a value beyond f32's range becomes infinite and the solver
/// rejects it as `InvalidParameters`): the specs' `Params` are distinct
/// types with these fields in common.
macro_rules! common_params {
    ($s:ident, $p:ident, $r:ty) => {
        let to = <$r as Float>::from_f64;
        $p.dt = to($s.dt());
        $p.g = to($s.model.g);
        $p.isp = to($s.model.isp);
        $p.Tmax = to($s.model.t_max);
        $p.Tmin = to($s.model.t_min);
        $p.m0 = to($s.m0);
        $p.m_dry = to($s.model.m_dry);
        $p.r0 = $s.r0.map(to);
        $p.v0 = $s.v0.map(to);
        $p.rf = $s.target.r.map(to);
        $p.vf = $s.target.v.map(to);
        for (d, m) in $p.m_ref.iter_mut().zip(&$s.m_ref) {
            *d = [to(*m)];
        }
    };
}

impl Problem {
    /// The step of the plan, s.
    pub fn dt(&self) -> f64 {
        self.horizon / STAGES as f64
    }

    /// Parameters of the generated landing solver.
    pub fn landing_params(&self) -> landing_n150::Params {
        let mut p = landing_n150::Params::DEFAULT;
        common_params!(self, p, f64);
        p.glide_slope = self.limits.glide_slope_from(self.r0, self.target.r);
        p.a_ext = self.a_ext;
        p
    }

    /// Parameters of the generated f32 landing solver
    /// (`spec/landing_f32_n150.toml`, landing_n150 with `scalar = "f32"`):
    /// [`Problem::landing_params`], each rounded to the nearest f32.
    pub fn landing_f32_params(&self) -> landing_f32_n150::Params {
        let mut p = landing_f32_n150::Params::DEFAULT;
        common_params!(self, p, f32);
        p.glide_slope = f32::from_f64(self.limits.glide_slope_from(self.r0, self.target.r));
        // in place: a mapped copy would be one more temporary on the stack
        for (d, a) in p.a_ext.iter_mut().zip(&self.a_ext) {
            *d = a.map(f32::from_f64);
        }
        p
    }

    /// Parameters of the generated landing solver with the thrust-direction
    /// limits (`spec/landing_limits_n150.toml`): this landing's parameters,
    /// the turn rate [`Limits::rate_max`], the thrust kept within
    /// [`Limits::tilt_max`] of the vertical (the pointing cone about
    /// `axis = [0, 1]` at every stage) and the speed below [`Limits::v_max`].
    /// That spec has no `a_ext`: it plans in vacuum.
    pub fn landing_limits_params(&self) -> landing_limits_n150::Params {
        let mut p = landing_limits_n150::Params::DEFAULT;
        common_params!(self, p, f64);
        p.glide_slope = self.limits.glide_slope_from(self.r0, self.target.r);
        p.rate_max = self.limits.rate_max;
        p.aoa_max = self.limits.tilt_max;
        p.axis = [[0.0, 1.0]; STAGES];
        p.v_max = self.limits.v_max;
        p
    }

    /// Parameters of the generated launch solver.
    pub fn launch_params(&self) -> launch_n150::Params {
        let mut p = launch_n150::Params::DEFAULT;
        common_params!(self, p, f64);
        p.rate_max = self.limits.rate_max;
        p.a_ext = self.a_ext;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(phase: Phase) -> Problem {
        Problem {
            phase,
            r0: [1.0, 2.0],
            v0: [3.0, 4.0],
            m0: 5.0e3,
            horizon: 30.0,
            target: Target {
                r: [6.0, 7.0],
                v: [8.0, 9.0],
            },
            model: Model {
                g: 3.7,
                isp: 300.0,
                t_max: 1.0e5,
                t_reserve: 0.0,
                t_min: 1.0e4,
                m_dry: 1.0e3,
                drag: None,
            },
            limits: Limits {
                glide_slope_share: 0.0,
                glide_slope: 0.2,
                rate_max: 0.3,
                tilt_max: 0.5,
                v_max: 300.0,
            },
            m_ref: [4.0e3; STAGES],
            a_ext: [[0.5, -0.25]; STAGES],
        }
    }

    #[test]
    fn landing_parameters_carry_every_field() {
        let p = problem(Phase::Landing).landing_params();
        assert_eq!(p.dt, 30.0 / 150.0);
        assert_eq!((p.g, p.isp, p.Tmax, p.Tmin, p.m_dry), (3.7, 300.0, 1.0e5, 1.0e4, 1.0e3));
        assert_eq!(
            (p.r0, p.v0, p.rf, p.vf),
            ([1.0, 2.0], [3.0, 4.0], [6.0, 7.0], [8.0, 9.0])
        );
        assert_eq!((p.m0, p.glide_slope), (5.0e3, 0.2));
        assert!(p.m_ref.iter().all(|m| m[0] == 4.0e3));
        assert!(p.a_ext.iter().all(|a| *a == [0.5, -0.25]));
        assert_eq!(p.check(), Ok(()));
    }

    #[test]
    fn f32_landing_parameters_are_the_f64_ones_rounded() {
        let mut prob = problem(Phase::Landing);
        prob.r0 = [0.1, 1.0e3 / 3.0];
        let (w, p) = (prob.landing_params(), prob.landing_f32_params());
        assert_eq!(landing_f32_n150::NAMES, landing_n150::NAMES);
        for i in 0..landing_n150::NAMES.len() {
            let (wide, narrow) = (w.values(i).unwrap_or(&[]), p.values(i).unwrap_or(&[]));
            assert!(!wide.is_empty(), "{}", landing_n150::NAMES[i]);
            assert_eq!(wide.len(), narrow.len(), "{}", landing_n150::NAMES[i]);
            for (&a, &b) in wide.iter().zip(narrow) {
                assert_eq!(a as f32, b, "{}", landing_n150::NAMES[i]);
            }
        }
        assert_eq!(p.r0, [0.1f32, 333.33334]);
        assert_eq!(p.check(), Ok(()));
        // beyond f32's range: infinite, which the solver refuses
        prob.m0 = 1.0e40;
        assert!(prob.landing_f32_params().check().is_err());
    }

    #[test]
    fn limited_landing_parameters_carry_every_field() {
        let p = problem(Phase::Landing).landing_limits_params();
        assert_eq!(p.dt, 30.0 / 150.0);
        assert_eq!((p.g, p.isp, p.Tmax, p.Tmin, p.m_dry), (3.7, 300.0, 1.0e5, 1.0e4, 1.0e3));
        assert_eq!(
            (p.r0, p.v0, p.rf, p.vf),
            ([1.0, 2.0], [3.0, 4.0], [6.0, 7.0], [8.0, 9.0])
        );
        assert_eq!((p.m0, p.glide_slope, p.rate_max), (5.0e3, 0.2, 0.3));
        assert_eq!((p.aoa_max, p.v_max), (0.5, 300.0));
        assert!(p.axis.iter().all(|a| *a == [0.0, 1.0]));
        assert!(p.m_ref.iter().all(|m| m[0] == 4.0e3));
        assert_eq!(p.check(), Ok(()));
    }

    #[test]
    fn launch_parameters_carry_every_field() {
        let p = problem(Phase::Launch).launch_params();
        assert_eq!(p.dt, 0.2);
        assert_eq!((p.rate_max, p.m0, p.rf, p.vf), (0.3, 5.0e3, [6.0, 7.0], [8.0, 9.0]));
        assert!(p.m_ref.iter().all(|m| m[0] == 4.0e3));
        assert!(p.a_ext.iter().all(|a| *a == [0.5, -0.25]));
        assert_eq!(p.check(), Ok(()));
    }

    #[test]
    fn the_elevation_cone_is_a_share_of_the_elevation_up_to_five_degrees() {
        let share = Limits {
            glide_slope: 0.0,
            glide_slope_share: 0.5,
            ..Limits::DEFAULT
        };
        let five = Limits::DEFAULT.glide_slope;
        // 45° up: half is 22.5°, capped at 5°.
        assert_eq!(share.glide_slope_from([1000.0, 1000.0], [0.0; 2]), five);
        // 10 m up at 1 km (0.573°): half of it.
        let low = share.glide_slope_from([-1000.0, 10.0], [0.0; 2]);
        assert!((low - 0.5 * (10.0f64 / 1000.0).atan()).abs() < 1e-15, "{low}");
        // On or below the ground, or a NaN estimate: no cone.
        assert_eq!(share.glide_slope_from([1000.0, -1.0], [0.0; 2]), 0.0);
        assert_eq!(share.glide_slope_from([f64::NAN, 10.0], [0.0; 2]), 0.0);
        // A fixed cone wins; no share, no cone.
        assert_eq!(Limits::DEFAULT.glide_slope_from([1000.0, 10.0], [0.0; 2]), five);
        let none = Limits {
            glide_slope_share: 0.0,
            ..share
        };
        assert_eq!(none.glide_slope_from([1000.0, 1000.0], [0.0; 2]), 0.0);
    }
}
