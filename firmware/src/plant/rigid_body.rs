//! The 2-D rigid body (thesis §3.1.8, eqs. 3.15–3.18): the point mass plus
//! the attitude θ and rate ω of a uniform cylinder.
//!
//! Actuators: the main thrust `T` along the body axis `b = (cos θ, sin θ)`
//! (θ from +x, π/2 upright; the engine is fixed, thesis eq. 3.37) and two
//! side thrusters at the top, left `TL` and right `TR`, each pushing
//! sideways. The torque about the centre of mass (at mid-length) is
//! `M = (L/2)(TR − TL)`, the inertia `I = m L² / 12`, so
//! `ω̇ = 6 (TR − TL) / (m L)`; positive torque turns θ up (counter-clockwise).
//!
//! Side-thruster force: eq. 3.15 leaves the side thrusters out of the
//! translational equations. Physically a force at the top that makes that
//! torque is `(TR − TL)` along `p = (−sin θ, cos θ)` (the right thruster,
//! on the +x side when upright, fires outward and pushes the top to −x), and
//! it moves the centre of mass too; this model adds it when `side_force` is
//! set (the default) and follows eq. 3.15 exactly when it is not. The side
//! thrusters draw on a separate supply that is not modelled (eq. 3.15's
//! `ṁ = −|T| / (Isp G0)` counts the main engines only), so they work at dry
//! mass too. Their force is clipped to [0, `side_thrust_max`].
//!
//! Aerodynamics as for the point mass, with the body axis always `b`; the
//! centre of pressure is at the centre of mass (thesis §3.1.3), so the air
//! makes no torque.

use super::events::{Events, Propagation, crossings};
use super::integrate::{self, Plant};
use super::{OFF_FRACTION, Planet, Vehicle, aero};

/// State of the 2-D rigid body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidState2 {
    /// Horizontal position (m), origin at the pad.
    pub x: f64,
    /// Altitude (m).
    pub z: f64,
    /// Horizontal velocity (m/s).
    pub vx: f64,
    /// Vertical velocity (m/s).
    pub vz: f64,
    /// Body-axis angle from +x (rad); π/2 is upright.
    pub theta: f64,
    /// Angular velocity (rad/s), counter-clockwise positive.
    pub omega: f64,
    /// Mass (kg).
    pub m: f64,
}

impl RigidState2 {
    /// The state as `[x, z, vx, vz, theta, omega, m]`.
    pub const fn to_array(&self) -> [f64; 7] {
        [self.x, self.z, self.vx, self.vz, self.theta, self.omega, self.m]
    }

    /// The state from `[x, z, vx, vz, theta, omega, m]`.
    pub const fn from_array(a: [f64; 7]) -> Self {
        let [x, z, vx, vz, theta, omega, m] = a;
        Self {
            x,
            z,
            vx,
            vz,
            theta,
            omega,
            m,
        }
    }
}

/// Commands (or applied forces) of the rigid body, all in N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigidCmd {
    /// Main thrust magnitude along the body axis.
    pub thrust: f64,
    /// Left side thruster.
    pub left: f64,
    /// Right side thruster.
    pub right: f64,
}

/// A vehicle flying as a rigid cylinder over a planet in the x–z plane.
#[derive(Clone, Copy, Debug)]
pub struct RigidBody2 {
    /// The vehicle (thrust, Isp, masses, size, side thrusters).
    pub vehicle: Vehicle,
    /// The planet (gravity, atmosphere).
    pub planet: Planet,
    /// Whether drag and lift act (they also vanish without atmosphere).
    pub aero: bool,
    /// Whether the side thrusters' force moves the centre of mass (the
    /// thesis's eq. 3.15 leaves it out; see the module docs).
    pub side_force: bool,
}

impl RigidBody2 {
    /// The plant with aerodynamics and the side thrusters' lateral force on.
    pub const fn new(vehicle: Vehicle, planet: Planet) -> Self {
        Self {
            vehicle,
            planet,
            aero: true,
            side_force: true,
        }
    }

    /// The forces actually produced for a command: main thrust clipped to
    /// [`Vehicle::t_min`, `Vehicle::t_max`] (zero below [`OFF_FRACTION`] of
    /// `t_max`, when not finite, or once `m <= dry_mass`); each side thruster
    /// clipped to [0, `side_thrust_max`] (zero when not finite).
    pub fn applied(&self, s: &RigidState2, cmd: RigidCmd) -> RigidCmd {
        self.clip(s.m > self.vehicle.dry_mass, cmd)
    }

