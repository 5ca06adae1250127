//! A closed-loop landing of the 2-D rigid body ([`RigidBody2`]): the
//! point-mass guidance ([`Mpc`]) says where the thrust should point, an
//! attitude controller ([`Attitude`]) turns the body there with the side
//! thrusters, and the main engine pushes along the body axis as it actually
//! is. The structure is [`flight`](crate::flight)'s (one guidance solve per
//! period, segments split at the plan's steps), with an inner attitude loop.
//!
//! Timing: the guidance solves at each tick of its period from the exact
//! plant state (position, velocity, mass: the point-mass estimate). The
//! attitude controller samples the state every [`RigidScenario::control_period`]
//! and also at every plan step and guidance tick (segments end at the
//! earliest of the three), and its side-thruster command is held until the
//! next sample. The main engine's throttle tracks the plan continuously, like
//! [`flight`](crate::flight)'s, through the current mass and attitude.
//!
//! Steering ([`Steering`]):
//! - reference direction: the plan's thrust acceleration `a` a lead time
//!   ahead ([`Steering::lead`], by default the attitude loop's ramp lag
//!   `1 / k` of [`Design`]); where the plan coasts (`|a|` below
//!   [`Steering::min_accel`]) the direction of its next burn, so the body
//!   turns while the engine is off; vertical without a plan or after it;
//! - the tilt from vertical is clipped to [`Steering::tilt_max`];
//! - blend to vertical: over the last [`Steering::blend_time`] seconds before
//!   the plan's arrival the tilt is scaled by the smoothstep of
//!   `t_go / blend_time`, `t_go` counted from the instant steered to (now
//!   plus the lead), so the reference reaches vertical as the look-ahead
//!   leaves the plan and the vehicle touches down upright;
//! - velocity feedback: with [`Steering::track_gain`] `k > 0`, the
//!   acceleration steered to and thrust is the plan's plus
//!   `k (v_plan(t) − v)`, which pulls the body back onto the plan between
//!   solves;
//! - main thrust: with [`Steering::project`] `T = m max(0, a · b)` (the
//!   thrust along the body axis `b` whose force is nearest to `m a`: the
//!   commanded thrust times cos(angle error), none beyond 90°, so thrust
//!   pointing the wrong way is not paid for); otherwise `T = m |a|` along
//!   `b` whatever the error.

use crate::attitude::{Attitude, AttitudeGains, Design, wrap};
use crate::flight::{EPS_T, End, Leg, POST_PLAN_FALL};
use crate::guidance::{Config, Decision, Estimate, Limits, Mission, Mpc, Phase, Plan, Planner, Search, Stats, Target};
use crate::plant::{Events, RigidBody2, RigidCmd, RigidState2};
use core::f64::consts::FRAC_PI_2;

/// How the thrust direction of the plan becomes an attitude reference and
/// the main engine's thrust (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steering {
    /// Over this many seconds before the plan's arrival the reference tilt
    /// shrinks linearly to zero (vertical), s.
    pub blend_time: f64,
    /// Largest reference tilt from vertical, rad.
    pub tilt_max: f64,
    /// The reference is the plan's direction this far ahead, s; negative or
    /// NaN: the attitude loop's ramp lag `1 / k` at the current mass, capped
    /// at [`Steering::lead_max`].
    pub lead: f64,
    /// Cap of the automatic lead, s.
    pub lead_max: f64,
    /// Scale the main thrust by cos(angle error) (projection on the body
    /// axis) rather than fly `m |a|` along the axis.
    pub project: bool,
    /// Below this thrust acceleration (m/s²) the plan coasts: steer to its
    /// next burn.
    pub min_accel: f64,
    /// The reference follows the plan's mean thrust acceleration over this
    /// window (from the lead time on), s: the impulse the plan delivers
    /// there, smoothing direction changes faster than the attitude can
    /// follow (0: the plan's instantaneous direction).
    pub window: f64,
    /// Gain `k` (1/s) of the velocity feedback `k (v_plan(t) − v)` added to
    /// the plan's thrust acceleration between solves (0: none).
    pub track_gain: f64,
}

impl Steering {
    /// Blend over the last 8 s, tilt up to 90°, automatic lead up to 2 s,
    /// projected thrust, coasting below 0.01 m/s².
    pub const DEFAULT: Steering = Steering {
        blend_time: 8.0,
        tilt_max: FRAC_PI_2,
        lead: f64::NAN,
        lead_max: 2.0,
        project: true,
        min_accel: 0.01,
        window: 0.0,
        track_gain: 0.0,
    };
}

