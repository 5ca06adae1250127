//! The controller board's guidance loop without its hardware: a plant
//! [`State`] in, the MPC step of the host simulations ([`Mpc::begin`],
//! [`Mpc::update`]), an [`Answer`] and the plan's remaining stages (thrust
//! accelerations, in [`link::Plan`] frames) out. [`Server`] is the whole
//! board loop over a byte stream: the Teensy 4.1 controller
//! (`firmware/teensy-controller`) runs it on LPUART6 with the DWT cycle
//! counter, the QEMU controller (`firmware/qemu-controller`) on the CMSDK
//! UART with SysTick, the host tests on a buffer; the plant's side is
//! [`crate::remote::RemoteGuide`].
//!
//! Every state names its mission (the index into the controller's list of
//! legs) in the upper nibble of its flags. A state with
//! [`state_flags::BEGIN`] starts its phase (for the time-to-go horizon: the
//! arrival-time search) with the leg of that phase of its mission, so one
//! controller flies a launch, the coast (the plant's alone) and the
//! landing of a whole flight; every other state is one guidance step of
//! the current phase. A controller that has begun no phase — just booted,
//! or reset by its watchdog in mid-flight — begins the phase of the first
//! state it gets, BEGIN or not, with that state's mission: a restarted
//! controller picks the flight up from the plant's next state. A state
//! that is not a BEGIN carries the end of the plan the plant flies
//! ([`State::arrival`]), whether the phase released its thrust reserve
//! ([`state_flags::RESERVE`]) and the elevation cone's share it plans with
//! ([`State::cone_share`]); with them the restarted controller keeps that
//! arrival time ([`Mpc::resume`]) instead of searching again, so its first
//! answer costs one guidance step, not a phase's start. A state
//! whose phase is not the current one (without BEGIN, once a phase has
//! begun), or names a phase the mission has no leg for, or is not finite,
//! is [`decision_code::REFUSED`] with status `InvalidParameters`: the plant
//! keeps flying its last valid plan.
//!
//! Per received `State` the server writes, in this order: a [`Heartbeat`]
//! acknowledging it (`last_rx_seq` = the state's sequence number, sent
//! before the guidance step starts), the plan frames, then the [`Answer`].
//! A state equal bit for bit to the last one stepped (its `rx_next` aside)
//! is a retransmission: it gets the same answer again (under its own
//! sequence number) without a second guidance step, so a lost answer never
//! changes the flight. Every state says which number the plant expects
//! next ([`State::rx_next`]); a server that restarted numbers on from there
//! ([`link::Sender::catch_up`]), so its first answer is new to the plant,
//! however few frames it has sent since.

use generated_solver::ipm::Status;

use crate::flight::Leg;
use crate::guidance::{Decision, Estimate, Flown, Mpc, Phase, Plan, Planner, Problem, Report, STAGES, Search, Stats};
use crate::link::{self, Answer, Heartbeat, LinkStats, MAX_ENCODED, Message, PLAN_MAX, Receiver, Sender, State};

/// Phase codes of [`State::phase`], as the boards agree on them.
pub mod phase_code {
    /// Launch.
    pub const LAUNCH: u8 = 0;
    /// Coast to apogee.
    pub const COAST: u8 = 1;
    /// Landing.
    pub const LANDING: u8 = 2;
}

/// The phase of a link code ([`code_of`]).
pub fn phase_of(code: u8) -> Option<Phase> {
    match code {
        phase_code::LAUNCH => Some(Phase::Launch),
        phase_code::COAST => Some(Phase::Coast),
        phase_code::LANDING => Some(Phase::Landing),
        _ => None,
    }
}

/// The link code of a phase.
pub fn code_of(phase: Phase) -> u8 {
    match phase {
        Phase::Launch => phase_code::LAUNCH,
        Phase::Coast => phase_code::COAST,
        Phase::Landing => phase_code::LANDING,
    }
}

/// The link code of a solver status (its declaration order in
/// `generated_solver::ipm::Status`, which `Status as u8` gives).
pub fn status_code(status: Status) -> u8 {
    status as u8
}

/// The solver status of a link code ([`status_code`]).
pub fn status_from_code(code: u8) -> Option<Status> {
    const ALL: [Status; 11] = [
        Status::Unsolved,
        Status::Solved,
        Status::AlmostSolved,
        Status::PrimalInfeasible,
        Status::AlmostPrimalInfeasible,
        Status::DualInfeasible,
        Status::AlmostDualInfeasible,
        Status::MaxIterations,
        Status::NumericalError,
        Status::InsufficientProgress,
        Status::InvalidParameters,
    ];
    ALL.get(usize::from(code)).copied()
}

