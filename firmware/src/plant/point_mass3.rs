//! The 3-D point mass: the 2-D model's equations with a 3-vector position,
//! velocity and thrust, z up at index 2 (as `spec/landing3d_n100.toml`).
//!
//! Angle of attack and aerodynamics as in [`point_mass`](super::point_mass):
//! body axis along the applied thrust, or up when the engine is off.

use super::events::{Events, Propagation, crossings};
use super::integrate::{self, Plant};
use super::point_mass::clip_thrust;
use super::vec3::norm;
use super::{OFF_FRACTION, Planet, Vehicle, aero};

/// State of the 3-D point mass; index 2 of `r` and `v` is up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State3 {
    /// Position (m), origin at the pad.
    pub r: [f64; 3],
    /// Velocity (m/s).
    pub v: [f64; 3],
    /// Mass (kg).
    pub m: f64,
}

impl State3 {
    /// The state as `[r0, r1, r2, v0, v1, v2, m]`.
    pub const fn to_array(&self) -> [f64; 7] {
        let ([r0, r1, r2], [v0, v1, v2]) = (self.r, self.v);
        [r0, r1, r2, v0, v1, v2, self.m]
    }

    /// The state from `[r0, r1, r2, v0, v1, v2, m]`.
    pub const fn from_array(a: [f64; 7]) -> Self {
        let [r0, r1, r2, v0, v1, v2, m] = a;
        Self {
            r: [r0, r1, r2],
            v: [v0, v1, v2],
            m,
        }
    }
}

/// A vehicle flying as a point mass over a planet in 3-D.
#[derive(Clone, Copy, Debug)]
pub struct PointMass3 {
    /// The vehicle (thrust, Isp, masses, size).
    pub vehicle: Vehicle,
    /// The planet (gravity, atmosphere).
    pub planet: Planet,
    /// Whether drag and lift act (they also vanish without atmosphere).
    pub aero: bool,
}

impl PointMass3 {
    /// The plant with drag and lift on.
    pub const fn new(vehicle: Vehicle, planet: Planet) -> Self {
        Self {
            vehicle,
            planet,
            aero: true,
        }
    }

    /// The thrust force actually produced for a commanded force (N): as
    /// [`PointMass2::applied_thrust`](super::PointMass2::applied_thrust).
    pub fn applied_thrust(&self, s: &State3, cmd: [f64; 3]) -> [f64; 3] {
        clip_thrust(&self.vehicle, s.m > self.vehicle.dry_mass, cmd)
    }

    /// The aerodynamic force (N) for the applied thrust (zero when `aero` is
    /// off): body axis along the thrust, or up when the engine is off.
    pub fn aero_force(&self, s: &State3, thrust: [f64; 3]) -> [f64; 3] {
        if !self.aero {
            return [0.0; 3];
        }
        let on = norm(&thrust) >= OFF_FRACTION * self.vehicle.t_max();
        let body = if on { thrust } else { [0.0, 0.0, 1.0] };
        aero::force(&self.planet, &self.vehicle, s.r[2], &s.v, &body)
    }

    /// Time derivative `[ṙ, v̇, ṁ]` (packed as [`State3::to_array`]) for the
    /// applied thrust (N): aerodynamics when `aero`, gravity −g along index 2,
    /// `ṁ = −|T| / (Isp G0)`.
    pub fn derivative(&self, s: &State3, thrust: [f64; 3]) -> [f64; 7] {
        let [fx, fy, fz] = self.aero_force(s, thrust);
        let [tx, ty, tz] = thrust;
        let [vx, vy, vz] = s.v;
        [
            vx,
            vy,
            vz,
            (tx + fx) / s.m,
            (ty + fy) / s.m,
            (tz + fz) / s.m - self.planet.g,
            -self.vehicle.mass_flow(norm(&thrust)),
        ]
    }

    /// Integrates like [`PointMass2::propagate`](super::PointMass2::propagate),
    /// with touchdown on `r[2]` and apogee on `v[2]`.
    #[allow(clippy::too_many_arguments)]
    pub fn propagate<C: FnMut(f64, &State3) -> [f64; 3], O: FnMut(f64, &State3, [f64; 3])>(
        &self,
        t0: f64,
        s: State3,
        duration: f64,
        max_step: f64,
        events: Events,
        cmd: C,
        observe: O,
    ) -> Propagation<State3> {
        let watched = crossings(events, 2, 5, 6, self.vehicle.dry_mass);
        let (t, state, event) = integrate::propagate(self, t0, s, duration, max_step, &watched, cmd, observe);
        Propagation { t, state, event }
    }
}

impl Plant<7> for PointMass3 {
    type State = State3;
    type Cmd = [f64; 3];
    fn pack(s: &State3) -> [f64; 7] {
        s.to_array()
    }
    fn unpack(y: &[f64; 7]) -> State3 {
        State3::from_array(*y)
    }
    fn lit(&self, s: &State3) -> bool {
        s.m > self.vehicle.dry_mass
    }
    fn applied(&self, _: &State3, cmd: [f64; 3], lit: bool) -> [f64; 3] {
        clip_thrust(&self.vehicle, lit, cmd)
    }
    fn rate(&self, s: &State3, applied: [f64; 3]) -> [f64; 7] {
        self.derivative(s, applied)
    }
}