/// An approach gate above the pad: the guidance first flies to `height`
/// above the pad descending vertically at `speed` with no horizontal
/// velocity, then from there to the pad with the terminal steering (see
/// the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gate {
    /// Height of the gate above the pad, m.
    pub height: f64,
    /// Vertical speed (downward, positive) at the gate, m/s.
    pub speed: f64,
    /// Guidance of the terminal leg (gate to pad).
    pub config: Config,
    /// Constraints of the terminal leg's plans (e.g. a small tilt).
    pub limits: Limits,
    /// Steering of the terminal leg.
    pub steering: Steering,
}

/// A rigid-body landing to simulate.
#[derive(Clone, Copy, Debug)]
pub struct RigidScenario {
    /// The plant (vehicle with its side-thrust limit, planet, aerodynamics).
    pub plant: RigidBody2,
    /// State at `t = 0`.
    pub initial: RigidState2,
    /// The landing phase.
    pub landing: Leg,
    /// Attitude controller design.
    pub gains: AttitudeGains,
    /// Plan → attitude reference and main thrust.
    pub steering: Steering,
    /// Approach gate, if any (else the guidance flies straight to the pad).
    pub gate: Option<Gate>,
    /// Sample period of the attitude controller, s.
    pub control_period: f64,
    /// Longest RK4 step of the plant, s.
    pub max_step: f64,
}

impl RigidScenario {
    /// The attitude controller of this scenario.
    pub fn attitude(&self) -> Attitude {
        Attitude::new(&self.plant.vehicle, self.gains, self.control_period)
    }
}

/// A state of the rigid body at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMoment {
    /// Flight time, s.
    pub t: f64,
    /// State.
    pub state: RigidState2,
}

/// What a rigid-body landing did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidOutcome {
    /// How it ended ([`End::Touchdown`] or [`End::Timeout`]).
    pub end: End,
    /// The final moment.
    pub last: RigidMoment,
    /// Start of the landing phase.
    pub landing_start: RigidMoment,
    /// Arrival at the approach gate, if flown.
    pub gate: Option<RigidMoment>,
    /// Solver counters.
    pub stats: Stats,
}

/// Receives what happens during a rigid-body flight (every method defaults
/// to nothing).
pub trait RigidLog {
    /// The state after a plant step, the forces applied over it and the
    /// attitude reference in force.
    fn sample(&mut self, t: f64, state: &RigidState2, applied: RigidCmd, theta_ref: f64) {
        let _ = (t, state, applied, theta_ref);
    }
    /// A guidance step.
    fn decision(&mut self, t: f64, decision: &Decision, mpc: &Mpc) {
        let _ = (t, decision, mpc);
    }
    /// The landing begins (after its time-to-go search, if any).
    fn phase(&mut self, t: f64, state: &RigidState2, search: Option<&Search>) {
        let _ = (t, state, search);
    }
}

/// A log that keeps nothing.
pub struct NoRigidLog;

impl RigidLog for NoRigidLog {}

fn estimate(s: &RigidState2) -> Estimate {
    Estimate {
        r: [s.x, s.z],
        v: [s.vx, s.vz],
        m: s.m,
    }
}

/// The plan's mean thrust acceleration over `[t, t + window]` (the
/// plan's at `t` when `window` is 0); when the plan coasts through the
/// window, its next burn's; `None` when the plan has no burn left (or there
/// is none).
pub fn plan_burn(mpc: &Mpc, t: f64, window: f64, min_accel: f64) -> Option<[f64; 2]> {
    let plan = mpc.plan()?;
    let k0 = plan.stage_at(t)?;
    let strong = |a: &[f64; 2]| {
        let n = libm::hypot(a[0], a[1]);
        n >= min_accel && n.is_finite()
    };
    if window > 0.0 {
        let t1 = t + window;
        let mut sum = [0.0; 2];
        for (k, a) in plan.accel.iter().enumerate().skip(k0) {
            let (s0, s1) = (plan.t0 + plan.dt * k as f64, plan.t0 + plan.dt * (k + 1) as f64);
            if s0 >= t1 {
                break;
            }
            let w = (s1.min(t1) - s0.max(t)).max(0.0) / window;
            sum[0] += w * a[0];
            sum[1] += w * a[1];
        }
        if strong(&sum) {
            return Some(sum);
        }
    }
    plan.accel.iter().skip(k0).copied().find(strong)
}

