//! `cargo xtask sim min-principle-1d` and `cargo xtask sim min-principle-2d`:
//! the thesis's Minimum Principle baselines (§3.3.1, results §5.1), which,
//! being unconstrained, send the rocket underground.
//!
//! # The problem (thesis §3.3.1)
//!
//! A point mass lands at the origin at rest at a known final time `tf`,
//! minimising the "energy" `J = ∫₀^tf T² dt` (eq. 3.40). Nothing else is
//! constrained: no `z ≥ 0`, no thrust bounds, no upward thrust. The
//! optimiser's model holds the mass constant at its current value `m`
//! (the thesis drops the `λm` term of eq. 3.41); the plant burns propellant,
//! `ṁ = −|T| / (Isp g0)`.
//!
//! # 1-D, analytic (§3.3.1.1), derived here from the Hamiltonian
//!
//! Model `ż = V`, `V̇ = T/m − g`; boundary conditions `z(0) = z0`,
//! `V(0) = V0`, `z(tf) = V(tf) = 0`.
//!
//! - Hamiltonian (eq. 3.42): `H = T² + λz V + λV (T/m − g)`.
//! - Optimality: `∂H/∂T = 2T + λV/m = 0`, so `T = −λV / (2m)` (eq. 3.43);
//!   `∂²H/∂T² = 2 > 0`, a minimum.
//! - Costates: `λ̇z = −∂H/∂z = 0` and `λ̇V = −∂H/∂V = −λz`, so `λz(t) = λz0`
//!   and `λV(t) = λV0 − λz0 t` (eq. 3.45), hence
//!   `T(t) = (λz0 t − λV0) / (2m)` (eq. 3.46).
//! - States: the acceleration is linear, `T/m − g = A t − B` with
//!   `A = λz0 / (2m²)`, `B = λV0 / (2m²) + g`, so
//!   `V(t) = V0 + A t²/2 − B t` and `z(t) = z0 + V0 t + A t³/6 − B t²/2`
//!   (eq. 3.47).
//! - Final conditions (eq. 3.48): `V(tf) = 0` gives `B = V0/tf + A tf/2`;
//!   then `z(tf) = 0` gives `z0 + V0 tf/2 − A tf³/12 = 0`, so
//!   `A = (6/tf²)(V0 + 2 z0/tf)` and `B = 4 V0/tf + 6 z0/tf²`, i.e. (eq. 3.49)
//!
//!   `λz0 = (12 m² / tf²)(V0 + 2 z0 / tf)`,
//!   `λV0 = 2 m² (−g + 4 V0 / tf + 6 z0 / tf²)`.
//!
//!   The thesis's extracted text lost the exponent of the second `m`;
//!   `λV0 = 2 m (…)` would make `T = −λV/(2m)` an acceleration, not a force
//!   (the costates have units kg² m s⁻³ and kg² m s⁻²), and the unit test
//!   `printed_2m_instead_of_2m2_misses_the_ground` shows it does not land.
//!
//! From rest the optimum is the "smoothstep" `z = z0 (1 − 3 s² + 2 s³)`,
//! `s = t/tf`: in its own model the open-loop optimum never goes below
//! ground. It starts by thrusting *downward*, `T(0) = m (g − 6 z0/tf²)`
//! (−3.13 MN for the thesis's case), because 30 s is too short to fall
//! 10 km freely.
//!
//! # Receding horizon: why the thesis's MPC goes underground
//!
//! The thesis's MPC (§4.1.1, §5.1.2: "the MPC utilised in the simulation,
//! which manages a receding horizon") re-solves every 0.1 s with the same
//! 30 s horizon and applies the start of the plan. With the current mass in
//! the model, the plan's initial acceleration is
//! `T(0)/m − g = −(4/tf) V − (6/tf²) z`: in the limit of continuous
//! re-planning, a linear feedback `z̈ + (4/tf) ż + (6/tf²) z = 0` whose
//! damping ratio `2/√6 ≈ 0.816` is below 1. From rest
//! `z(t) = z0 e^{−2t/tf} (cos(√2 t/tf) + √2 sin(√2 t/tf))`: it crosses the
//! ground at `t = (π − atan(1/√2)) tf/√2` (53.6 s), bottoms out at
//! `−z0 e^{−π√2} ≈ −0.0118 z0` (−117.6 m) at `t = π tf/√2` (66.6 s) while
//! climbing back (`V > 0` below ground, as the thesis noticed), and
//! re-emerges at `t = (2π − atan(1/√2)) tf/√2` (120.2 s). Nothing in the
//! Hamiltonian forbids `z < 0`. [`receding_prediction`] evaluates this
//! closed form; the simulation is compared with it.
//!
//! # 2-D, numeric (§3.3.1.2)
//!
//! Model eq. 3.13 with constant mass: `ẍ = T cos α / m`,
//! `z̈ = T sin α / m − g`. `H = T² + λx Vx + λz Vz + λVx T cos α / m
//! + λVz (T sin α / m − g)`. `∂H/∂α = 0` gives `tan α = λVz / λVx`
//! (eq. 3.59) and `∂H/∂T = 0` gives `T = −(λVx cos α + λVz sin α) / (2m)`
//! (eq. 3.55, here in the sign convention of the 1-D problem: the thesis's
//! eq. 3.52 writes the dynamics terms as `λ(ẋ − Vx)`, which flips the sign
//! of its 2-D costates). Costates: `λx, λz` constant, `λ̇Vx = −λx`,
//! `λ̇Vz = −λz` (eq. 3.60–3.61). Either branch of the arctangent gives the
//! same force `T (cos α, sin α) = −(λVx, λVz) / (2m)`.
//!
//! The thesis found the initial costates with `fmincon`; here a shooting
//! method does: Levenberg–Marquardt on the four initial costates, the
//! residual being the final `(x, z, Vx, Vz)` of an RK4 integration of states
//! and costates (step: the thesis's MPC Δt, 0.1 s) under the control law
//! above, the Jacobian by central differences. The initial guess is the
//! thesis's: the 1-D formulas on the z axis, used for both axes. Because
//! the force is linear in the costates, the map from initial costates to
//! final state is affine and Gauss–Newton lands in one step; the exact
//! answer is the 1-D solution on each axis (gravity on z only), which the
//! tests use as an independent check.
//!
//! # Flights
//!
//! Each case flies three ways in [`PointMass2`] (RK4, no aerodynamics, as
//! the thesis's §5.1: "Earth conditions without aerodynamic forces";
//! thrust unbounded; mass flow with the standard `g0` 9.80665 where the
//! thesis wrote 9.81; no event stops it, so it flies through the ground):
//!
//! - `receding` — the thesis's MPC: re-plan every sim Δt (0.1 s) with the
//!   fixed 30 s horizon, at most 2000 iterations, stopping when within
//!   0.25 m and 0.25 m/s of the pad at rest (the thesis's §5.1.2 margins);
//! - `open-loop` — the t = 0 plan flown for 30 s without re-planning;
//! - `time-to-go` — not in the thesis: the same law re-planned every 0.1 s
//!   with the decreasing time to go `30 s − t` (the last plan, at 0.1 s to
//!   go, flown to the end).
//!
//! Between re-plans the plant follows the latest plan's thrust profile
//! `T(t − t_plan)` (linear in time) with RK4 steps of [`PLANT_STEP`].