/// Bits of [`State::flags`] the controller reads.
pub mod state_flags {
    /// Begin the phase (the time-to-go search) instead of a guidance step.
    pub const BEGIN: u8 = 1;
    /// The phase flies with the thrust reserve released (the controller
    /// said so in its answers: [`Answer::FLAG_RESERVE`](crate::link::Answer::FLAG_RESERVE)); read by a
    /// controller that restarted, with [`State::arrival`](crate::link::State::arrival).
    pub const RESERVE: u8 = 2;
    /// The mission (index into the board's list of legs) of a state is
    /// `flags >> MISSION_SHIFT` (the plant sets it on every state; the
    /// controller reads it when the state begins a phase).
    pub const MISSION_SHIFT: u8 = 4;
}

/// Codes of [`Answer::decision`].
pub mod decision_code {
    /// `Decision::Holding`: no solve, the last plan is flown out.
    pub const HOLDING: u8 = 0;
    /// `Decision::Replanned`.
    pub const REPLANNED: u8 = 1;
    /// `Decision::KeptLastPlan`.
    pub const KEPT_LAST_PLAN: u8 = 2;
    /// `Decision::NoPlan`.
    pub const NO_PLAN: u8 = 3;
    /// `Decision::Retimed`.
    pub const RETIMED: u8 = 4;
    /// The phase began (search fields filled when the search found a time).
    pub const BEGUN: u8 = 5;
    /// The state was refused (another phase, not finite, unknown mission).
    pub const REFUSED: u8 = 6;
}

/// Most missions a controller can be given.
pub const MISSIONS: usize = 4;

/// The thesis's cases by mission number, as the emulated controller
/// (`firmware/qemu-controller`) and `cargo xtask pil` agree on them.
pub const CASE_MISSIONS: [&str; MISSIONS] = ["b", "c", "d", "e"];

/// The flights of [`CASE_MISSIONS`] with `guidance`, the plant with
/// aerodynamics (`None` if a case is missing: the cases are compiled in).
pub fn case_flights(guidance: &crate::cases::Guidance) -> Option<[Flight; MISSIONS]> {
    let mut flights = [Flight::default(); MISSIONS];
    for (f, id) in flights.iter_mut().zip(CASE_MISSIONS) {
        *f = Flight::of(&crate::cases::find(id)?.scenario(guidance, true));
    }
    Some(flights)
}

/// The mission number of a case of [`CASE_MISSIONS`].
pub fn mission_of(case: &str) -> Option<u8> {
    CASE_MISSIONS
        .iter()
        .position(|&c| c == case)
        .and_then(|i| u8::try_from(i).ok())
}

/// The powered legs of one mission (a whole flight: launch, then the
/// plant's coast, then landing; either may be missing).
#[derive(Clone, Copy, Debug, Default)]
pub struct Flight {
    /// The launch leg.
    pub launch: Option<Leg>,
    /// The landing leg.
    pub landing: Option<Leg>,
}

impl Flight {
    /// The powered legs of `scenario`.
    pub fn of(scenario: &crate::flight::Scenario) -> Self {
        Self {
            launch: scenario.launch,
            landing: scenario.landing,
        }
    }

    /// A flight of one leg, flown in `phase` (a landing unless `phase` is
    /// the launch).
    pub fn only(phase: Phase, leg: Leg) -> Self {
        match phase {
            Phase::Launch => Self {
                launch: Some(leg),
                landing: None,
            },
            _ => Self {
                launch: None,
                landing: Some(leg),
            },
        }
    }

    /// The leg of `phase` (none for the coast).
    pub fn leg(&self, phase: Phase) -> Option<Leg> {
        match phase {
            Phase::Launch => self.launch,
            Phase::Landing => self.landing,
            Phase::Coast => None,
        }
    }

    /// The first powered phase and its leg.
    fn first(&self) -> Option<(Phase, Leg)> {
        self.launch
            .map(|l| (Phase::Launch, l))
            .or_else(|| self.landing.map(|l| (Phase::Landing, l)))
    }
}

/// The powered phases of the flights it is given, flown from received
/// states.
pub struct Controller {
    mpc: Mpc,
    flights: [Flight; MISSIONS],
    phase: Phase,
    started: bool,
}

impl Controller {
    /// A controller for `phase` flown with `leg` (mission 0).
    pub fn new(phase: Phase, leg: Leg) -> Self {
        let mut flights = [Flight::default(); MISSIONS];
        flights[0] = Flight::only(phase, leg);
        Self {
            mpc: Mpc::new(leg.config, leg.mission),
            flights,
            phase,
            started: false,
        }
    }

