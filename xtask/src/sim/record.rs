//! A flight log that keeps everything, for CSV files, summaries and plots.

use firmware::flight::FlightLog;
use firmware::guidance::{Burn, Decision, Phase, Plan, Search};
use firmware::plant::State2;

/// One plant step.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Flight time, s.
    pub t: f64,
    /// Phase.
    pub phase: Phase,
    /// State after the step.
    pub state: State2,
    /// Thrust force applied over the step, N.
    pub thrust: [f64; 2],
}

/// A guidance step that did not replan.
#[derive(Clone, Debug)]
pub struct Note {
    /// Flight time, s.
    pub t: f64,
    /// What happened, for a person.
    pub text: String,
}

/// A plan the guidance flew, measured by [`Plan::burn`].
#[derive(Clone, Copy, Debug)]
pub struct PlanBurn {
    /// Flight time the plan was made at, s.
    pub t: f64,
    /// Phase.
    pub phase: Phase,
    /// Over the guidance period it was flown for (until the next step).
    pub flown: Burn,
    /// Over the whole plan.
    pub whole: Burn,
}

/// A log that keeps only the landing plans' [`Burn`] over the periods they
/// were flown for (what a campaign records of each run).
#[derive(Clone, Copy, Debug, Default)]
pub struct BurnTally {
    /// Specific impulse the plans are measured with, s.
    pub isp: f64,
    /// Guidance period, s.
    pub period: f64,
    /// Sum over the flown landing plans.
    pub flown: Burn,
}

impl FlightLog for BurnTally {
    fn plan(&mut self, t: f64, phase: Phase, plan: &Plan) {
        if phase == Phase::Landing {
            let b = plan.burn(self.isp, t + self.period);
            self.flown.burned += b.burned;
            self.flown.unthrusted += b.unthrusted;
        }
    }
}

/// Everything a flight logged.
#[derive(Default)]
pub struct Recorder {
    /// Specific impulse the plans are measured with, s.
    pub isp: f64,
    /// Guidance period, s.
    pub period: f64,
    /// The plans flown.
    pub plans: Vec<PlanBurn>,
    /// Plant steps.
    pub samples: Vec<Sample>,
    /// Failed solves and phase changes, in words.
    pub notes: Vec<Note>,
    /// Time-to-go searches, by phase.
    pub searches: Vec<(Phase, Search)>,
    holding_noted: bool,
}

impl Recorder {
    /// An empty log measuring plans with specific impulse `isp` (s), flown
    /// for one guidance `period` (s) each.
    pub fn new(isp: f64, period: f64) -> Self {
        Self {
            isp,
            period,
            ..Self::default()
        }
    }
}

impl FlightLog for Recorder {
    fn sample(&mut self, t: f64, phase: Phase, state: &State2, thrust: [f64; 2]) {
        self.samples.push(Sample {
            t,
            phase,
            state: *state,
            thrust,
        });
    }

    fn decision(&mut self, t: f64, phase: Phase, decision: &Decision) {
        let text = match decision {
            Decision::Replanned { .. } => {
                self.holding_noted = false;
                return;
            }
            Decision::Retimed {
                horizon,
                report,
                failed,
            } => format!(
                "{}: the arrival time became infeasible ({:?}): new arrival time, horizon {horizon:.2} s ({} it)",
                phase.name(),
                failed.status,
                report.iterations
            ),
            Decision::KeptLastPlan { horizon, report } => format!(
                "{}: solve with horizon {horizon:.2} s failed ({:?}, {} it): flying the last feasible plan",
                phase.name(),
                report.status,
                report.iterations
            ),
            Decision::NoPlan { horizon, report } => format!(
                "{}: solve with horizon {horizon:.2} s failed ({:?}, {} it) and there is no plan: engine off",
                phase.name(),
                report.status,
                report.iterations
            ),
            Decision::Holding => {
                if self.holding_noted {
                    return;
                }
                self.holding_noted = true;
                format!(
                    "{}: horizon below the guidance period: flying the last plan to its end",
                    phase.name()
                )
            }
        };
        self.notes.push(Note { t, text });
    }

    fn plan(&mut self, t: f64, phase: Phase, plan: &Plan) {
        self.plans.push(PlanBurn {
            t,
            phase,
            flown: plan.burn(self.isp, t + self.period),
            whole: plan.burn(self.isp, f64::INFINITY),
        });
    }

    fn phase(&mut self, t: f64, phase: Phase, state: &State2, search: Option<&Search>) {
        self.holding_noted = false;
        let mut text = format!(
            "{} begins at x {:.1} m, z {:.1} m, v ({:.2}, {:.2}) m/s, m {:.0} kg",
            phase.name(),
            state.x,
            state.z,
            state.vx,
            state.vz,
            state.m
        );
        if let Some(s) = search {
            text.push_str(&format!(
                "; optimal time to go {:.2} s ({:.0} kg of propellant, {} solves)",
                s.horizon, s.propellant, s.solves
            ));
            if s.reserve {
                text.push_str("; infeasible within the thrust margin: planning with the engine's full thrust");
            }
            self.searches.push((phase, *s));
        }
        self.notes.push(Note { t, text });
    }

    fn terminal_descent(&mut self, t: f64, state: &State2) {
        let text = format!(
            "last plan flown, {:.3} m above the ground at v ({:.3}, {:.3}) m/s: terminal descent at {} m/s",
            state.z,
            state.vx,
            state.vz,
            firmware::flight::TERMINAL_RATE
        );
        self.notes.push(Note { t, text });
    }
}