/// The velocity feedback `k (v_plan(t) − v)` that keeps the vehicle on the
/// plan between solves (zero without a plan or past its end).
pub fn tracking(steering: &Steering, plan: Option<&Plan>, t: f64, s: &RigidState2) -> [f64; 2] {
    match plan {
        Some(p) if steering.track_gain > 0.0 && p.stage_at(t).is_some() => {
            let (_, v, _) = p.state_at(t);
            let k = steering.track_gain;
            [k * (v[0] - s.vx), k * (v[1] - s.vz)]
        }
        _ => [0.0; 2],
    }
}

/// The attitude reference at `t` in state `s` (rad, from +x): see the
/// module docs.
pub fn reference(steering: &Steering, mpc: &Mpc, design: &Design, t: f64, s: &RigidState2) -> f64 {
    let lead = if steering.lead >= 0.0 {
        steering.lead
    } else if design.k > 0.0 {
        (1.0 / design.k).min(steering.lead_max)
    } else {
        0.0
    };
    let Some(a) = plan_burn(mpc, t + lead, steering.window, steering.min_accel) else {
        return FRAC_PI_2;
    };
    let fb = tracking(steering, mpc.plan(), t, s);
    let d = [a[0] + fb[0], a[1] + fb[1]];
    if libm::hypot(d[0], d[1]) < steering.min_accel {
        return FRAC_PI_2;
    }
    let tilt = wrap(libm::atan2(d[1], d[0]) - FRAC_PI_2).clamp(-steering.tilt_max, steering.tilt_max);
    // The time to go at the instant whose direction is steered to, so the
    // blend reaches vertical as the look-ahead leaves the plan.
    let t_go = mpc.plan().map_or(0.0, |p| p.t_end() - (t + lead));
    let w = if steering.blend_time > 0.0 {
        let x = (t_go / steering.blend_time).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    } else {
        1.0
    };
    FRAC_PI_2 + w * tilt
}

/// Main thrust (N) for the commanded acceleration `a` in state `s`.
fn main_thrust(project: bool, a: [f64; 2], s: &RigidState2) -> f64 {
    if project {
        let (sin, cos) = (libm::sin(s.theta), libm::cos(s.theta));
        s.m * (a[0] * cos + a[1] * sin).max(0.0)
    } else {
        s.m * libm::hypot(a[0], a[1])
    }
}

/// Why the powered phase stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    Ground,
    PlanFlown,
    WindowOver,
}

/// One attitude-controlled segment from `(t, state)` to `seg_end` with the
/// main engine at `a` (thrust acceleration; zero: off). `true` at the ground.
fn segment<L: RigidLog>(
    scenario: &RigidScenario,
    attitude: &Attitude,
    log: &mut L,
    (t, state): (&mut f64, &mut RigidState2),
    seg_end: f64,
    (a, plan, steering): ([f64; 2], Option<&Plan>, &Steering),
    theta_ref: f64,
) -> bool {
    let side = attitude.command(state.m, state.theta, state.omega, theta_ref);
    let project = steering.project;
    let events = Events {
        touchdown: true,
        apogee: false,
        burnout: false,
    };
    let p = scenario.plant.propagate(
        *t,
        *state,
        seg_end - *t,
        scenario.max_step,
        events,
        |ts, s| {
            let fb = tracking(steering, plan, ts, s);
            RigidCmd {
                thrust: main_thrust(project, [a[0] + fb[0], a[1] + fb[1]], s),
                ..side
            }
        },
        |ts, s, applied| log.sample(ts, s, applied, theta_ref),
    );
    *t = p.t;
    *state = p.state;
    p.event.is_some()
}