    /// A controller for `phase` that flies whichever of `legs` (at most
    /// [`MISSIONS`]) a BEGIN state names; `None` without a leg.
    pub fn with_missions(phase: Phase, legs: &[Leg]) -> Option<Self> {
        let mut c = Self::new(phase, *legs.first()?);
        for (slot, leg) in c.flights.iter_mut().zip(legs) {
            *slot = Flight::only(phase, *leg);
        }
        Some(c)
    }

    /// A controller for whole flights: mission `k` of a BEGIN state is
    /// `flights[k]` (at most [`MISSIONS`]), its phase the state's. Before
    /// the first BEGIN it flies mission 0's first powered phase. `None`
    /// when mission 0 has no powered leg.
    pub fn with_flights(flights: &[Flight]) -> Option<Self> {
        let (phase, leg) = flights.first()?.first()?;
        let mut c = Self::new(phase, leg);
        for (slot, f) in c.flights.iter_mut().zip(flights) {
            *slot = *f;
        }
        Some(c)
    }

    /// The controller of the boards that fly every case's whole flight
    /// (the emulated controller and `teensy-flight`): [`case_flights`]
    /// with the default guidance, mission `k` of a BEGIN state being
    /// [`CASE_MISSIONS`]`[k]`. `None` only if a compiled-in case is
    /// missing or flies no powered leg.
    pub fn for_cases() -> Option<Self> {
        Self::with_flights(&case_flights(&crate::cases::Guidance::DEFAULT)?)
    }

    /// The phase being flown (the last BEGIN state's).
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The MPC (statistics, the current plan).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }

    /// One guidance step from `state` (see the module docs); the answer's
    /// `state_seq` and cycle counts are the board's to set.
    pub fn step<P: Planner>(&mut self, planner: &mut P, state: &State) -> Answer {
        let finite = [state.t, state.x, state.z, state.vx, state.vz, state.mass]
            .iter()
            .all(|v| v.is_finite());
        let begin = state.flags & state_flags::BEGIN != 0;
        // A BEGIN state may start another phase, and so may the first state
        // of a controller that has begun none; any other state steps the
        // current one.
        let phase = match phase_of(state.phase) {
            Some(p) if begin || !self.started || p == self.phase => p,
            _ => return self.refused(),
        };
        if !finite || state.mass <= 0.0 {
            return self.refused();
        }
        let est = Estimate {
            r: [state.x, state.z],
            v: [state.vx, state.vz],
            m: state.mass,
        };
        let mut search = None;
        if begin || !self.started {
            let mission = usize::from(state.flags >> state_flags::MISSION_SHIFT);
            let Some(flight) = self.flights.get(mission) else {
                return self.refused();
            };
            let Some(leg) = flight.leg(phase) else {
                return self.refused();
            };
            // the first phase of a flight begins a new one (the plant
            // restarted after a touchdown): its counters start from zero,
            // as a controller booted for it would
            if begin && flight.first().is_some_and(|(p, _)| p == phase) {
                self.mpc.stats = Stats::default();
            }
            self.phase = phase;
            self.started = true;
            // restarted in mid-phase: pick up the plan the plant flies
            let flown = Flown {
                start: state.plan_start,
                arrival: state.arrival,
                reserve: state.flags & state_flags::RESERVE != 0,
                cone_share: state.cone_share,
            };
            let resumed = !begin && self.mpc.resume(phase, leg.config, leg.mission, state.t, &flown);
            if !resumed {
                search = self
                    .mpc
                    .begin(planner, self.phase, leg.config, leg.mission, state.t, &est);
            }
        }
        let mut a = if begin {
            Answer {
                decision: decision_code::BEGUN,
                ..Answer::default()
            }
        } else {
            answer_of(&self.mpc.update(planner, state.t, &est))
        };
        if let Some(s) = search {
            a.flags |= Answer::FLAG_SEARCH;
            a.search_horizon = s.horizon;
            a.search_propellant = s.propellant;
            a.search_solves = s.solves;
        }
        self.finish(a, state.t)
    }

    /// The refusal: nothing changes.
    fn refused(&self) -> Answer {
        let a = Answer {
            decision: decision_code::REFUSED,
            status: status_code(Status::InvalidParameters),
            ..Answer::default()
        };
        // No stages: the plant keeps its plan.
        let mut a = self.finish(a, f64::NAN);
        a.first = 0;
        a.stages = 0;
        a
    }

    /// Adds the plan, the replanning flag and the counters to `a`; the plan
    /// frames carry its stages from the one flown at `t`.
    fn finish(&self, mut a: Answer, t: f64) -> Answer {
        if self.mpc.replanning() {
            a.flags |= Answer::FLAG_REPLANNING;
        }
        if self.mpc.reserve_released() {
            a.flags |= Answer::FLAG_RESERVE;
        }
        a.cone_share = self.mpc.mission().limits.glide_slope_share;
        if let Some(plan) = self
            .mpc
            .plan()
            .filter(|p| p.dt.is_finite() && p.dt > 0.0 && p.t0.is_finite())
        {
            a.flags |= Answer::FLAG_PLAN;
            a.t0 = plan.t0;
            a.dt = plan.dt;
            let first = plan.stage_at(t).unwrap_or(if t < plan.t0 { 0 } else { STAGES });
            a.first = first as u16;
            a.stages = (STAGES - first) as u16;
        }
        let s = self.mpc.stats;
        a.total_solves = s.solves;
        a.total_failures = s.failures;
        a.max_iterations = s.max_iterations;
        a.total_iterations = s.iterations;
        a
    }

    /// Plan frame `chunk` of `answer` (its stages `first + 32 chunk ..`,
    /// thrust accelerations, m/s²), or `None` past the last.
    pub fn plan_frame(&self, answer: &Answer, chunk: u32) -> Option<link::Plan> {
        let plan = self.mpc.plan()?;
        let k0 = usize::from(answer.first) + PLAN_MAX * usize::try_from(chunk).ok()?;
        let end = usize::from(answer.first) + usize::from(answer.stages);
        let samples = plan.accel.get(k0..end.min(k0 + PLAN_MAX)).filter(|s| !s.is_empty())?;
        let mut p = link::Plan::new(chunk_t0(plan.t0, plan.dt, k0), plan.dt, samples).ok()?;
        p.state_seq = answer.state_seq;
        p.cycles = answer.cycles;
        p.iterations = u16::try_from(answer.iterations).unwrap_or(u16::MAX);
        p.status = answer.status;
        Some(p)
    }
}

