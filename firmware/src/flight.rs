//! A closed-loop flight: the plant ([`PointMass2`], with aerodynamics)
//! flown by the guidance through the phases launch → coast to apogee →
//! landing, or any part of them. The same code runs in host simulations,
//! Monte Carlo campaigns and processor-in-the-loop runs: the guidance is a
//! [`Guide`] — the local [`Mpc`] with its [`Planner`] ([`LocalGuide`],
//! what [`fly`] flies), or a controller at the other end of the board link
//! ([`crate::remote::RemoteGuide`]).
//!
//! Timing model: the guidance solves at each tick of its period from the
//! exact plant state and the new plan applies at once (as in the thesis);
//! between solves the plant flies the plan's thrust acceleration, held over
//! each plan step, times its own current mass (throttle tracking the
//! commanded acceleration), clipped by the engine.

use crate::guidance::{Config, Decision, Estimate, Horizon, Mission, Mpc, Phase, Plan, Planner, Search, Stats};
use crate::plant::{Event, Events, PointMass2, State2};

/// One powered phase of a flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// How the controller runs it.
    pub config: Config,
    /// Target, guidance model and constraints.
    pub mission: Mission,
}

/// A flight to simulate.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    /// The plant (vehicle, planet, aerodynamics on or off).
    pub plant: PointMass2,
    /// State at `t = 0`.
    pub initial: State2,
    /// Powered ascent first, if any.
    pub launch: Option<Leg>,
    /// Then (after a coast to apogee when still climbing) the landing.
    pub landing: Option<Leg>,
    /// Longest RK4 step of the plant, s.
    pub max_step: f64,
}

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Ground contact during the landing phase.
    Touchdown,
    /// Ground contact in any other phase.
    Crash,
    /// The launch phase ended (no landing leg).
    LaunchComplete,
    /// The phase's time ran out before touchdown.
    Timeout,
}

/// The state at a moment of the flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moment {
    /// Flight time, s.
    pub t: f64,
    /// State.
    pub state: State2,
}

/// What a flight did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub end: End,
    /// The final moment.
    pub last: Moment,
    /// End of the launch phase, if flown.
    pub launch_end: Option<Moment>,
    /// Apogee of the coast, if flown.
    pub apogee: Option<Moment>,
    /// Start of the landing phase, if flown.
    pub landing_start: Option<Moment>,
    /// Start of the terminal descent, if the last landing plan ended just
    /// above the ground (see [`TERMINAL_HEIGHT`]).
    pub terminal_descent: Option<Moment>,
    /// Solver counters over the flight.
    pub stats: Stats,
}

impl Outcome {
    /// (distance from the pad, speed) at the final moment, m and m/s; a
    /// height below the ground (the touchdown event's rounding) counts as
    /// zero.
    pub fn miss(&self) -> (f64, f64) {
        let s = self.last.state;
        (libm::hypot(s.x, s.z.max(0.0)), libm::hypot(s.vx, s.vz))
    }
}

/// Receives what happens during a flight (every method defaults to
/// nothing). `sample` is called after every plant step.
pub trait FlightLog {
    /// The plant state after a step, with the thrust force applied over it.
    fn sample(&mut self, t: f64, phase: Phase, state: &State2, thrust: [f64; 2]) {
        let _ = (t, phase, state, thrust);
    }
    /// A guidance step.
    fn decision(&mut self, t: f64, phase: Phase, decision: &Decision) {
        let _ = (t, phase, decision);
    }
    /// The plan a guidance step made, flown from `t` (after
    /// [`decision`](Self::decision) when the step replanned or retimed).
    fn plan(&mut self, t: f64, phase: Phase, plan: &Plan) {
        let _ = (t, phase, plan);
    }
    /// A phase begins (after its time-to-go search, if any).
    fn phase(&mut self, t: f64, phase: Phase, state: &State2, search: Option<&Search>) {
        let _ = (t, phase, state, search);
    }
    /// The last landing plan ended at `state`, just above the ground: the
    /// terminal descent takes over.
    fn terminal_descent(&mut self, t: f64, state: &State2) {
        let _ = (t, state);
    }
}

/// A log that keeps nothing.
pub struct NoLog;

impl FlightLog for NoLog {}