    /// [`applied`](Self::applied) with the main engine's availability given.
    fn clip(&self, lit: bool, cmd: RigidCmd) -> RigidCmd {
        let v = &self.vehicle;
        let t_max = v.t_max();
        let on = lit && cmd.thrust.is_finite() && cmd.thrust > 0.0 && cmd.thrust >= OFF_FRACTION * t_max;
        let thrust = if on { cmd.thrust.max(v.t_min()).min(t_max) } else { 0.0 };
        let side = |f: f64| {
            if f.is_finite() {
                f.max(0.0).min(v.side_thrust_max)
            } else {
                0.0
            }
        };
        RigidCmd {
            thrust,
            left: side(cmd.left),
            right: side(cmd.right),
        }
    }

    /// Time derivative `[ẋ, ż, v̇x, v̇z, θ̇, ω̇, ṁ]` for applied forces (N).
    pub fn derivative(&self, s: &RigidState2, u: RigidCmd) -> [f64; 7] {
        let (sin, cos) = (libm::sin(s.theta), libm::cos(s.theta));
        let f = if self.aero {
            aero::force(&self.planet, &self.vehicle, s.z, &[s.vx, 0.0, s.vz], &[cos, 0.0, sin])
        } else {
            [0.0; 3]
        };
        let side = if self.side_force { u.right - u.left } else { 0.0 };
        let length = self.vehicle.length;
        [
            s.vx,
            s.vz,
            (u.thrust * cos - side * sin + f[0]) / s.m,
            (u.thrust * sin + side * cos + f[2]) / s.m - self.planet.g,
            s.omega,
            6.0 * (u.right - u.left) / (s.m * length),
            -self.vehicle.mass_flow(u.thrust),
        ]
    }

    /// Integrates like [`PointMass2::propagate`](super::PointMass2::propagate)
    /// with [`RigidCmd`] commands; `observe` receives the applied forces.
    #[allow(clippy::too_many_arguments)]
    pub fn propagate<C: FnMut(f64, &RigidState2) -> RigidCmd, O: FnMut(f64, &RigidState2, RigidCmd)>(
        &self,
        t0: f64,
        s: RigidState2,
        duration: f64,
        max_step: f64,
        events: Events,
        cmd: C,
        observe: O,
    ) -> Propagation<RigidState2> {
        let watched = crossings(events, 1, 3, 6, self.vehicle.dry_mass);
        let (t, state, event) = integrate::propagate(self, t0, s, duration, max_step, &watched, cmd, observe);
        Propagation { t, state, event }
    }
}

impl Plant<7> for RigidBody2 {
    type State = RigidState2;
    type Cmd = RigidCmd;
    fn pack(s: &RigidState2) -> [f64; 7] {
        s.to_array()
    }
    fn unpack(y: &[f64; 7]) -> RigidState2 {
        RigidState2::from_array(*y)
    }
    fn lit(&self, s: &RigidState2) -> bool {
        s.m > self.vehicle.dry_mass
    }
    fn applied(&self, _: &RigidState2, cmd: RigidCmd, lit: bool) -> RigidCmd {
        self.clip(lit, cmd)
    }
    fn rate(&self, s: &RigidState2, applied: RigidCmd) -> [f64; 7] {
        self.derivative(s, applied)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{DUMMY, MOON};
    use super::*;

    #[test]
    fn side_thrust_gives_the_cylinder_angular_acceleration() {
        let p = RigidBody2::new(DUMMY, MOON);
        let s = RigidState2 {
            x: 0.0,
            z: 100.0,
            vx: 0.0,
            vz: 0.0,
            theta: 1.0,
            omega: 0.2,
            m: 12e3,
        };
        let u = p.applied(
            &s,
            RigidCmd {
                thrust: 0.0,
                left: 1000.0,
                right: 4000.0,
            },
        );
        let d = p.derivative(&s, u);
        assert!((d[5] - 6.0 * 3000.0 / (12e3 * 25.0)).abs() < 1e-15);
        assert_eq!(d[4], 0.2);
        // The net side force, 3000 N along (−sin θ, cos θ).
        assert!((d[2] + 3000.0 * libm::sin(1.0) / 12e3).abs() < 1e-15);
        assert!((d[3] - 3000.0 * libm::cos(1.0) / 12e3 + 1.62).abs() < 1e-15);
    }
}
