//! The controller board's guidance loop without its hardware: a plant
//! [`State`] in, the MPC step of the host simulations ([`Mpc::update`]),
//! a [`link::Plan`] of the next thrust commands out. The Teensy 4.1
//! controller (`firmware/teensy-controller`) wraps it with LPUART6 and the
//! DWT cycle counter; the QEMU controller and the host tests with their
//! own byte streams.
//!
//! The first state starts the phase (for the time-to-go horizon: the
//! arrival-time search); every state after it is one guidance step. A
//! state whose phase is not the controller's, or that is not finite, is
//! answered with a plan of no samples and status `InvalidParameters`: the
//! plant keeps flying its last valid plan.

use generated_solver::ipm::Status;

use crate::flight::Leg;
use crate::guidance::{Decision, Estimate, Mpc, Phase, Planner, Report, STAGES};
use crate::link::{self, PLAN_MAX, State};

/// Phase codes of [`State::phase`], as the boards agree on them.
pub mod phase_code {
    /// Launch.
    pub const LAUNCH: u8 = 0;
    /// Coast to apogee.
    pub const COAST: u8 = 1;
    /// Landing.
    pub const LANDING: u8 = 2;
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

/// One powered phase flown from received states.
pub struct Controller {
    mpc: Mpc,
    leg: Leg,
    phase: Phase,
    started: bool,
}

/// What one [`Controller::step`] did, for the board's log and link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The plan to send (its `cycles` and `state_seq` are the board's to set).
    pub plan: link::Plan,
    /// The solve of this step, if there was one.
    pub report: Option<Report>,
    /// Whether the controller still solves (else it flies its last plan out).
    pub replanning: bool,
}

impl Controller {
    /// A controller for `phase` flown with `leg`.
    pub fn new(phase: Phase, leg: Leg) -> Self {
        Self {
            mpc: Mpc::new(leg.config, leg.mission),
            leg,
            phase,
            started: false,
        }
    }

    /// The MPC (statistics, the current plan).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }

    /// One guidance step from `state`: starts the phase on the first call,
    /// then solves as [`Mpc::update`] does and answers with the plan's next
    /// [`PLAN_MAX`] stages (thrust = planned acceleration × planned mass).
    pub fn step<P: Planner>(&mut self, planner: &mut P, state: &State) -> Step {
        let finite = [state.t, state.x, state.z, state.vx, state.vz, state.mass]
            .iter()
            .all(|v| v.is_finite());
        if !finite || state.phase != code_of(self.phase) || state.mass <= 0.0 {
            return Step {
                plan: empty_plan(state.t, Status::InvalidParameters, 0),
                report: None,
                replanning: self.mpc.replanning(),
            };
        }
        let est = Estimate {
            r: [state.x, state.z],
            v: [state.vx, state.vz],
            m: state.mass,
        };
        if !self.started {
            self.started = true;
            let _ = self
                .mpc
                .begin(planner, self.phase, self.leg.config, self.leg.mission, state.t, &est);
        }
        let report = match self.mpc.update(planner, state.t, &est) {
            Decision::Replanned { report, .. }
            | Decision::KeptLastPlan { report, .. }
            | Decision::NoPlan { report, .. }
            | Decision::Retimed { report, .. } => Some(report),
            Decision::Holding => None,
        };
        let (status, iterations) = report.map_or((Status::Solved, 0), |r| (r.status, r.iterations));
        Step {
            plan: self.window(state.t, status, iterations),
            report,
            replanning: self.mpc.replanning(),
        }
    }

    /// The current plan's stages from the one flown at `t`, at most
    /// [`PLAN_MAX`]; none without a plan.
    fn window(&self, t: f64, status: Status, iterations: u32) -> link::Plan {
        let iterations = u16::try_from(iterations).unwrap_or(u16::MAX);
        let Some(plan) = self.mpc.plan() else {
            return empty_plan(t, status, iterations);
        };
        let first = plan.stage_at(t).unwrap_or(STAGES);
        let mut thrust = [[0.0; 2]; PLAN_MAX];
        let mut len = 0;
        for (k, slot) in (first..STAGES).zip(thrust.iter_mut()) {
            let (Some(a), Some(&m)) = (plan.accel.get(k), plan.mass.get(k)) else {
                break;
            };
            *slot = [a[0] * m, a[1] * m];
            len += 1;
        }
        let t0 = plan.t0 + first as f64 * plan.dt;
        let samples = thrust.get(..len).unwrap_or(&[]);
        match link::Plan::new(t0, plan.dt, samples) {
            Ok(mut p) => {
                p.status = status_code(status);
                p.iterations = iterations;
                p
            }
            Err(_) => empty_plan(t, Status::NumericalError, iterations),
        }
    }
}

/// A plan without samples: the plant keeps its last valid one.
fn empty_plan(t: f64, status: Status, iterations: u16) -> link::Plan {
    let t0 = if t.is_finite() { t } else { 0.0 };
    match link::Plan::new(t0, 1.0, &[]) {
        Ok(mut p) => {
            p.status = status_code(status);
            p.iterations = iterations;
            p
        }
        // unreachable with a finite t0 and dt = 1
        Err(_) => link::Plan::EMPTY,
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

    fn case_b_leg() -> Option<Leg> {
        let guidance = cases::Guidance {
            policy: Horizon::Receding,
            period: 1.0,
            throttle: 0.95,
            drag: false,
        };
        cases::find("b").and_then(|c| c.scenario(&guidance, true).landing)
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
        }
    }

    #[test]
    fn a_state_gets_the_plans_next_stages_as_thrust() {
        let leg = case_b_leg();
        assert!(leg.is_some(), "case b has a landing");
        let Some(leg) = leg else { return };
        let mut c = Controller::new(Phase::Landing, leg);
        let state = state(phase_code::LANDING);
        let step = c.step(&mut Coast, &state);
        assert_eq!(step.report.map(|r| r.iterations), Some(7));
        assert_eq!(step.plan.thrust().len(), PLAN_MAX);
        assert_eq!(step.plan.thrust().first(), Some(&[0.0, 30_000.0]));
        assert_eq!(step.plan.iterations, 7);
        assert_eq!(step.plan.status, status_code(Status::Solved));
    }

    #[test]
    fn a_state_of_another_phase_or_not_finite_is_refused() {
        let leg = case_b_leg();
        assert!(leg.is_some(), "case b has a landing");
        let Some(leg) = leg else { return };
        let mut c = Controller::new(Phase::Landing, leg);
        let mut state = state(phase_code::LAUNCH);
        let step = c.step(&mut Coast, &state);
        assert!(step.report.is_none());
        assert!(step.plan.thrust().is_empty());
        assert_eq!(step.plan.status, status_code(Status::InvalidParameters));
        state.phase = phase_code::LANDING;
        state.vz = f64::NAN;
        let step = c.step(&mut Coast, &state);
        assert!(step.plan.thrust().is_empty());
        assert_eq!(c.mpc().stats.solves, 0);
    }
}