/// The guidance as the plant loop sees it: exactly what [`fly_with`] asks
/// of it. The plant flies [`accel`](Self::accel) times its own current
/// mass between guidance steps.
pub trait Guide {
    /// Starts `phase` at `t` from `est`, flown with `leg` (forgets the last
    /// plan); the time-to-go search's result, if one ran and found a time.
    fn begin(&mut self, phase: Phase, leg: &Leg, t: f64, est: &Estimate) -> Option<Search>;
    /// One guidance step at `t` from `est` (as [`Mpc::update`]).
    fn update(&mut self, t: f64, est: &Estimate) -> Decision;
    /// Whether the guidance still solves (not yet holding its last plan).
    fn replanning(&self) -> bool;
    /// Stops solving: the last plan is flown to its end.
    fn hold(&mut self);
    /// The plan in force, if any. Its `t0`, `dt` and `accel` are what the
    /// loop flies ([`Plan::t_end`], [`Plan::next_switch`]); a remote guide
    /// fills nothing else.
    fn plan(&self) -> Option<&Plan>;
    /// Commanded thrust acceleration at `t`, m/s² (zero without a plan).
    fn accel(&self, t: f64) -> [f64; 2];
    /// Solver counters so far.
    fn stats(&self) -> Stats;
}

/// The guidance on this processor: an [`Mpc`] and the [`Planner`] it
/// solves with.
pub struct LocalGuide<'a, P> {
    /// The controller.
    pub mpc: &'a mut Mpc,
    /// Its solver back end.
    pub planner: &'a mut P,
}

impl<P: Planner> Guide for LocalGuide<'_, P> {
    fn begin(&mut self, phase: Phase, leg: &Leg, t: f64, est: &Estimate) -> Option<Search> {
        self.mpc.begin(self.planner, phase, leg.config, leg.mission, t, est)
    }

    fn update(&mut self, t: f64, est: &Estimate) -> Decision {
        self.mpc.update(self.planner, t, est)
    }

    fn replanning(&self) -> bool {
        self.mpc.replanning()
    }

    fn hold(&mut self) {
        self.mpc.hold();
    }

    fn plan(&self) -> Option<&Plan> {
        self.mpc.plan()
    }

    fn accel(&self, t: f64) -> [f64; 2] {
        self.mpc.accel(t)
    }

    fn stats(&self) -> Stats {
        self.mpc.stats
    }
}

/// The guidance's view of a plant state.
pub fn estimate(s: &State2) -> Estimate {
    Estimate {
        r: [s.x, s.z],
        v: [s.vx, s.vz],
        m: s.m,
    }
}

/// Longest engines-off fall after the landing plan is flown, s.
pub(crate) const POST_PLAN_FALL: f64 = 60.0;

/// A landing plan that ends at most this high (m), and slower than
/// [`TERMINAL_SPEED`], hands over to the terminal descent: a plan ends at
/// rest on the pad in the guidance model, so the plant (with drag the model
/// lacks) ends a few centimetres off it, and cutting the engines there
/// would drop the vehicle (2 cm of free fall on Earth is 0.63 m/s).
pub const TERMINAL_HEIGHT: f64 = 2.0;
/// Largest speed (m/s) at the end of the plan for the terminal descent.
pub const TERMINAL_SPEED: f64 = 2.0;
/// Sink rate the terminal descent holds, m/s.
pub const TERMINAL_RATE: f64 = 0.25;
/// Velocity-loop gain of the terminal descent, 1/s.
const TERMINAL_GAIN: f64 = 5.0;
/// Longest terminal descent, s (then engines off).
const TERMINAL_TIME: f64 = 20.0;

/// Shortest segment the loop integrates: below it, times are equal.
pub(crate) const EPS_T: f64 = 1e-9;

/// Why a powered phase stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    /// Ground contact.
    Ground,
    /// The controller stopped solving and its last plan is flown.
    PlanFlown,
    /// The phase's window ran out while the controller was still solving.
    WindowOver,
}

