//! The 2-D point mass with thrust components (thesis eq. 3.14), the model of
//! all the thesis's MPC results, here with lift as well as drag.
//!
//! Angle of attack: the body axis is the applied thrust's direction while
//! the engine burns (the engine is fixed at the bottom of the body, thesis
//! §3.1.7) and vertical up when it is off (the stage stands upright, as a
//! first stage falls tail-first); the angle of attack is the angle between
//! that axis and the velocity, in [0, π]. See [`aero`] for the
//! forces.

use super::events::{Events, Propagation, crossings};
use super::integrate::{self, Plant};
use super::{OFF_FRACTION, Planet, Vehicle, aero};

/// State of the 2-D point mass: x horizontal, z up, origin at the pad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State2 {
    /// Horizontal position (m).
    pub x: f64,
    /// Altitude (m).
    pub z: f64,
    /// Horizontal velocity (m/s).
    pub vx: f64,
    /// Vertical velocity (m/s).
    pub vz: f64,
    /// Mass (kg).
    pub m: f64,
}

impl State2 {
    /// The state as `[x, z, vx, vz, m]`.
    pub const fn to_array(&self) -> [f64; 5] {
        [self.x, self.z, self.vx, self.vz, self.m]
    }

    /// The state from `[x, z, vx, vz, m]`.
    pub const fn from_array(a: [f64; 5]) -> Self {
        let [x, z, vx, vz, m] = a;
        Self { x, z, vx, vz, m }
    }
}

/// A vehicle flying as a point mass over a planet in the x–z plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointMass2 {
    /// The vehicle (thrust, Isp, masses, size).
    pub vehicle: Vehicle,
    /// The planet (gravity, atmosphere).
    pub planet: Planet,
    /// Whether drag and lift act (they also vanish without atmosphere).
    pub aero: bool,
}

/// The thrust produced for a command, shared by the point-mass models:
/// magnitude clipped to [t_min, t_max], zero below the off threshold or at
/// dry mass (`lit` false).
pub(crate) fn clip_thrust<const K: usize>(vehicle: &Vehicle, lit: bool, cmd: [f64; K]) -> [f64; K] {
    let t_max = vehicle.t_max();
    let mag = libm::sqrt(cmd.iter().map(|c| c * c).sum::<f64>());
    if !(lit && mag > 0.0 && mag >= OFF_FRACTION * t_max && mag.is_finite()) {
        return [0.0; K];
    }
    let target = mag.max(vehicle.t_min()).min(t_max);
    cmd.map(|c| c * (target / mag))
}

impl PointMass2 {
    /// The plant with drag and lift on.
    pub const fn new(vehicle: Vehicle, planet: Planet) -> Self {
        Self {
            vehicle,
            planet,
            aero: true,
        }
    }

    /// The thrust force actually produced for a commanded force `[Tx, Tz]`
    /// (N): its magnitude clipped to [`Vehicle::t_min`, `Vehicle::t_max`];
    /// zero when the command's magnitude is below [`OFF_FRACTION`] of
    /// `t_max` (engine off), or not finite, or once `m <= dry_mass`.
    pub fn applied_thrust(&self, s: &State2, cmd: [f64; 2]) -> [f64; 2] {
        clip_thrust(&self.vehicle, s.m > self.vehicle.dry_mass, cmd)
    }

    /// The aerodynamic force `[Fx, Fz]` (N) for the applied thrust (zero
    /// when `aero` is off): body axis along the thrust, or up when the
    /// engine is off.
    pub fn aero_force(&self, s: &State2, thrust: [f64; 2]) -> [f64; 2] {
        if !self.aero {
            return [0.0; 2];
        }
        let on = libm::hypot(thrust[0], thrust[1]) >= OFF_FRACTION * self.vehicle.t_max();
        let body = if on {
            [thrust[0], 0.0, thrust[1]]
        } else {
            [0.0, 0.0, 1.0]
        };
        let f = aero::force(&self.planet, &self.vehicle, s.z, &[s.vx, 0.0, s.vz], &body);
        [f[0], f[2]]
    }