/// Start time of stage `k` of a plan from `t0` with step `dt`, as both ends
/// compute it (the same expression as `guidance::Plan::next_switch`).
pub fn chunk_t0(t0: f64, dt: f64, k: usize) -> f64 {
    t0 + dt * k as f64
}

fn report_fields(a: &mut Answer, horizon: f64, r: &Report) {
    a.horizon = horizon;
    a.status = status_code(r.status);
    a.iterations = r.iterations;
    a.cost = r.cost;
}

/// The answer fields of a guidance decision.
fn answer_of(d: &Decision) -> Answer {
    let mut a = Answer::default();
    match d {
        Decision::Holding => a.decision = decision_code::HOLDING,
        Decision::Replanned { horizon, report } => {
            a.decision = decision_code::REPLANNED;
            report_fields(&mut a, *horizon, report);
        }
        Decision::KeptLastPlan { horizon, report } => {
            a.decision = decision_code::KEPT_LAST_PLAN;
            report_fields(&mut a, *horizon, report);
        }
        Decision::NoPlan { horizon, report } => {
            a.decision = decision_code::NO_PLAN;
            report_fields(&mut a, *horizon, report);
        }
        Decision::Retimed {
            horizon,
            report,
            failed,
        } => {
            a.decision = decision_code::RETIMED;
            report_fields(&mut a, *horizon, report);
            a.failed_status = status_code(failed.status);
            a.failed_iterations = failed.iterations;
            a.failed_cost = failed.cost;
        }
    }
    if !a.horizon.is_finite() {
        a.horizon = 0.0;
    }
    a
}

/// The guidance decision an answer carries (`None` for BEGUN and REFUSED,
/// or an unknown code).
pub fn decision_of(a: &Answer) -> Option<Decision> {
    let report = |status: u8, iterations: u32, cost: f64| -> Option<Report> {
        Some(Report {
            status: status_from_code(status)?,
            iterations,
            cost,
        })
    };
    let main = || report(a.status, a.iterations, a.cost);
    let horizon = a.horizon;
    Some(match a.decision {
        decision_code::HOLDING => Decision::Holding,
        decision_code::REPLANNED => Decision::Replanned {
            horizon,
            report: main()?,
        },
        decision_code::KEPT_LAST_PLAN => Decision::KeptLastPlan {
            horizon,
            report: main()?,
        },
        decision_code::NO_PLAN => Decision::NoPlan {
            horizon,
            report: main()?,
        },
        decision_code::RETIMED => Decision::Retimed {
            horizon,
            report: main()?,
            failed: report(a.failed_status, a.failed_iterations, a.failed_cost)?,
        },
        _ => return None,
    })
}

/// The search an answer carries, if any.
pub fn search_of(a: &Answer) -> Option<Search> {
    (a.flags & Answer::FLAG_SEARCH != 0).then_some(Search {
        horizon: a.search_horizon,
        propellant: a.search_propellant,
        solves: a.search_solves,
        reserve: a.flags & Answer::FLAG_RESERVE != 0,
        // the boards' legs come from `cases::Guidance`, which lights the
        // engine at once: no coast to carry
        coast: 0.0,
    })
}