/// Flies one powered phase from `start`; returns the end moment and why it
/// stopped.
fn fly_phase<G: Guide, L: FlightLog>(
    scenario: &Scenario,
    guide: &mut G,
    log: &mut L,
    phase: Phase,
    leg: &Leg,
    start: Moment,
) -> (Moment, Stop) {
    let est = estimate(&start.state);
    let search = guide.begin(phase, leg, start.t, &est);
    log.phase(start.t, phase, &start.state, search.as_ref());
    let period = leg.config.period.max(1e-3);
    let mut t_stop = start.t + leg.config.max_time;
    let events = Events {
        touchdown: true,
        apogee: false,
        burnout: false,
    };
    let (mut t, mut state) = (start.t, start.state);
    // The decreasing horizon's window ends the phase, unless the controller
    // fell back to time to go (a retime, which only time to go makes).
    let mut windowed = matches!(leg.config.policy, Horizon::Tpuf(_));
    // A bounded loop: each pass advances by at least EPS_T or stops.
    let max_ticks = (2.0 * leg.config.max_time / period) as usize + 4;
    for _ in 0..max_ticks {
        if t >= t_stop - EPS_T {
            // The decreasing horizon ends its window by flying the last plan
            // to its end (thesis §3.4.2); a receding one never ends.
            let rest = guide.plan().map_or(t, |p| p.t_end());
            if windowed && guide.replanning() && rest > t + EPS_T {
                guide.hold();
                t_stop = rest;
            } else if !guide.replanning() {
                return (Moment { t, state }, Stop::PlanFlown);
            } else {
                break;
            }
        }
        let decision = guide.update(t, &estimate(&state));
        log.decision(t, phase, &decision);
        if matches!(decision, Decision::Replanned { .. } | Decision::Retimed { .. })
            && let Some(plan) = guide.plan()
        {
            log.plan(t, phase, plan);
        }
        if matches!(decision, Decision::Retimed { .. }) && windowed {
            windowed = false;
            // Time to go plans to its arrival, which may lie past the window.
            t_stop = f64::INFINITY;
        }
        let holding = matches!(decision, Decision::Holding);
        // Once the last plan is flown, the phase is over.
        if holding && guide.plan().is_none_or(|p| t >= p.t_end() - EPS_T) {
            return (Moment { t, state }, Stop::PlanFlown);
        }
        let tick_end = (t + period).min(t_stop);
        let mut segments = 0;
        while t < tick_end - EPS_T && segments < 100_000 {
            segments += 1;
            // Holding and the last plan just ended: the phase ends here, not
            // at the tick (a launch would coast on past its target).
            if !guide.replanning() && guide.plan().is_none_or(|p| t >= p.t_end() - EPS_T) {
                return (Moment { t, state }, Stop::PlanFlown);
            }
            let switch = guide.plan().and_then(|p| p.next_switch(t + EPS_T));
            let seg_end = switch.map_or(tick_end, |s| s.min(tick_end));
            let a = guide.accel(t + EPS_T);
            let p = scenario.plant.propagate(
                t,
                state,
                seg_end - t,
                scenario.max_step,
                events,
                |_, s| [a[0] * s.m, a[1] * s.m],
                |ts, s, thrust| log.sample(ts, phase, s, thrust),
            );
            t = p.t;
            state = p.state;
            if p.event.is_some() {
                return (Moment { t, state }, Stop::Ground);
            }
        }
    }
    (Moment { t, state }, Stop::WindowOver)
}

/// Engines off from `start` for at most `duration`, until the ground (and
/// the apogee, when `apogee`), logged as `phase`.
fn engines_off<L: FlightLog>(
    scenario: &Scenario,
    log: &mut L,
    phase: Phase,
    start: Moment,
    duration: f64,
    apogee: bool,
) -> (Moment, Option<Event>) {
    let events = Events {
        touchdown: true,
        apogee,
        burnout: false,
    };
    let p = scenario.plant.propagate(
        start.t,
        start.state,
        duration,
        scenario.max_step,
        events,
        |_, _| [0.0; 2],
        |ts, s, thrust| log.sample(ts, phase, s, thrust),
    );
    (Moment { t: p.t, state: p.state }, p.event)
}

