//! Attitude control of the 2-D rigid body ([`RigidBody2`](crate::plant::RigidBody2)):
//! the side thrusters at the top turn the body axis to a commanded angle.
//!
//! # Plant
//!
//! The side thrusters' net force `u = TR − TL` acts at `L/2` from the centre
//! of mass, the inertia is that of a uniform cylinder, `I = m L² / 12`
//! (thesis eqs. 3.16–3.18), and neither the main engine (along the axis,
//! through the centre of mass) nor the air (centre of pressure at the
//! centre of mass) makes a torque, so the attitude is a pure double
//! integrator
//!
//! ```text
//! θ̈ = (L/2) u / I = b u,   b = 6 / (m L),   |u| <= F = side_thrust_max,
//! ```
//!
//! with the angular-acceleration authority `α_max = b F = 6 F / (m L)`
//! (the two thrusters never fire together: `TR = max(u, 0)`,
//! `TL = max(−u, 0)`). For the Falcon 9 first stage (L = 41.2 m) and the
//! default `F` = 1 % of one engine (8.45 kN), `α_max` is 0.0031 rad/s² at the
//! wet mass and 0.048 rad/s² at the dry mass.
//!
//! # Law: PD with a braking-limited rate command
//!
//! A cascade of an angle loop and a rate loop, `e = wrap(θ_ref − θ)`:
//!
//! ```text
//! ω_c = k e                                  |e| <= e_l = a / k²
//! ω_c = sign(e) sqrt(2 a (|e| − e_l / 2))    beyond (continuous at e_l)
//! ω_c = clamp(ω_c, ±rate_max)
//! α_c = k_ω (ω_c − ω),   u = clamp(α_c / b, ±F)
//! ```
//!
//! with the braking budget `a = η α_max` (a fraction `η` of the authority
//! planned for braking, the rest kept for the rate loop to correct lag).
//! Inside the linear zone this is a PD law on the angle error with rate
//! damping, `α_c = k_ω k e − k_ω ω`, so the closed loop is
//! `s² + k_ω s + k_ω k`, i.e. `ω_n² = k_ω k`, `2 ζ ω_n = k_ω`:
//!
//! ```text
//! k = ω_n / (2 ζ),   k_ω = 2 ζ ω_n,   in force units
//! K_p = ω_n² m L / 6 [N/rad],   K_d = 2 ζ ω_n m L / 6 [N s/rad].
//! ```
//!
//! Beyond it the rate command is the speed from which braking at `a`
//! stops the body exactly at the target (`ω² = 2 a |e|`), so a large step
//! saturates at full authority, coasts down the braking curve and enters
//! the linear zone with the rate it would have had there: it does not
//! overshoot the way a saturated linear PD (which brakes too late) does.
//! Along the curve the demanded deceleration is `a` on the square-root
//! branch and `k² |e| <= a` on the linear one, within the authority.
//!
//! # Gains and their margins over the mass range
//!
//! The bandwidth is set from the authority at the current mass (the mass
//! the guidance already estimates): `k = sqrt(a / e_min)` so that the
//! linear zone is `e_min` wide, capped at `ω_n <= ω_max_ts / T_s` for the
//! controller's sample period `T_s` (then the linear zone widens to
//! `a / k²`). Scheduling with `m` through `b` and `α_max` makes the
//! closed-loop poles the same fraction of the authority at every mass:
//! from wet to dry mass (a factor 15 for Falcon 9) `ω_n` grows only with
//! `sqrt(α_max)`. The margins of the linear loop, open loop
//! `L(s) = k_ω (s + k) / s²`: with `ζ = 1`, crossover at `ω_c = 2.06 ω_n`,
//! phase margin 76°, infinite gain margin in continuous time. An error `r`
//! in the mass (true over assumed) scales the loop gain by `1 / r`: the
//! poles become `ω_n / sqrt(r)` with `ζ / sqrt(r)`, stable for every
//! `r > 0` (a 2× mass error leaves ζ = 0.71). Sampling at `T_s` with a
//! zero-order hold adds a lag of about `T_s / 2`: with `ω_n T_s <= 0.1` that
//! is at most 0.1 rad (6°) at crossover, and the discrete poles stay within
//! a few per cent of the continuous ones.
//!
//! Predicted step response (linear zone, from rest, `ζ = 1`): critically
//! damped, `e(t) = e₀ (1 + ω_n t) exp(−ω_n t)`, no overshoot.

use crate::plant::{RigidCmd, Vehicle};
use core::f64::consts::PI;