/// One guided leg of the landing from `start`.
#[allow(clippy::too_many_arguments)]
fn fly_phase<P: Planner, L: RigidLog>(
    scenario: &RigidScenario,
    mpc: &mut Mpc,
    planner: &mut P,
    log: &mut L,
    leg: &Leg,
    steering: &Steering,
    start: RigidMoment,
) -> (RigidMoment, Stop) {
    let attitude = scenario.attitude();
    let search = mpc.begin(
        planner,
        Phase::Landing,
        leg.config,
        leg.mission,
        start.t,
        &estimate(&start.state),
    );
    log.phase(start.t, &start.state, search.as_ref());
    let period = leg.config.period.max(1e-3);
    let control = scenario.control_period.max(1e-4);
    let t_stop = start.t + leg.config.max_time;
    let (mut t, mut state) = (start.t, start.state);
    let max_ticks = (leg.config.max_time / period) as usize + 2;
    for _ in 0..max_ticks {
        if t >= t_stop - EPS_T {
            break;
        }
        let decision = mpc.update(planner, t, &estimate(&state));
        log.decision(t, &decision, mpc);
        let holding = matches!(decision, Decision::Holding);
        if holding && mpc.plan().is_none_or(|p| t >= p.t_end() - EPS_T) {
            return (RigidMoment { t, state }, Stop::PlanFlown);
        }
        let tick_end = (t + period).min(t_stop);
        let mut segments = 0;
        while t < tick_end - EPS_T && segments < 10_000_000 {
            segments += 1;
            if !mpc.replanning() && mpc.plan().is_none_or(|p| t >= p.t_end() - EPS_T) {
                return (RigidMoment { t, state }, Stop::PlanFlown);
            }
            let switch = mpc.plan().and_then(|p| p.next_switch(t + EPS_T));
            let seg_end = switch.map_or(tick_end, |s| s.min(tick_end)).min(t + control);
            let a = mpc.accel(t + EPS_T);
            let theta_ref = reference(steering, mpc, &attitude.design(state.m), t, &state);
            if segment(
                scenario,
                &attitude,
                log,
                (&mut t, &mut state),
                seg_end,
                (a, mpc.plan(), steering),
                theta_ref,
            ) {
                return (RigidMoment { t, state }, Stop::Ground);
            }
        }
    }
    (RigidMoment { t, state }, Stop::WindowOver)
}