mod plot;
mod report;

use std::path::Path;

use firmware::plant::integrate::rk4_step;
use firmware::plant::{EARTH, Events, FALCON9, Planet, PointMass2, State2, Vehicle};

use crate::Failure;

/// Thrust of the "unbounded" engine, N: large enough that the plant's clip
/// to the vehicle's maximum never acts (the problem has no thrust bound),
/// small enough that the plant's off threshold (1e-9 of it, 10 N) is
/// negligible.
const UNBOUNDED_THRUST: f64 = 1e10;

/// RK4 step of the plant, s (4 steps per 0.1 s re-planning period).
pub const PLANT_STEP: f64 = 0.025;

/// Shooting: target residual (m and m/s, largest component).
const SHOOT_TOL: f64 = 1e-9;

/// Shooting: most Levenberg–Marquardt iterations.
const SHOOT_MAX_ITERATIONS: u32 = 50;

/// Which of the thesis's two problems.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dims {
    /// Vertical only, analytic costates (§3.3.1.1).
    One,
    /// Vertical and horizontal, numeric costates (§3.3.1.2).
    Two,
}

/// The thesis's configuration (tables 5.3–5.5) and the landing margins of
/// §5.1.2.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// 1-D or 2-D.
    pub dims: Dims,
    /// Gravity, m/s².
    pub g: f64,
    /// Specific impulse, s.
    pub isp: f64,
    /// MPC horizon (the known final time of each plan), s.
    pub horizon: f64,
    /// MPC Δt: the optimiser's integration step, s.
    pub mpc_dt: f64,
    /// Sim Δt: the re-planning period, s.
    pub sim_dt: f64,
    /// Most MPC iterations ("N Iterations").
    pub iterations: usize,
    /// Initial position (x, z), m.
    pub r0: [f64; 2],
    /// Initial velocity, m/s.
    pub v0: [f64; 2],
    /// Initial mass, kg.
    pub m0: f64,
    /// Landed when within this distance (m) and speed (m/s) of the pad.
    pub margin: f64,
}