    /// Time derivative `[ẋ, ż, v̇x, v̇z, ṁ]` for the applied thrust (N):
    /// drag opposite the velocity and lift perpendicular to it from the
    /// tables when `aero`, gravity −g along z, `ṁ = −|T| / (Isp G0)`.
    pub fn derivative(&self, s: &State2, thrust: [f64; 2]) -> [f64; 5] {
        let [fx, fz] = self.aero_force(s, thrust);
        let mag = libm::hypot(thrust[0], thrust[1]);
        [
            s.vx,
            s.vz,
            (thrust[0] + fx) / s.m,
            (thrust[1] + fz) / s.m - self.planet.g,
            -self.vehicle.mass_flow(mag),
        ]
    }

    /// Integrates from `(t0, s)` for `duration` seconds in equal RK4 steps no
    /// longer than `max_step` (`n = ceil(duration / max_step)`), the force
    /// command given by `cmd(t, &state)` at every RK4 stage, stopping at the
    /// first enabled event, located inside its step (see
    /// [`integrate`]). The main thrust is cut at dry mass
    /// (the step is split there) whether or not burnout is an enabled event.
    /// `observe(t, &state, applied_thrust)` is called after every step (and
    /// sub-step) and at the event (`cmd` is called there too, to report the
    /// applied thrust, and again at every event-location trial). A duration that is not positive returns
    /// the start unobserved; a `max_step` that is not positive means one step.
    /// Events need the start on their positive side: a start on the ground
    /// is no touchdown, a start at or below dry mass no burnout.
    #[allow(clippy::too_many_arguments)]
    pub fn propagate<C: FnMut(f64, &State2) -> [f64; 2], O: FnMut(f64, &State2, [f64; 2])>(
        &self,
        t0: f64,
        s: State2,
        duration: f64,
        max_step: f64,
        events: Events,
        cmd: C,
        observe: O,
    ) -> Propagation<State2> {
        let watched = crossings(events, 1, 3, 4, self.vehicle.dry_mass);
        let (t, state, event) = integrate::propagate(self, t0, s, duration, max_step, &watched, cmd, observe);
        Propagation { t, state, event }
    }
}

impl Plant<5> for PointMass2 {
    type State = State2;
    type Cmd = [f64; 2];
    fn pack(s: &State2) -> [f64; 5] {
        s.to_array()
    }
    fn unpack(y: &[f64; 5]) -> State2 {
        State2::from_array(*y)
    }
    fn lit(&self, s: &State2) -> bool {
        s.m > self.vehicle.dry_mass
    }
    fn applied(&self, _: &State2, cmd: [f64; 2], lit: bool) -> [f64; 2] {
        clip_thrust(&self.vehicle, lit, cmd)
    }
    fn rate(&self, s: &State2, applied: [f64; 2]) -> [f64; 5] {
        self.derivative(s, applied)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{DUMMY, EARTH, MOON};
    use super::*;

    #[test]
    fn engine_off_body_is_upright_so_a_vertical_fall_feels_pure_drag() {
        let p = PointMass2::new(DUMMY, EARTH);
        // Falling straight down at Mach 0.8: angle of attack π, CL = 0.
        let s = State2 {
            x: 0.0,
            z: 1000.0,
            vx: 0.0,
            vz: -0.8 * 340.0,
            m: 10e3,
        };
        let [fx, fz] = p.aero_force(&s, [0.0; 2]);
        let q = 0.5 * EARTH.density(1000.0) * s.vz * s.vz;
        let area = core::f64::consts::PI; // R = 1 m, end disc
        assert_eq!(fx, 0.0);
        assert!((fz - q * area * 0.5).abs() < 1e-9 * fz);
    }

    #[test]
    fn no_atmosphere_no_aero() {
        let p = PointMass2::new(DUMMY, MOON);
        let s = State2 {
            x: 0.0,
            z: 10.0,
            vx: 300.0,
            vz: -400.0,
            m: 10e3,
        };
        let d = p.derivative(&s, [1e5, 2e5]);
        assert_eq!(d[2], 1e5 / 10e3);
        assert_eq!(d[3], 2e5 / 10e3 - 1.62);
    }
}