/// Design parameters of the attitude controller (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeGains {
    /// Damping ratio ζ of the linear zone.
    pub zeta: f64,
    /// Narrowest linear zone `e_min`, rad: it sets the bandwidth from the
    /// authority, `k = sqrt(a / e_min)`.
    pub linear_zone: f64,
    /// Fraction η of the angular-acceleration authority planned for
    /// braking, in (0, 1).
    pub brake_fraction: f64,
    /// Largest `ω_n T_s` (bandwidth times sample period).
    pub max_bandwidth_period: f64,
    /// Largest commanded rate, rad/s.
    pub rate_max: f64,
}

impl AttitudeGains {
    /// Critically damped, a 3° linear zone, half the authority for braking,
    /// `ω_n T_s <= 0.1`, at most 10°/s.
    pub const DEFAULT: AttitudeGains = AttitudeGains {
        zeta: 1.0,
        linear_zone: 0.052_359_877_6,
        brake_fraction: 0.5,
        max_bandwidth_period: 0.1,
        rate_max: 0.174_532_925_2,
    };
}

/// The controller's numbers at one mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design {
    /// Angular-acceleration authority `α_max = 6 F / (m L)`, rad/s².
    pub alpha_max: f64,
    /// Braking budget `a = η α_max`, rad/s².
    pub brake: f64,
    /// Angle-loop gain `k`, 1/s.
    pub k: f64,
    /// Rate-loop gain `k_ω`, 1/s.
    pub k_omega: f64,
    /// Natural frequency of the linear zone, rad/s.
    pub omega_n: f64,
    /// Damping ratio of the linear zone.
    pub zeta: f64,
    /// Half-width of the linear zone `a / k²`, rad.
    pub linear_zone: f64,
    /// Proportional gain in force units, N/rad.
    pub kp: f64,
    /// Derivative gain in force units, N s/rad.
    pub kd: f64,
}

/// The attitude controller of one vehicle, sampled every `period` s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attitude {
    /// Design parameters.
    pub gains: AttitudeGains,
    /// Body length `L`, m.
    pub length: f64,
    /// Largest force of each side thruster `F`, N.
    pub side_max: f64,
    /// Sample period `T_s`, s.
    pub period: f64,
}

/// `x` wrapped to (−π, π].
pub fn wrap(x: f64) -> f64 {
    let y = libm::fmod(x + PI, 2.0 * PI);
    let y = if y < 0.0 { y + 2.0 * PI } else { y };
    if y == 0.0 { PI } else { y - PI }
}

/// Overshoot of a linear second-order step response with damping `zeta`,
/// as a fraction of the step (0 for `zeta >= 1`).
pub fn predicted_overshoot(zeta: f64) -> f64 {
    if zeta >= 1.0 {
        0.0
    } else {
        libm::exp(-PI * zeta / libm::sqrt(1.0 - zeta * zeta))
    }
}

impl Attitude {
    /// The controller of `vehicle` (its length and side-thrust limit).
    pub fn new(vehicle: &Vehicle, gains: AttitudeGains, period: f64) -> Self {
        Self {
            gains,
            length: vehicle.length,
            side_max: vehicle.side_thrust_max,
            period,
        }
    }

    /// The gains at mass `m` (see the module docs).
    pub fn design(&self, m: f64) -> Design {
        let g = &self.gains;
        let b = 6.0 / (m * self.length);
        let alpha_max = b * self.side_max;
        let brake = g.brake_fraction * alpha_max;
        let zeta = g.zeta;
        let mut k = libm::sqrt(brake / g.linear_zone);
        if self.period > 0.0 {
            k = k.min(g.max_bandwidth_period / self.period / (2.0 * zeta));
        }
        let omega_n = 2.0 * zeta * k;
        let k_omega = 2.0 * zeta * omega_n;
        Design {
            alpha_max,
            brake,
            k,
            k_omega,
            omega_n,
            zeta,
            linear_zone: if k > 0.0 { brake / (k * k) } else { f64::INFINITY },
            kp: omega_n * omega_n / b,
            kd: k_omega / b,
        }
    }

    /// The commanded rate `ω_c` for the angle error `e` (rad).
    pub fn rate_command(d: &Design, e: f64, rate_max: f64) -> f64 {
        let w = if libm::fabs(e) <= d.linear_zone {
            d.k * e
        } else {
            libm::copysign(libm::sqrt(2.0 * d.brake * (libm::fabs(e) - 0.5 * d.linear_zone)), e)
        };
        w.clamp(-rate_max, rate_max)
    }

    /// Net side force `u = TR − TL` (N) to turn the body at `theta`,
    /// `omega` to `theta_ref`, at mass `m`; clipped to `±F`.
    pub fn net_force(&self, m: f64, theta: f64, omega: f64, theta_ref: f64) -> f64 {
        let d = self.design(m);
        let e = wrap(theta_ref - theta);
        let w_c = Self::rate_command(&d, e, self.gains.rate_max);
        let alpha = d.k_omega * (w_c - omega);
        let u = alpha * m * self.length / 6.0;
        if u.is_finite() {
            u.clamp(-self.side_max, self.side_max)
        } else {
            0.0
        }
    }