/// A planner timed solve by solve on a caller's cycle counter.
struct Timed<'a, P, C> {
    inner: &'a mut P,
    clock: &'a mut C,
    solves: u32,
    min: u64,
    max: u64,
    total: u64,
}

impl<P: Planner, C: FnMut() -> u64> Planner for Timed<'_, P, C> {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        let start = (self.clock)();
        let report = self.inner.solve(problem, t0, plan);
        let spent = (self.clock)().saturating_sub(start);
        self.solves = self.solves.saturating_add(1);
        self.min = self.min.min(spent);
        self.max = self.max.max(spent);
        self.total = self.total.saturating_add(spent);
        report
    }
}

/// The controller board's loop over a byte stream: decodes states, runs
/// the guidance step (timed on the board's cycle counter), answers (see
/// the module docs for the order of the frames).
pub struct Server {
    controller: Controller,
    rx: Receiver,
    tx: Sender,
    last: Option<(State, Answer)>,
    wire: [u8; MAX_ENCODED],
    steps: u32,
    repeats: u32,
    boots: u32,
}

/// The bits of a state, for telling a retransmission from a new state.
fn state_bits(s: &State) -> [u64; 10] {
    [
        s.t.to_bits(),
        s.x.to_bits(),
        s.z.to_bits(),
        s.vx.to_bits(),
        s.vz.to_bits(),
        s.mass.to_bits(),
        u64::from(s.phase) << 8 | u64::from(s.flags),
        s.plan_start.to_bits(),
        s.arrival.to_bits(),
        s.cone_share.to_bits(),
    ]
}

impl Server {
    /// A server for `controller` whose receiver times out after
    /// `timeout_us` of silence.
    pub fn new(controller: Controller, timeout_us: u64) -> Self {
        Self {
            controller,
            rx: Receiver::new(timeout_us),
            tx: Sender::new(0),
            last: None,
            wire: [0; MAX_ENCODED],
            steps: 0,
            repeats: 0,
            boots: 0,
        }
    }