impl Setup {
    /// The thesis's case.
    pub fn thesis(dims: Dims) -> Self {
        Self {
            dims,
            g: 9.81,
            isp: 311.0,
            horizon: 30.0,
            mpc_dt: 0.1,
            sim_dt: 0.1,
            iterations: 2000,
            r0: [if dims == Dims::Two { 3000.0 } else { 0.0 }, 10000.0],
            v0: [0.0, 0.0],
            m0: 55000.0,
            margin: 0.25,
        }
    }

    /// The case's name on the command line.
    pub fn id(&self) -> &'static str {
        match self.dims {
            Dims::One => "min-principle-1d",
            Dims::Two => "min-principle-2d",
        }
    }

    /// The vehicle: 55 t, Isp 311 s, thrust unbounded, no dry-mass limit
    /// (size irrelevant: no aerodynamics).
    pub fn vehicle(&self) -> Vehicle {
        Vehicle {
            name: "Minimum Principle test rocket (thrust unbounded)",
            engines: 1,
            thrust_per_engine: UNBOUNDED_THRUST,
            isp: self.isp,
            wet_mass: self.m0,
            dry_mass: 0.0,
            min_throttle: 0.0,
            ..FALCON9
        }
    }

    /// The planet: Earth's gravity as the thesis gives it.
    pub fn planet(&self) -> Planet {
        Planet { g: self.g, ..EARTH }
    }

    /// The plant: point mass without aerodynamics.
    pub fn plant(&self) -> PointMass2 {
        PointMass2 {
            aero: false,
            ..PointMass2::new(self.vehicle(), self.planet())
        }
    }

    /// The initial state.
    pub fn initial(&self) -> State2 {
        State2 {
            x: self.r0[0],
            z: self.r0[1],
            vx: self.v0[0],
            vz: self.v0[1],
            m: self.m0,
        }
    }
}

/// Initial costates `[λp, λV]` of one axis with acceleration `u/m − g`
/// (eq. 3.49; `g = 0` for a horizontal axis) landing at rest at the origin
/// after `tf` from position `p0` and velocity `v0`, mass held at `m`.
pub fn costates_axis(p0: f64, v0: f64, m: f64, g: f64, tf: f64) -> [f64; 2] {
    let m2 = m * m;
    [
        12.0 * m2 / (tf * tf) * (v0 + 2.0 * p0 / tf),
        2.0 * m2 * (-g + 4.0 * v0 / tf + 6.0 * p0 / (tf * tf)),
    ]
}

/// The 1-D analytic initial costates `[λz0, λVz0]` (eq. 3.49).
pub fn costates_1d(z0: f64, vz0: f64, m: f64, g: f64, tf: f64) -> [f64; 2] {
    costates_axis(z0, vz0, m, g, tf)
}

/// The 1-D thrust `T(t) = (λz0 t − λVz0) / (2m)` (eq. 3.46), N.
pub fn thrust_1d(lambda: [f64; 2], m: f64, t: f64) -> f64 {
    (lambda[0] * t - lambda[1]) / (2.0 * m)
}

/// The thesis's 2-D control law (eq. 3.55, 3.59, in this module's sign
/// convention): thrust angle `α = atan(λVz / λVx)` (principal branch) and
/// signed magnitude `T = −(λVx cos α + λVz sin α) / (2m)`.
pub fn control_2d(lvx: f64, lvz: f64, m: f64) -> (f64, f64) {
    if lvx == 0.0 && lvz == 0.0 {
        return (0.0, 0.0);
    }
    let alpha = (lvz / lvx).atan();
    let t = -(lvx * alpha.cos() + lvz * alpha.sin()) / (2.0 * m);
    (t, alpha)
}

/// One plan: the initial costates `[λx, λz, λVx, λVz]` at the solve time,
/// for the mass held at `m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Initial costates `[λx, λz, λVx, λVz]`.
    pub lambda: [f64; 4],
    /// Mass of the model, kg.
    pub m: f64,
    /// Horizon, s.
    pub horizon: f64,
}

impl Plan {
    /// The thrust force `[Tx, Tz]` (N) `tau` seconds after the solve:
    /// `−λV(τ) / (2m)` with `λV(τ) = λV0 − λr τ`.
    pub fn force(&self, tau: f64) -> [f64; 2] {
        let [lx, lz, lvx, lvz] = self.lambda;
        let k = -0.5 / self.m;
        [k * (lvx - lx * tau), k * (lvz - lz * tau)]
    }
}