    /// The side-thruster command (main thrust 0): one thruster fires.
    pub fn command(&self, m: f64, theta: f64, omega: f64, theta_ref: f64) -> RigidCmd {
        let u = self.net_force(m, theta, omega, theta_ref);
        RigidCmd {
            thrust: 0.0,
            left: (-u).max(0.0),
            right: u.max(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::FALCON9;
    use core::f64::consts::FRAC_PI_2;

    #[test]
    fn wrap_is_in_minus_pi_to_pi() {
        for x in [-7.0, -PI, -1.0, 0.0, 1.0, PI, 4.0, 10.0] {
            let w = wrap(x);
            assert!(w > -PI - 1e-12 && w <= PI + 1e-12, "{x} -> {w}");
            assert!(libm::fabs(libm::sin(w) - libm::sin(x)) < 1e-12);
            assert!(libm::fabs(libm::cos(w) - libm::cos(x)) < 1e-12);
        }
    }

    #[test]
    fn the_linear_zone_is_the_designed_pd_law() {
        let a = Attitude::new(&FALCON9, AttitudeGains::DEFAULT, 0.02);
        for m in [FALCON9.wet_mass, FALCON9.dry_mass] {
            let d = a.design(m);
            assert!((d.omega_n * d.omega_n - d.k * d.k_omega).abs() < 1e-12 * d.omega_n * d.omega_n);
            assert!((d.k_omega - 2.0 * d.zeta * d.omega_n).abs() < 1e-12);
            assert!(d.omega_n * a.period <= a.gains.max_bandwidth_period + 1e-12);
            // Small error and rate: u = Kp e − Kd ω.
            let (e, w) = (0.1 * d.linear_zone, 1e-4);
            let u = a.net_force(m, 1.0, w, 1.0 + e);
            let pd = d.kp * e - d.kd * w;
            assert!((u - pd.clamp(-a.side_max, a.side_max)).abs() < 1e-6 * a.side_max);
            // The braking curve is continuous at the zone's edge.
            let inside = Attitude::rate_command(&d, d.linear_zone, 1e9);
            let outside = Attitude::rate_command(&d, d.linear_zone * (1.0 + 1e-12), 1e9);
            assert!((inside - outside).abs() < 1e-9);
        }
    }

    #[test]
    fn one_thruster_fires_toward_the_target() {
        let a = Attitude::new(&FALCON9, AttitudeGains::DEFAULT, 0.02);
        let up = a.command(3e5, 1.0, 0.0, 1.5);
        assert!(up.right > 0.0 && up.left == 0.0);
        let down = a.command(3e5, 1.5, 0.0, 1.0);
        assert!(down.left > 0.0 && down.right == 0.0);
        let turn = a.command(3e5, 1.0, 0.0, 1.0 + 2.0 * PI);
        assert!(
            turn.right < 1e-6 && turn.left < 1e-6,
            "a full turn is no error: {turn:?}"
        );
    }
    #[test]
    fn a_large_step_settles_on_the_target_without_overshoot() {
        // The rigid body in free fall (no main thrust, no air), 0.3 rad
        // off (beyond the linear zone): the braking curve brings it to the
        // target and the linear zone holds it there.
        use crate::plant::{EARTH, Events, RigidBody2, RigidState2};
        let mut vehicle = FALCON9;
        vehicle.side_thrust_max = 84.5e3;
        let mut plant = RigidBody2::new(vehicle, EARTH);
        plant.aero = false;
        let a = Attitude::new(&vehicle, AttitudeGains::DEFAULT, 0.02);
        let target = FRAC_PI_2 + 0.3;
        let mut s = RigidState2 {
            x: 0.0,
            z: 1e6,
            vx: 0.0,
            vz: 0.0,
            theta: FRAC_PI_2,
            omega: 0.0,
            m: 3e5,
        };
        let events = Events {
            touchdown: false,
            apogee: false,
            burnout: false,
        };
        let (mut t, mut peak, mut both) = (0.0, s.theta, false);
        for _ in 0..3000 {
            let cmd = a.command(s.m, s.theta, s.omega, target);
            both |= cmd.left > 0.0 && cmd.right > 0.0;
            let p = plant.propagate(t, s, 0.02, 0.02, events, |_, _| cmd, |_, _, _| {});
            (t, s) = (p.t, p.state);
            peak = peak.max(s.theta);
        }
        assert!(!both, "the thrusters never fire together");
        assert!(libm::fabs(s.theta - target) < 1e-4, "error {}", s.theta - target);
        assert!(libm::fabs(s.omega) < 1e-4, "rate {}", s.omega);
        assert!(peak - target < 0.05 * 0.3, "overshoot {} rad", peak - target);
    }
}