/// Flies the landing of `scenario` in closed loop with `planner`.
pub fn fly<P: Planner, L: RigidLog>(
    scenario: &RigidScenario,
    mpc: &mut Mpc,
    planner: &mut P,
    log: &mut L,
) -> RigidOutcome {
    let start = RigidMoment {
        t: 0.0,
        state: scenario.initial,
    };
    let mut out = RigidOutcome {
        end: End::Timeout,
        last: start,
        landing_start: start,
        gate: None,
        stats: Stats::default(),
    };
    let pad = scenario.landing.mission.target;
    let (mut now, mut stop) = match &scenario.gate {
        None => fly_phase(
            scenario,
            mpc,
            planner,
            log,
            &scenario.landing,
            &scenario.steering,
            start,
        ),
        Some(gate) => {
            let approach = Leg {
                config: scenario.landing.config,
                mission: Mission {
                    target: Target {
                        r: [pad.r[0], pad.r[1] + gate.height],
                        v: [pad.v[0], pad.v[1] - gate.speed],
                    },
                    ..scenario.landing.mission
                },
            };
            let (m, stop) = fly_phase(scenario, mpc, planner, log, &approach, &scenario.steering, start);
            if stop == Stop::PlanFlown {
                out.gate = Some(m);
                let terminal = Leg {
                    config: gate.config,
                    mission: Mission {
                        limits: gate.limits,
                        ..scenario.landing.mission
                    },
                };
                fly_phase(scenario, mpc, planner, log, &terminal, &gate.steering, m)
            } else {
                (m, stop)
            }
        }
    };
    if stop == Stop::PlanFlown {
        // The plan ends at rest on the pad: main engine off, attitude
        // held upright, down the last centimetres.
        let attitude = scenario.attitude();
        let control = scenario.control_period.max(1e-4);
        let t_end = now.t + POST_PLAN_FALL;
        while now.t < t_end - EPS_T {
            let seg_end = (now.t + control).min(t_end);
            if segment(
                scenario,
                &attitude,
                log,
                (&mut now.t, &mut now.state),
                seg_end,
                ([0.0; 2], None, &scenario.steering),
                FRAC_PI_2,
            ) {
                stop = Stop::Ground;
                break;
            }
        }
    }
    out.end = if stop == Stop::Ground {
        End::Touchdown
    } else {
        End::Timeout
    };
    out.last = now;
    out.stats = mpc.stats;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::{Horizon, Model, Problem, Report, STAGES};
    use generated_solver::ipm::Status;

    /// Plans a constant thrust acceleration, coasting over the first
    /// `coast` stages.
    struct Constant {
        accel: [f64; 2],
        coast: usize,
    }

    impl Planner for Constant {
        fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
            plan.t0 = t0;
            plan.dt = problem.dt();
            for (k, a) in plan.accel.iter_mut().enumerate() {
                *a = if k < self.coast { [0.0; 2] } else { self.accel };
            }
            plan.mass = [problem.m0; STAGES + 1];
            Report {
                status: Status::Solved,
                iterations: 1,
                cost: 0.0,
            }
        }
    }

    fn state(theta: f64) -> RigidState2 {
        RigidState2 {
            x: 100.0,
            z: 1000.0,
            vx: 0.0,
            vz: -10.0,
            theta,
            omega: 0.0,
            m: 2e5,
        }
    }

    /// A 200 t vehicle landing on the pad, Earth-like, no limits.
    fn mission() -> Mission {
        Mission {
            target: Target {
                r: [0.0; 2],
                v: [0.0; 2],
            },
            model: Model {
                g: 9.81,
                isp: 300.0,
                t_max: 7e6,
                t_reserve: 0.0,
                t_min: 0.0,
                m_dry: 2e4,
                drag: None,
            },
            limits: Limits::DEFAULT,
        }
    }

    /// An MPC holding one plan of `planner` from t = 0 over 30 s.
    fn mpc_with(planner: &mut Constant) -> Mpc {
        let mut config = Config::thesis(30.0, 60.0);
        config.policy = Horizon::Receding;
        let mission = mission();
        let mut mpc = Mpc::new(config, mission);
        let s = state(FRAC_PI_2);
        let _ = mpc.begin(planner, Phase::Landing, config, mission, 0.0, &estimate(&s));
        let d = mpc.update(planner, 0.0, &estimate(&s));
        assert!(matches!(d, Decision::Replanned { .. }), "{d:?}");
        mpc
    }

    fn design() -> Design {
        Attitude::new(&crate::plant::FALCON9, AttitudeGains::DEFAULT, 0.02).design(2e5)
    }

    #[test]
    fn main_thrust_is_the_commanded_thrust_along_the_body_axis() {
        let s = state(FRAC_PI_2);
        assert!((main_thrust(true, [0.0, 10.0], &s) - 2e6).abs() < 1e-6);
        // 60° off: half of it; beyond 90°: none.
        let (sin, cos) = (
            libm::sin(FRAC_PI_2 + core::f64::consts::FRAC_PI_3),
            libm::cos(FRAC_PI_2 + core::f64::consts::FRAC_PI_3),
        );
        assert!((main_thrust(true, [10.0 * cos, 10.0 * sin], &s) - 1e6).abs() < 1.0);
        assert_eq!(main_thrust(true, [0.0, -10.0], &s), 0.0);
        assert!((main_thrust(false, [0.0, -10.0], &s) - 2e6).abs() < 1e-6);
    }

    #[test]
    fn the_reference_is_the_plans_direction_and_stands_up_at_arrival() {
        let tilt = 0.3_f64;
        let mut planner = Constant {
            accel: [-12.0 * libm::sin(tilt), 12.0 * libm::cos(tilt)],
            coast: 0,
        };
        let mpc = mpc_with(&mut planner);
        let (d, s) = (design(), state(FRAC_PI_2));
        let steer = Steering {
            blend_time: 8.0,
            ..Steering::DEFAULT
        };
        // Far from arrival: the plan's direction (from +x: tilted to −x).
        let r = reference(&steer, &mpc, &d, 1.0, &s);
        assert!((r - (FRAC_PI_2 + tilt)).abs() < 1e-9, "{r}");
        // Clipped to the largest tilt.
        let clipped = Steering { tilt_max: 0.1, ..steer };
        assert!((reference(&clipped, &mpc, &d, 1.0, &s) - (FRAC_PI_2 + 0.1)).abs() < 1e-9);
        // Blending: less tilt closer to arrival (t_end = 30 s), none at it.
        let late = reference(&steer, &mpc, &d, 27.0, &s) - FRAC_PI_2;
        assert!(late > 0.0 && late < tilt, "{late}");
        assert_eq!(reference(&steer, &mpc, &d, 30.0, &s), FRAC_PI_2);
        // Without a plan: upright.
        let none = Mpc::new(mpc.config, mission());
        assert_eq!(reference(&steer, &none, &d, 1.0, &s), FRAC_PI_2);
    }

    #[test]
    fn while_the_plan_coasts_the_body_turns_to_its_next_burn() {
        let mut planner = Constant {
            accel: [3.0, 4.0],
            coast: 50,
        };
        let mpc = mpc_with(&mut planner);
        // Stage 0 coasts; the burn from stage 50 (10 s) on is found.
        assert_eq!(plan_burn(&mpc, 0.5, 0.0, 0.01), Some([3.0, 4.0]));
        // A window straddling the start of the burn averages it.
        let dt = 30.0 / STAGES as f64;
        let a = plan_burn(&mpc, 50.0 * dt - 1.0, 2.0, 0.01).unwrap_or([0.0; 2]);
        assert!((a[0] - 1.5).abs() < 1e-9 && (a[1] - 2.0).abs() < 1e-9, "{a:?}");
        // After the plan: nothing.
        assert_eq!(plan_burn(&mpc, 31.0, 0.0, 0.01), None);
    }
}