/// The final `[x, z, Vx, Vz]` of the optimiser's model (constant mass `m`)
/// from `(r0, v0)` under initial costates `lambda`, integrated by RK4 for
/// `tf` in steps no longer than `dt`, the thrust from [`control_2d`] at
/// every stage.
pub fn terminal(r0: [f64; 2], v0: [f64; 2], m: f64, g: f64, tf: f64, dt: f64, lambda: [f64; 4]) -> [f64; 4] {
    let n = ((tf / dt - 1e-9).ceil().max(1.0)) as usize;
    let h = tf / n as f64;
    let mut f = |_t: f64, y: &[f64; 8]| {
        let [_, _, vx, vz, lx, lz, lvx, lvz] = *y;
        let (thrust, alpha) = control_2d(lvx, lvz, m);
        [
            vx,
            vz,
            thrust * alpha.cos() / m,
            thrust * alpha.sin() / m - g,
            0.0,
            0.0,
            -lx,
            -lz,
        ]
    };
    let mut y = [r0[0], r0[1], v0[0], v0[1], lambda[0], lambda[1], lambda[2], lambda[3]];
    for k in 0..n {
        y = rk4_step(&mut f, k as f64 * h, &y, h);
    }
    [y[0], y[1], y[2], y[3]]
}

fn norm_inf(r: &[f64; 4]) -> f64 {
    r.iter().fold(0.0, |a, v| a.max(v.abs()))
}