    /// The server of a board that counts its boots (in memory no reset
    /// clears): `boots` since power-on, this one included, goes out in
    /// every heartbeat ([`Heartbeat::boots`]), so the plant sees a
    /// watchdog reset however early it came.
    pub fn set_boots(&mut self, boots: u32) {
        self.boots = boots;
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// Counters of the receiving direction (plant → controller).
    pub fn rx_stats(&self) -> &LinkStats {
        self.rx.stats()
    }

    /// Guidance steps run, and retransmitted states answered again.
    pub fn steps(&self) -> (u32, u32) {
        (self.steps, self.repeats)
    }

    /// The link state at `now_us` (counts a timeout once per silence).
    pub fn poll(&mut self, now_us: u64) -> link::LinkState {
        self.rx.poll(now_us)
    }

    /// A heartbeat with this end's counters and boot count at `uptime_us`.
    pub fn heartbeat(&self, uptime_us: u64) -> Heartbeat {
        Heartbeat {
            boots: self.boots,
            ..self.rx.heartbeat(uptime_us)
        }
    }

    /// Frames `message` and hands its bytes to `write` (a message of the
    /// link's own types always frames; one that does not is dropped).
    pub fn send<W: FnMut(&[u8])>(&mut self, message: &Message, write: &mut W) {
        if let Ok(n) = self.tx.encode(message, &mut self.wire) {
            write(self.wire.get(..n).unwrap_or(&[]));
        }
    }

    /// Feeds one received byte at `now_us`. When it completes a state,
    /// runs the guidance step with `planner`, timed by `cycles` (a
    /// monotonic cycle counter), writes the acknowledgement, the plan
    /// frames and the answer through `write`, and returns the answer (as
    /// `Message::Answer`); any other accepted message is returned as it
    /// came, for the board to act on.
    pub fn push<P: Planner, C: FnMut() -> u64, W: FnMut(&[u8])>(
        &mut self,
        byte: u8,
        now_us: u64,
        planner: &mut P,
        cycles: &mut C,
        write: &mut W,
    ) -> Option<Message> {
        let accepted = self.rx.push(byte, now_us)?;
        let Message::State(state) = accepted.message else {
            return Some(accepted.message);
        };
        // restarted: number on from where the plant's receiver is
        self.tx.catch_up(state.rx_next);
        let ack = self.heartbeat(now_us);
        self.send(&Message::Heartbeat(ack), write);
        let mut answer = match self.last {
            Some((s, a)) if state_bits(&s) == state_bits(&state) => {
                self.repeats = self.repeats.saturating_add(1);
                a
            }
            _ => {
                let mut timed = Timed {
                    inner: planner,
                    clock: cycles,
                    solves: 0,
                    min: u64::MAX,
                    max: 0,
                    total: 0,
                };
                let start = (timed.clock)();
                let mut a = self.controller.step(&mut timed, &state);
                a.cycles = (timed.clock)().saturating_sub(start);
                a.solves = timed.solves;
                a.solve_min = if timed.solves == 0 { 0 } else { timed.min };
                a.solve_max = timed.max;
                a.solve_total = timed.total;
                self.steps = self.steps.saturating_add(1);
                self.last = Some((state, a));
                a
            }
        };
        answer.state_seq = accepted.seq;
        for chunk in 0..answer.chunks() {
            // Consecutive sequence numbers: the plant finds each chunk by
            // its number relative to the answer's.
            match self.controller.plan_frame(&answer, chunk) {
                Some(p) => self.send(&Message::Plan(p), write),
                None => self.send(&Message::Heartbeat(ack), write),
            }
        }
        self.send(&Message::Answer(answer), write);
        Some(Message::Answer(answer))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases;
    use crate::guidance::Horizon;

    /// Falls freely: every solve is Solved with a plan of zero thrust.
    struct Coast;

    impl Planner for Coast {
        fn solve(&mut self, problem: &crate::guidance::Problem, t0: f64, plan: &mut crate::guidance::Plan) -> Report {
            *plan = crate::guidance::Plan::EMPTY;
            plan.phase = problem.phase;
            plan.t0 = t0;
            plan.dt = problem.dt();
            plan.mass = [problem.m0; STAGES + 1];
            plan.accel = [[0.0, 1.0]; STAGES];
            Report {
                status: Status::Solved,
                iterations: 7,
                cost: 1.0,
            }
        }
    }

    /// The boards' guidance with the receding horizon (no arrival-time
    /// search for the mock planner to answer).
    const RECEDING: cases::Guidance = cases::Guidance {
        policy: Horizon::Receding,
        ..cases::Guidance::DEFAULT
    };

    fn case_b_leg() -> Option<Leg> {
        cases::find("b").and_then(|c| c.scenario(&RECEDING, true).landing)
    }

    /// 2 km up, sinking at 10 m/s, 30 t, in phase `phase`.
    fn state(phase: u8) -> State {
        State {
            t: 0.0,
            x: 10.0,
            z: 2000.0,
            vx: 0.0,
            vz: -10.0,
            mass: 30_000.0,
            phase,
            flags: 0,
            plan_start: 0.0,
            arrival: 0.0,
            rx_next: 0,
            cone_share: -1.0,
        }
    }

    #[test]
    fn a_state_gets_the_plans_remaining_stages_as_accelerations() {
        let leg = case_b_leg();
        assert!(leg.is_some(), "case b has a landing");
        let Some(leg) = leg else { return };
        let mut c = Controller::new(Phase::Landing, leg);
        let state = state(phase_code::LANDING);
        let a = c.step(&mut Coast, &state);
        assert_eq!(a.decision, decision_code::REPLANNED);
        assert_eq!(a.iterations, 7);
        assert_eq!(a.status, status_code(Status::Solved));
        assert_eq!((a.first, a.stages), (0, STAGES as u16));
        assert_eq!(a.chunks(), 5);
        assert!(a.flags & Answer::FLAG_REPLANNING != 0 && a.flags & Answer::FLAG_PLAN != 0);
        let p = c.plan_frame(&a, 0);
        assert!(p.is_some());
        let Some(p) = p else { return };
        assert_eq!(p.accel().len(), PLAN_MAX);
        assert_eq!(p.accel().first(), Some(&[0.0, 1.0]));
        let last = c.plan_frame(&a, 4);
        assert_eq!(last.map(|p| p.accel().len()), Some(STAGES - 4 * PLAN_MAX));
        assert!(c.plan_frame(&a, 5).is_none());
        assert!(matches!(decision_of(&a), Some(Decision::Replanned { report, .. }) if report.iterations == 7));
    }

    #[test]
    fn a_begin_state_runs_the_search_and_names_the_mission() {
        let leg = case_b_leg();
        assert!(leg.is_some(), "case b has a landing");
        let Some(leg) = leg else { return };
        let mut c = Controller::new(Phase::Landing, leg);
        let mut s = state(phase_code::LANDING);
        s.flags = state_flags::BEGIN | (1 << state_flags::MISSION_SHIFT);
        assert_eq!(c.step(&mut Coast, &s).decision, decision_code::REFUSED);
        s.flags = state_flags::BEGIN;
        let a = c.step(&mut Coast, &s);
        assert_eq!(a.decision, decision_code::BEGUN);
        assert_eq!(a.flags & Answer::FLAG_PLAN, 0);
        assert!(decision_of(&a).is_none());
        for code in 0..=10 {
            assert_eq!(status_from_code(code).map(status_code), Some(code));
        }
        assert!(status_from_code(11).is_none());
    }

    #[test]
    fn one_controller_flies_the_launch_then_the_landing_of_a_flight() {
        let flight = case_flights(&RECEDING).map_or_else(Flight::default, |f| f[3]);
        assert!(
            flight.launch.is_some() && flight.landing.is_some(),
            "case e launches and lands"
        );
        let landing_only = Flight {
            launch: None,
            landing: flight.landing,
        };
        let c = Controller::with_flights(&[flight, landing_only]);
        assert!(c.is_some());
        let Some(mut c) = c else { return };
        assert_eq!(c.phase(), Phase::Launch);
        let begin = |phase: u8, mission: u8| State {
            flags: state_flags::BEGIN | (mission << state_flags::MISSION_SHIFT),
            ..state(phase)
        };
        use decision_code::{BEGUN, REFUSED, REPLANNED};
        use phase_code::{COAST, LANDING, LAUNCH};
        // (state, the decision it gets, the phase flown after it)
        let script = [
            (begin(LAUNCH, 0), BEGUN, Phase::Launch),
            (state(LAUNCH), REPLANNED, Phase::Launch),
            // a landing state before the landing began
            (state(LANDING), REFUSED, Phase::Launch),
            (begin(LANDING, 0), BEGUN, Phase::Landing),
            (state(LANDING), REPLANNED, Phase::Landing),
            (state(LAUNCH), REFUSED, Phase::Landing),
            // no coast leg, no launch in mission 1, no mission 2, no phase 9
            (begin(COAST, 0), REFUSED, Phase::Landing),
            (begin(LAUNCH, 1), REFUSED, Phase::Landing),
            (begin(LANDING, 2), REFUSED, Phase::Landing),
            (begin(9, 0), REFUSED, Phase::Landing),
        ];
        for (k, (s, decision, phase)) in script.iter().enumerate() {
            assert_eq!(c.step(&mut Coast, s).decision, *decision, "step {k}");
            assert_eq!(c.phase(), *phase, "step {k}");
        }
        assert_eq!(c.phase(), Phase::Landing);
        assert!(Controller::with_flights(&[]).is_none());
        assert!(Controller::with_flights(&[Flight::default()]).is_none());
        for code in 0..=2 {
            assert_eq!(phase_of(code).map(code_of), Some(code));
        }
        assert_eq!(mission_of("b"), Some(0));
        assert_eq!(mission_of("e"), Some(3));
        assert_eq!(mission_of("a"), None);
        let flights = case_flights(&cases::Guidance::DEFAULT);
        assert!(
            flights.is_some_and(|f| f.iter().all(|f| f.landing.is_some())
                && f[2].launch.is_some()
                && f[0].launch.is_none())
        );
        // the boards' controller: case B's landing until a BEGIN names another
        let c = Controller::for_cases();
        assert!(c.is_some_and(|c| c.phase() == Phase::Landing));
    }

    #[test]
    fn a_controller_that_began_nothing_begins_the_phase_and_mission_of_its_first_state() {
        // what a controller reset by its watchdog in mid-flight gets: a
        // guidance step's state, not a BEGIN
        let flight = case_flights(&RECEDING).map_or_else(Flight::default, |f| f[3]);
        let landing_only = Flight {
            launch: None,
            landing: flight.landing,
        };
        let fresh = || Controller::with_flights(&[landing_only, flight]);
        let mid_launch = |mission: u8| State {
            flags: mission << state_flags::MISSION_SHIFT,
            ..state(phase_code::LAUNCH)
        };
        let c = fresh();
        assert!(c.is_some());
        let Some(mut c) = c else { return };
        assert_eq!(c.step(&mut Coast, &mid_launch(1)).decision, decision_code::REPLANNED);
        assert_eq!(c.phase(), Phase::Launch);
        assert!(c.mpc().stats.solves > 0);
        // begun: a state of another phase is refused again
        let a = c.step(&mut Coast, &state(phase_code::LANDING));
        assert_eq!(a.decision, decision_code::REFUSED);
        // mission 0 has no launch leg
        let Some(mut c) = fresh() else { return };
        assert_eq!(c.step(&mut Coast, &mid_launch(0)).decision, decision_code::REFUSED);
        assert_eq!(c.mpc().stats.solves, 0);
    }

    #[test]
    fn a_restarted_controller_keeps_the_arrival_the_plant_flies_instead_of_searching() {
        // case E's launch with time-to-go guidance, 20 s into the launch: a
        // state that names the end of the plan flown (and the reserve)
        let flights = case_flights(&cases::Guidance::DEFAULT);
        assert!(flights.is_some());
        let flights = flights.unwrap_or([Flight::default(); MISSIONS]);
        let leg = flights[3].leg(Phase::Launch);
        assert!(leg.is_some_and(|l| l.config.policy == Horizon::TimeToGo && l.mission.model.t_reserve > 0.0));
        let state = State {
            t: 20.0,
            flags: 3 << state_flags::MISSION_SHIFT,
            ..state(phase_code::LAUNCH)
        };
        let (searched, mut resumed) = (Controller::with_flights(&flights), Controller::with_flights(&flights));
        assert!(searched.is_some() && resumed.is_some());
        let Some(mut searched) = searched else { return };
        // without an arrival: the phase begins again, search and all
        let a = searched.step(&mut Coast, &state);
        assert_eq!(a.decision, decision_code::REPLANNED);
        assert_ne!(a.flags & Answer::FLAG_SEARCH, 0);
        assert!(searched.mpc().stats.solves > 2, "{:?}", searched.mpc().stats);
        // with one: two solves (a fresh start) to that arrival
        let resume = State {
            arrival: 70.0,
            flags: state.flags | state_flags::RESERVE,
            ..state
        };
        let a = resumed.as_mut().map(|c| c.step(&mut Coast, &resume));
        assert!(a.is_some_and(|a| a.decision == decision_code::REPLANNED && a.flags & Answer::FLAG_SEARCH == 0));
        let Some(c) = resumed else { return };
        assert_eq!(c.mpc().stats.solves, 2);
        assert_eq!(c.phase(), Phase::Launch);
        assert_eq!(c.mpc().arrival(), Some(70.0));
        assert_eq!(c.mpc().plan().map(|p| p.dt), Some(50.0 / STAGES as f64));
        // the reserve stays released, and every answer says so
        assert_eq!(c.mpc().mission().model.t_reserve, 0.0);
        assert!(a.is_some_and(|a| a.flags & Answer::FLAG_RESERVE != 0));
    }

    #[test]
    fn a_restarted_controller_plans_with_the_cone_the_phase_had_shrunk_to() {
        // case B's landing (mission 0), time-to-go, with the elevation cone
        // of the Monte Carlo campaigns (half the vehicle's elevation, which
        // a search that finds no horizon shrinks): a state 10 s in that
        // names the plan flown and the cone the phase planned with
        let flights = case_flights(&cases::Guidance::DEFAULT);
        assert!(flights.is_some());
        let mut flights = flights.unwrap_or([Flight::default(); MISSIONS]);
        let share = 0.5;
        assert!(flights[0].landing.is_some());
        if let Some(leg) = flights[0].landing.as_mut() {
            leg.mission.limits.glide_slope = 0.0;
            leg.mission.limits.glide_slope_share = share;
        }
        let state = State {
            t: 10.0,
            arrival: 88.0,
            ..state(phase_code::LANDING)
        };
        for (told, planned) in [
            (0.2 * share, 0.2 * share),
            (0.0, 0.0),
            (-1.0, share),
            (2.0 * share, share),
        ] {
            let c = Controller::with_flights(&flights);
            assert!(c.is_some());
            let Some(mut c) = c else { return };
            let a = c.step(
                &mut Coast,
                &State {
                    cone_share: told,
                    ..state
                },
            );
            assert_eq!(a.flags & Answer::FLAG_SEARCH, 0, "resumed, no search");
            // never wider than the leg's; every answer says which it is
            assert_eq!(c.mpc().mission().limits.glide_slope_share, planned, "told {told}");
            assert_eq!(a.cone_share, planned);
        }
    }

    #[test]
    fn a_state_of_another_phase_or_not_finite_is_refused() {
        let leg = case_b_leg();
        assert!(leg.is_some(), "case b has a landing");
        let Some(leg) = leg else { return };
        let mut c = Controller::new(Phase::Landing, leg);
        let mut state = state(phase_code::LAUNCH);
        let a = c.step(&mut Coast, &state);
        assert_eq!(a.decision, decision_code::REFUSED);
        assert_eq!(a.stages, 0);
        assert_eq!(a.status, status_code(Status::InvalidParameters));
        state.phase = phase_code::LANDING;
        state.vz = f64::NAN;
        let a = c.step(&mut Coast, &state);
        assert_eq!(a.decision, decision_code::REFUSED);
        assert_eq!(c.mpc().stats.solves, 0);
    }
}