/// The terminal descent from `start`: thrust `m (g e_z + k (v_ref − v))`,
/// clipped by the engine, sinking at [`TERMINAL_RATE`] with no horizontal
/// speed, until the ground or [`TERMINAL_TIME`]. Once that thrust falls
/// below the engine's throttle floor the engine shuts down for the rest of
/// the descent.
fn terminal_descent<L: FlightLog>(scenario: &Scenario, log: &mut L, g: f64, start: Moment) -> (Moment, Option<Event>) {
    log.terminal_descent(start.t, &start.state);
    let t_min = scenario.plant.vehicle.t_min();
    let mut cut = false;
    let events = Events {
        touchdown: true,
        apogee: false,
        burnout: false,
    };
    let p = scenario.plant.propagate(
        start.t,
        start.state,
        TERMINAL_TIME,
        scenario.max_step,
        events,
        |_, s| {
            let ax = -TERMINAL_GAIN * s.vx;
            let az = g + TERMINAL_GAIN * (-TERMINAL_RATE - s.vz);
            let f = [ax * s.m, az.max(0.0) * s.m];
            // An engine with a throttle floor above what the descent needs
            // would climb: it shuts down for good, and the vehicle drops
            // the last centimetres (never with the thesis's zero floor).
            cut = cut || libm::hypot(f[0], f[1]) < t_min;
            if cut { [0.0; 2] } else { f }
        },
        |ts, s, thrust| log.sample(ts, Phase::Landing, s, thrust),
    );
    (Moment { t: p.t, state: p.state }, p.event)
}

/// Engines off from `start` until the apogee (or the ground).
fn coast<L: FlightLog>(scenario: &Scenario, log: &mut L, start: Moment, max_time: f64) -> (Moment, Option<Event>) {
    log.phase(start.t, Phase::Coast, &start.state, None);
    if start.state.vz <= 0.0 {
        return (start, Some(Event::Apogee));
    }
    engines_off(scenario, log, Phase::Coast, start, max_time, true)
}

/// Flies `scenario` in closed loop with `planner`; `mpc` carries the
/// configuration of the first leg and is reconfigured per leg.
pub fn fly<P: Planner, L: FlightLog>(scenario: &Scenario, mpc: &mut Mpc, planner: &mut P, log: &mut L) -> Outcome {
    fly_with(scenario, &mut LocalGuide { mpc, planner }, log)
}

/// Flies `scenario` in closed loop with the guidance `guide` (local or
/// remote), begun anew for each leg.
pub fn fly_with<G: Guide, L: FlightLog>(scenario: &Scenario, guide: &mut G, log: &mut L) -> Outcome {
    let mut now = Moment {
        t: 0.0,
        state: scenario.initial,
    };
    let mut out = Outcome {
        end: End::Timeout,
        last: now,
        launch_end: None,
        apogee: None,
        landing_start: None,
        terminal_descent: None,
        stats: Stats::default(),
    };
    if let Some(leg) = &scenario.launch {
        let (m, stop) = fly_phase(scenario, guide, log, Phase::Launch, leg, now);
        now = m;
        out.launch_end = Some(m);
        if stop == Stop::Ground {
            out.end = End::Crash;
            out.last = now;
            out.stats = guide.stats();
            return out;
        }
        out.end = End::LaunchComplete;
    }
    if let Some(leg) = &scenario.landing {
        if scenario.launch.is_some() || now.state.vz > 0.0 {
            let (m, event) = coast(scenario, log, now, leg.config.max_time);
            now = m;
            if event == Some(Event::Touchdown) {
                out.end = End::Crash;
                out.last = now;
                out.stats = guide.stats();
                return out;
            }
            out.apogee = Some(m);
        }
        out.landing_start = Some(now);
        let (m, stop) = fly_phase(scenario, guide, log, Phase::Landing, leg, now);
        now = m;
        out.end = match stop {
            Stop::Ground => End::Touchdown,
            Stop::WindowOver => End::Timeout,
            Stop::PlanFlown => {
                // The last plan is flown: just above the ground and slow, the
                // terminal descent sets the vehicle down; else engines off.
                let s = now.state;
                let (m, event) = if s.z <= TERMINAL_HEIGHT && libm::hypot(s.vx, s.vz) <= TERMINAL_SPEED {
                    out.terminal_descent = Some(now);
                    terminal_descent(scenario, log, leg.mission.model.g, now)
                } else {
                    engines_off(scenario, log, Phase::Landing, now, POST_PLAN_FALL, false)
                };
                now = m;
                if event == Some(Event::Touchdown) {
                    End::Touchdown
                } else {
                    End::Timeout
                }
            }
        };
    }
    out.last = now;
    out.stats = guide.stats();
    out
}