fn norm2(r: &[f64; 4]) -> f64 {
    r.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// `a x = b` by Gaussian elimination with partial pivoting; `None` when
/// singular.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for col in 0..4 {
        let pivot = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        // Also rejects a NaN pivot.
        if a[pivot][col].abs().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let top = a[col];
        for row in col + 1..4 {
            let f = a[row][col] / top[col];
            for (v, t) in a[row].iter_mut().zip(&top).skip(col) {
                *v -= f * t;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let s: f64 = (row + 1..4).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The outcome of a shooting solve.
#[derive(Clone, Copy, Debug)]
pub struct Shooting {
    /// Initial costates found.
    pub lambda: [f64; 4],
    /// Largest component of the final-state error (m, m/s).
    pub residual: f64,
    /// The same for the initial guess.
    pub guess_residual: f64,
    /// Levenberg–Marquardt iterations (Jacobians computed).
    pub iterations: u32,
}

/// The thesis's initial guess for the 2-D costates (§3.3.1.2, §5.1.2): the
/// 1-D formulas on the z axis, `[λz0, λz0, λVz0, λVz0]`.
pub fn thesis_guess(z: f64, vz: f64, m: f64, g: f64, tf: f64) -> [f64; 4] {
    let [lz, lv] = costates_1d(z, vz, m, g, tf);
    [lz, lz, lv, lv]
}

/// Solves the 2-D two-point boundary value problem from `(r0, v0)` with mass
/// `m` and horizon `tf` by shooting on the four initial costates
/// (Levenberg–Marquardt, central-difference Jacobian), from `guess`.
///
/// The unknowns are scaled by `2m²` (they become the plan's acceleration
/// coefficients, m/s³ and m/s²), which makes the Jacobian independent of
/// the mass.
pub fn shoot(r0: [f64; 2], v0: [f64; 2], m: f64, g: f64, tf: f64, dt: f64, guess: [f64; 4]) -> Shooting {
    let scale = 2.0 * m * m;
    let f = |p: &[f64; 4]| terminal(r0, v0, m, g, tf, dt, p.map(|q| q * scale));
    let mut p = guess.map(|l| l / scale);
    let mut r = f(&p);
    let guess_residual = norm_inf(&r);
    // Nearly Gauss–Newton at first (the problem is affine); raised on failure.
    let mut mu = 1e-10;
    let mut iterations = 0;
    while norm_inf(&r) > SHOOT_TOL && iterations < SHOOT_MAX_ITERATIONS {
        iterations += 1;
        // jac[i][j] = ∂r_i / ∂p_j.
        let mut jac = [[0.0; 4]; 4];
        for j in 0..4 {
            let h = 1e-5 * p[j].abs().max(1e-3);
            let (mut plus, mut minus) = (p, p);
            plus[j] += h;
            minus[j] -= h;
            let (rp, rm) = (f(&plus), f(&minus));
            for i in 0..4 {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let mut jtj = [[0.0; 4]; 4];
        let mut jtr = [0.0; 4];
        for a in 0..4 {
            for b in 0..4 {
                jtj[a][b] = (0..4).map(|i| jac[i][a] * jac[i][b]).sum();
            }
            jtr[a] = -(0..4).map(|i| jac[i][a] * r[i]).sum::<f64>();
        }
        let mut accepted = false;
        for _ in 0..30 {
            let mut damped = jtj;
            for (k, row) in damped.iter_mut().enumerate() {
                row[k] += mu * jtj[k][k];
            }
            let Some(d) = solve4(damped, jtr) else {
                mu *= 10.0;
                continue;
            };
            let trial = [p[0] + d[0], p[1] + d[1], p[2] + d[2], p[3] + d[3]];
            let rt = f(&trial);
            if norm2(&rt) < norm2(&r) {
                p = trial;
                r = rt;
                mu = (mu * 0.1).max(1e-12);
                accepted = true;
                break;
            }
            mu *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    Shooting {
        lambda: p.map(|q| q * scale),
        residual: norm_inf(&r),
        guess_residual,
        iterations,
    }
}

/// The receding-horizon closed loop in the limit of continuous re-planning
/// (see the module docs) on one axis: position and velocity at `t` from
/// `(p0, v0)` for horizon `tf`.
pub fn receding_prediction(p0: f64, v0: f64, tf: f64, t: f64) -> (f64, f64) {
    let (sigma, omega) = (2.0 / tf, 2f64.sqrt() / tf);
    let (a, b) = (p0, (v0 + sigma * p0) / omega);
    let (c, s, e) = ((omega * t).cos(), (omega * t).sin(), (-sigma * t).exp());
    (
        e * (a * c + b * s),
        e * ((b * omega - sigma * a) * c - (a * omega + sigma * b) * s),
    )
}

/// The lowest point `(t, z)` of [`receding_prediction`] over `[0, t_end]`
/// (grid of 1 ms).
pub fn receding_prediction_min(p0: f64, v0: f64, tf: f64, t_end: f64) -> (f64, f64) {
    let n = (t_end / 1e-3).ceil() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            (t, receding_prediction(p0, v0, tf, t).0)
        })
        .fold((0.0, f64::INFINITY), |best, c| if c.1 < best.1 { c } else { best })
}

/// How a case is flown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// The thesis's MPC: fixed horizon, re-planned every sim Δt.
    Receding,
    /// The t = 0 plan flown for the horizon.
    OpenLoop,
    /// Re-planned every sim Δt to the fixed final time (not in the thesis).
    TimeToGo,
}

impl Policy {
    /// All, the thesis's first.
    pub const ALL: [Policy; 3] = [Policy::Receding, Policy::OpenLoop, Policy::TimeToGo];

    /// Name in files.
    pub fn name(self) -> &'static str {
        match self {
            Policy::Receding => "receding",
            Policy::OpenLoop => "open-loop",
            Policy::TimeToGo => "time-to-go",
        }
    }

    /// Description for people.
    pub fn describe(self) -> &'static str {
        match self {
            Policy::Receding => "thesis's MPC: fixed 30 s horizon, re-planned every 0.1 s",
            Policy::OpenLoop => "the t = 0 plan, flown open loop for 30 s",
            Policy::TimeToGo => "re-planned every 0.1 s to t = 30 s (decreasing horizon; not in the thesis)",
        }
    }
}

/// One plant step.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// State.
    pub s: State2,
    /// Applied thrust force `[Tx, Tz]`, N.
    pub f: [f64; 2],
}

/// One solve of the optimiser.
#[derive(Clone, Copy, Debug)]
pub struct Solve {
    /// Time, s.
    pub t: f64,
    /// The plan.
    pub plan: Plan,
    /// Final-state error of the plan in the optimiser's model (m, m/s).
    pub residual: f64,
    /// Final-state error of the initial guess (2-D).
    pub guess_residual: f64,
    /// Shooting iterations (0 for the analytic 1-D solution).
    pub iterations: u32,
}

/// Solves the optimiser's problem from state `s` with horizon `tf`.
pub fn solve(setup: &Setup, t: f64, s: &State2, tf: f64) -> Solve {
    let (r0, v0) = ([s.x, s.z], [s.vx, s.vz]);
    match setup.dims {
        Dims::One => {
            let [lz, lv] = costates_1d(s.z, s.vz, s.m, setup.g, tf);
            let lambda = [0.0, lz, 0.0, lv];
            let residual = norm_inf(&terminal(r0, v0, s.m, setup.g, tf, setup.mpc_dt, lambda));
            Solve {
                t,
                plan: Plan {
                    lambda,
                    m: s.m,
                    horizon: tf,
                },
                residual,
                guess_residual: residual,
                iterations: 0,
            }
        }
        Dims::Two => {
            let guess = thesis_guess(s.z, s.vz, s.m, setup.g, tf);
            let shot = shoot(r0, v0, s.m, setup.g, tf, setup.mpc_dt, guess);
            Solve {
                t,
                plan: Plan {
                    lambda: shot.lambda,
                    m: s.m,
                    horizon: tf,
                },
                residual: shot.residual,
                guess_residual: shot.guess_residual,
                iterations: shot.iterations,
            }
        }
    }
}

/// One flight.
#[derive(Clone, Debug)]
pub struct Flight {
    /// How it was flown.
    pub policy: Policy,
    /// Plant steps, from the start.
    pub samples: Vec<Sample>,
    /// Solves.
    pub solves: Vec<Solve>,
    /// When it first met the landing margins, s.
    pub landed: Option<f64>,
}

impl Flight {
    /// The last sample.
    pub fn last(&self) -> Sample {
        self.samples.last().copied().unwrap_or(Sample {
            t: 0.0,
            s: State2::from_array([0.0; 5]),
            f: [0.0; 2],
        })
    }
}

/// Flies `setup` with `policy`.
pub fn fly(setup: &Setup, policy: Policy) -> Flight {
    let plant = setup.plant();
    let mut s = setup.initial();
    let mut samples = Vec::new();
    let mut solves: Vec<Solve> = Vec::new();
    let mut landed = None;
    let steps = match policy {
        Policy::Receding => setup.iterations,
        Policy::OpenLoop | Policy::TimeToGo => (setup.horizon / setup.sim_dt).round() as usize,
    };
    let within = |s: &State2| s.x.hypot(s.z) <= setup.margin && s.vx.hypot(s.vz) <= setup.margin;
    for k in 0..steps {
        let t = k as f64 * setup.sim_dt;
        let replan = match policy {
            Policy::Receding | Policy::TimeToGo => true,
            Policy::OpenLoop => solves.is_empty(),
        };
        let horizon = match policy {
            Policy::Receding | Policy::OpenLoop => setup.horizon,
            Policy::TimeToGo => setup.horizon - t,
        };
        if replan && horizon > 1e-9 {
            solves.push(solve(setup, t, &s, horizon));
        }
        let Some(&Solve { t: t_plan, plan, .. }) = solves.last() else {
            break;
        };
        if k == 0 {
            samples.push(Sample {
                t,
                s,
                f: plant.applied_thrust(&s, plan.force(0.0)),
            });
        }
        let end = plant.propagate(
            t,
            s,
            setup.sim_dt,
            PLANT_STEP,
            Events::default(),
            |tt, _| plan.force(tt - t_plan),
            |tt, ss, f| samples.push(Sample { t: tt, s: *ss, f }),
        );
        s = end.state;
        if landed.is_none() && within(&s) {
            landed = Some(end.t);
            if policy == Policy::Receding {
                break;
            }
        }
    }
    Flight {
        policy,
        samples,
        solves,
        landed,
    }
}

/// What a flight did below ground (and past the pad).
#[derive(Clone, Copy, Debug)]
pub struct Excursion {
    /// Lowest altitude, m, and when, s.
    pub min_z: (f64, f64),
    /// Most negative x, m, and when, s.
    pub min_x: (f64, f64),
    /// First time below ground, s.
    pub first_below: Option<f64>,
    /// Last time the flight came back above ground, s.
    pub back_above: Option<f64>,
    /// Total time below ground, s.
    pub time_below: f64,
    /// Time below ground while climbing (vz > 0), s.
    pub climbing_below: f64,
}

/// The flight's underground excursion, crossings located by linear
/// interpolation between samples.
pub fn excursion(samples: &[Sample]) -> Excursion {
    let mut e = Excursion {
        min_z: (f64::INFINITY, 0.0),
        min_x: (f64::INFINITY, 0.0),
        first_below: None,
        back_above: None,
        time_below: 0.0,
        climbing_below: 0.0,
    };
    for s in samples {
        if s.s.z < e.min_z.0 {
            e.min_z = (s.s.z, s.t);
        }
        if s.s.x < e.min_x.0 {
            e.min_x = (s.s.x, s.t);
        }
    }
    for w in samples.windows(2) {
        let [a, b] = w else { continue };
        let (za, zb) = (a.s.z, b.s.z);
        let dt = b.t - a.t;
        let cross = |za: f64, zb: f64| a.t + dt * za / (za - zb);
        let below = match (za < 0.0, zb < 0.0) {
            (true, true) => dt,
            (false, false) => 0.0,
            (false, true) => {
                let tc = cross(za, zb);
                e.first_below.get_or_insert(tc);
                b.t - tc
            }
            (true, false) => {
                let tc = cross(za, zb);
                e.back_above = Some(tc);
                tc - a.t
            }
        };
        e.time_below += below;
        if 0.5 * (a.s.vz + b.s.vz) > 0.0 {
            e.climbing_below += below;
        }
    }
    if let (Some(_), Some(back)) = (e.first_below, e.back_above)
        && samples.last().is_some_and(|s| s.s.z < 0.0 && s.t > back)
    {
        // Below ground at the end: it has not come back for good.
        e.back_above = None;
    }
    e
}

/// Runs `cargo xtask sim min-principle-1d` or `min-principle-2d`.
pub fn run(case: &str, out: Option<&Path>) -> Result<(), Failure> {
    let dims = match case {
        "min-principle-1d" => Dims::One,
        "min-principle-2d" => Dims::Two,
        other => return Err(Failure::Failed(format!("no Minimum Principle case `{other}`"))),
    };
    let setup = Setup::thesis(dims);
    let flights: Vec<Flight> = Policy::ALL.iter().map(|&p| fly(&setup, p)).collect();
    let dir = out.map_or_else(
        || crate::cross::workspace_root().join(format!("target/sim/{}", setup.id())),
        Path::to_path_buf,
    );
    report::write(&setup, &flights, &dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant whose mass stays constant (infinite Isp): the model the
    /// analytic solution is derived for.
    fn constant_mass_plant(setup: &Setup) -> PointMass2 {
        let mut p = setup.plant();
        p.vehicle.isp = f64::INFINITY;
        p
    }

    fn fly_open(plant: &PointMass2, s0: State2, tf: f64, cmd: impl FnMut(f64, &State2) -> [f64; 2]) -> State2 {
        plant
            .propagate(0.0, s0, tf, 0.01, Events::default(), cmd, |_, _, _| {})
            .state
    }

    #[test]
    fn analytic_1d_meets_its_boundary_conditions_in_the_constant_mass_model() {
        let setup = Setup::thesis(Dims::One);
        let plant = constant_mass_plant(&setup);
        // The thesis's case and a few others (falling, climbing, light, heavy).
        for (z0, vz0, m, tf) in [
            (10000.0, 0.0, 55000.0, 30.0),
            (2500.0, -120.0, 20000.0, 45.0),
            (800.0, 60.0, 395700.0, 12.5),
        ] {
            let lambda = costates_1d(z0, vz0, m, setup.g, tf);
            let s0 = State2 {
                x: 0.0,
                z: z0,
                vx: 0.0,
                vz: vz0,
                m,
            };
            let end = fly_open(&plant, s0, tf, |t, _| [0.0, thrust_1d(lambda, m, t)]);
            assert!(end.z.abs() < 1e-6 * z0, "z(tf) = {} from z0 {z0}", end.z);
            assert!(end.vz.abs() < 1e-8 * z0, "vz(tf) = {}", end.vz);
            assert_eq!(end.m, m);
            // Optimality: T = −λV(t)/(2m) with λ̇V = −λz, checked against a
            // finite-difference derivative of the thrust.
            let d = (thrust_1d(lambda, m, 1.0) - thrust_1d(lambda, m, 0.0)) / 1.0;
            assert!((d - lambda[0] / (2.0 * m)).abs() < 1e-9 * d.abs());
        }
    }

    #[test]
    fn printed_2m_instead_of_2m2_misses_the_ground() {
        // THESIS-FACTS (from the extracted text) has λV0 = 2 m (…): with it
        // the rocket does not land, so the exponent is 2 (module docs).
        let setup = Setup::thesis(Dims::One);
        let plant = constant_mass_plant(&setup);
        let (z0, m, tf) = (10000.0, 55000.0, 30.0);
        let [lz, lv] = costates_1d(z0, 0.0, m, setup.g, tf);
        let wrong = [lz, lv / m];
        let end = fly_open(&plant, setup.initial(), tf, |t, _| [0.0, thrust_1d(wrong, m, t)]);
        assert!(end.z.abs() > 1000.0, "z(tf) = {}", end.z);
    }

    #[test]
    fn the_thesis_control_law_is_minus_lambda_v_over_2m() {
        let plan = Plan {
            lambda: [3.0e9, -2.0e9, 1.5e11, -4.0e11],
            m: 50000.0,
            horizon: 30.0,
        };
        for tau in [0.0, 10.0, 74.9, 200.0, 300.0] {
            let [lx, lz, lvx, lvz] = plan.lambda;
            let (t, a) = control_2d(lvx - lx * tau, lvz - lz * tau, plan.m);
            let f = plan.force(tau);
            let scale = f[0].hypot(f[1]);
            assert!((t * a.cos() - f[0]).abs() < 1e-12 * scale);
            assert!((t * a.sin() - f[1]).abs() < 1e-12 * scale);
        }
        assert_eq!(control_2d(0.0, 0.0, 1.0), (0.0, 0.0));
    }

    #[test]
    fn shooting_converges_on_the_thesis_2d_case_to_the_per_axis_solution() {
        let setup = Setup::thesis(Dims::Two);
        let s0 = setup.initial();
        let guess = thesis_guess(s0.z, s0.vz, s0.m, setup.g, setup.horizon);
        let shot = shoot(setup.r0, setup.v0, s0.m, setup.g, setup.horizon, setup.mpc_dt, guess);
        assert!(shot.guess_residual > 100.0, "the thesis's guess is not the answer");
        assert!(shot.residual < 1e-6, "residual {}", shot.residual);
        // Independent: the exact solution is the 1-D one on each axis.
        let [lx, lvx] = costates_axis(setup.r0[0], setup.v0[0], s0.m, 0.0, setup.horizon);
        let [lz, lvz] = costates_axis(setup.r0[1], setup.v0[1], s0.m, setup.g, setup.horizon);
        for (got, want) in shot.lambda.iter().zip([lx, lz, lvx, lvz]) {
            assert!((got - want).abs() < 1e-7 * want.abs(), "{got} vs {want}");
        }
        // Independent integrator: the plan lands in the constant-mass plant.
        let plan = Plan {
            lambda: shot.lambda,
            m: s0.m,
            horizon: setup.horizon,
        };
        let end = fly_open(&constant_mass_plant(&setup), s0, setup.horizon, |t, _| plan.force(t));
        for v in [end.x, end.z, end.vx, end.vz] {
            assert!(v.abs() < 1e-5, "{end:?}");
        }
    }

    #[test]
    fn shooting_converges_from_a_guess_of_the_wrong_sign() {
        // The thesis's 2-D costates have the opposite sign convention to its
        // 1-D ones; the affine problem converges from either.
        let setup = Setup::thesis(Dims::Two);
        let s0 = setup.initial();
        let guess = thesis_guess(s0.z, s0.vz, s0.m, setup.g, setup.horizon).map(|l| -l);
        let shot = shoot(setup.r0, setup.v0, s0.m, setup.g, setup.horizon, setup.mpc_dt, guess);
        assert!(shot.residual < 1e-6, "residual {}", shot.residual);
    }

    #[test]
    fn the_receding_mpc_goes_underground_as_its_closed_loop_predicts() {
        for dims in [Dims::One, Dims::Two] {
            let setup = Setup::thesis(dims);
            let flight = fly(&setup, Policy::Receding);
            let e = excursion(&flight.samples);
            assert!(e.min_z.0 < 0.0, "{dims:?}: min z {}", e.min_z.0);
            assert!(e.first_below.is_some() && e.time_below > 0.0);
            // The continuous-feedback limit: −z0 e^{−π√2} at π tf / √2.
            let depth = -setup.r0[1] * (-std::f64::consts::PI * 2f64.sqrt()).exp();
            let when = std::f64::consts::PI * setup.horizon / 2f64.sqrt();
            assert!(
                (e.min_z.0 - depth).abs() < 0.03 * depth.abs(),
                "{} vs {depth}",
                e.min_z.0
            );
            assert!((e.min_z.1 - when).abs() < 1.0, "{} vs {when}", e.min_z.1);
            let (pt, pz) = receding_prediction_min(setup.r0[1], setup.v0[1], setup.horizon, 200.0);
            assert!((pz - depth).abs() < 1e-6 * depth.abs() && (pt - when).abs() < 2e-3);
            if dims == Dims::Two {
                assert!(e.min_x.0 < 0.0, "overshoots the pad in x too");
            }
            // The thesis's MPC lands eventually (within its 2000 iterations).
            assert!(flight.landed.is_some());
        }
    }

    #[test]
    fn excursion_is_found_on_a_known_dip() {
        // z = t² − 1 on t ∈ [−2, 2]: below ground for 2 s, lowest −1 at 0.
        let samples: Vec<Sample> = (0..=400)
            .map(|k| {
                let t = -2.0 + 0.01 * f64::from(k);
                Sample {
                    t,
                    s: State2 {
                        x: 0.0,
                        z: t * t - 1.0,
                        vx: 0.0,
                        vz: 2.0 * t,
                        m: 1.0,
                    },
                    f: [0.0; 2],
                }
            })
            .collect();
        let e = excursion(&samples);
        assert!((e.min_z.0 + 1.0).abs() < 1e-12 && e.min_z.1.abs() < 1e-9);
        assert!((e.time_below - 2.0).abs() < 1e-9);
        assert!((e.climbing_below - 1.0).abs() < 1e-9);
        assert!((e.first_below.unwrap_or(0.0) + 1.0).abs() < 1e-9);
        assert!((e.back_above.unwrap_or(0.0) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn the_time_to_go_mpc_lands_at_the_final_time_without_going_underground() {
        // From rest the optimum is monotone (smoothstep), and re-planning
        // with the current mass keeps it exact: no excursion.
        let setup = Setup::thesis(Dims::One);
        let flight = fly(&setup, Policy::TimeToGo);
        let end = flight.last();
        assert!((end.t - setup.horizon).abs() < 1e-9);
        assert!(end.s.z.abs() < 0.01 && end.s.vz.abs() < 0.01, "{:?}", end.s);
        assert!(excursion(&flight.samples).min_z.0 > -0.01);
    }
}
