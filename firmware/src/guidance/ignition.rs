//! Free ignition time (the thesis's further-work item 1): the landing phase
//! may begin with the engine off and light it at the instant that needs the
//! least propellant.
//!
//! With a throttle floor (`Model::t_min` > 0, the exact Açıkmeşe–Ploen lower
//! bound of `spec/landing_n150.toml`) a plan cannot coast: every stage
//! burns at least `t_min`. Lighting the engine at the start of the phase
//! then wastes propellant fighting gravity at the floor, and a vehicle
//! whose floor exceeds its weight cannot even hover. The ignition search
//! ([`Mpc`](super::Mpc) with [`Ignition::Free`]) predicts the engines-off
//! coast for a delay `c`, runs the arrival-time search from there, and
//! minimises the propellant over `c` (the same scan and Brent refinement as
//! the arrival time, [`minimise`](super::minimise)); a delay whose landing
//! is infeasible within the planning margins counts as infeasible, so the
//! chosen ignition keeps the thrust reserve for the feedback.
//!
//! Without a floor (both thesis vehicles) a plan may already coast inside
//! itself, so a delay can only remove options: the search is for vehicles
//! with one.

use super::mpc::Estimate;
use super::problem::Model;
use crate::plant::{Events, State2};

/// When the engine of a landing phase lights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ignition {
    /// At the start of the phase (the thesis).
    Now,
    /// At the propellant-optimal instant: engines off until then. Only the
    /// time-to-go horizon searches it; the other policies light at once.
    Free,
}

impl Ignition {
    /// Name as on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Ignition::Now => "now",
            Ignition::Free => "free",
        }
    }
}

/// Longest RK4 step of the coast prediction through the aerodynamics, s.
const COAST_STEP: f64 = 0.05;

/// The estimate after `duration` s with the engine off from `est`: through
/// the aerodynamics of `model.drag` when the guidance models them (the
/// plant's own engines-off flight, stopping at the ground), else in vacuum
/// (the closed form of a ballistic arc). A duration that is not positive
/// leaves `est` as it is.
pub fn coasted(model: &Model, est: &Estimate, duration: f64) -> Estimate {
    if duration.is_nan() || duration <= 0.0 {
        return *est;
    }
    match &model.drag {
        Some(plant) => {
            let s = State2 {
                x: est.r[0],
                z: est.r[1],
                vx: est.v[0],
                vz: est.v[1],
                m: est.m,
            };
            let events = Events {
                touchdown: true,
                apogee: false,
                burnout: false,
            };
            let p = plant.propagate(0.0, s, duration, COAST_STEP, events, |_, _| [0.0; 2], |_, _, _| {});
            Estimate {
                r: [p.state.x, p.state.z],
                v: [p.state.vx, p.state.vz],
                m: p.state.m,
            }
        }
        None => {
            let c = duration;
            Estimate {
                r: [est.r[0] + est.v[0] * c, est.r[1] + est.v[1] * c - 0.5 * model.g * c * c],
                v: [est.v[0], est.v[1] - model.g * c],
                m: est.m,
            }
        }
    }
}

/// Time (s) for the vacuum arc from `est` to fall to the height `z`: the
/// upper end of the ignition search. Zero when `est` is already at or below
/// it, infinite without gravity.
pub fn fall_time(g: f64, est: &Estimate, z: f64) -> f64 {
    let h = est.r[1] - z;
    if h.is_nan() || h <= 0.0 {
        return 0.0;
    }
    if g.is_nan() || g <= 0.0 {
        return f64::INFINITY;
    }
    let vz = est.v[1];
    (vz + libm::sqrt(vz * vz + 2.0 * g * h)) / g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{EARTH, FALCON9, PointMass2};

    fn model(drag: bool) -> Model {
        let mut plant = PointMass2::new(FALCON9, EARTH);
        plant.aero = drag;
        Model {
            g: EARTH.g,
            isp: FALCON9.isp,
            t_max: FALCON9.t_max(),
            t_reserve: 0.0,
            t_min: 0.0,
            m_dry: FALCON9.dry_mass,
            drag: drag.then_some(plant),
        }
    }

    const EST: Estimate = Estimate {
        r: [1000.0, 5000.0],
        v: [-20.0, 30.0],
        m: 1.0e5,
    };

    #[test]
    fn the_vacuum_coast_is_the_ballistic_arc() {
        let m = model(false);
        let e = coasted(&m, &EST, 10.0);
        assert_eq!(e.r[0], 1000.0 - 200.0);
        assert!((e.r[1] - (5000.0 + 300.0 - 0.5 * m.g * 100.0)).abs() < 1e-9);
        assert!((e.v[1] - (30.0 - m.g * 10.0)).abs() < 1e-12);
        assert_eq!(e.m, EST.m);
        assert_eq!(coasted(&m, &EST, 0.0), EST);
        assert_eq!(coasted(&m, &EST, f64::NAN), EST);
        // it reaches the ground at the fall time
        let t = fall_time(m.g, &EST, 0.0);
        assert!(coasted(&m, &EST, t).r[1].abs() < 1e-6, "{t}");
        assert_eq!(fall_time(m.g, &coasted(&m, &EST, t + 1.0), 0.0), 0.0);
        assert_eq!(fall_time(0.0, &EST, 0.0), f64::INFINITY);
    }

    #[test]
    fn the_coast_through_the_air_is_the_plants_and_slower_than_vacuum() {
        let (air, vacuum) = (coasted(&model(true), &EST, 30.0), coasted(&model(false), &EST, 30.0));
        // drag brakes the fall and the drift
        assert!(air.v[1] > vacuum.v[1] + 1.0, "{air:?} {vacuum:?}");
        assert!(air.r[0] > vacuum.r[0], "{air:?} {vacuum:?}");
        assert_eq!(air.m, EST.m, "engines off: no propellant");
        // an aerodynamics-free plant coasts the vacuum arc (to RK4's accuracy)
        let mut m = model(true);
        if let Some(p) = m.drag.as_mut() {
            p.aero = false;
        }
        let e = coasted(&m, &EST, 30.0);
        assert!(
            (e.r[1] - vacuum.r[1]).abs() < 1e-6 && (e.v[1] - vacuum.v[1]).abs() < 1e-9,
            "{e:?}"
        );
    }
}
