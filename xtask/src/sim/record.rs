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

/// A plan is counted lossy above this share of its propellant burned
/// beyond its thrust.
pub const LOSSY_SHARE: f64 = 0.01;

/// How lossless the convexification of the flown landing plans was: the
/// propellant they burn beyond their thrust (σ > |u|, [`Plan::burn`]). The
/// plant burns propellant for thrust only, so where a flown plan does this
/// the vehicle ends up heavier than planned.
#[derive(Clone, Copy, Debug, Default)]
pub struct Relaxation {
    /// Plans flown.
    pub plans: usize,
    /// Of them, plans burning more than [`LOSSY_SHARE`] of their propellant
    /// beyond their thrust.
    pub lossy: usize,
    /// Over the periods the plans were flown for (until the next step).
    pub flown: Burn,
    /// The plan with the most propellant burned beyond its thrust: its time
    /// and its whole [`Burn`].
    pub worst: Option<(f64, Burn)>,
}

impl Relaxation {
    /// Counts `plan`, made at `t` and flown for one guidance `period` (s),
    /// measured with specific impulse `isp` (s).
    pub fn add(&mut self, t: f64, plan: &Plan, isp: f64, period: f64) {
        let flown = plan.burn(isp, t + period);
        let whole = plan.burn(isp, f64::INFINITY);
        self.plans += 1;
        if whole.unthrusted > LOSSY_SHARE * whole.burned {
            self.lossy += 1;
        }
        self.flown.burned += flown.burned;
        self.flown.unthrusted += flown.unthrusted;
        if self.worst.is_none_or(|(_, w)| whole.unthrusted > w.unthrusted) {
            self.worst = Some((t, whole));
        }
    }

    /// The summary's `Convexification:` line.
    pub fn line(&self) -> String {
        let f = self.flown;
        let share = if f.burned > 0.0 {
            100.0 * f.unthrusted / f.burned
        } else {
            0.0
        };
        let mut s = format!(
            "Convexification: {} of {} landing plans burn over {:.0} % of their propellant beyond their thrust (σ > |u|: the relaxation is not lossless there); over the periods flown the plans burned {:.0} kg, {:.0} kg of it ({share:.1} %) beyond the thrust",
            self.lossy,
            self.plans,
            100.0 * LOSSY_SHARE,
            f.burned,
            f.unthrusted,
        );
        if let Some((t, w)) = self.worst {
            s.push_str(&format!(
                "; the worst plan (t = {t:.0} s) {:.0} of its {:.0} kg",
                w.unthrusted, w.burned
            ));
        }
        s.push('.');
        s
    }
}

/// A log that keeps only the landing plans' [`Relaxation`] (what a campaign
/// records of each run, and part of the [`Recorder`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct BurnTally {
    /// Specific impulse the plans are measured with, s.
    pub isp: f64,
    /// Guidance period, s.
    pub period: f64,
    /// The landing plans flown.
    pub relaxation: Relaxation,
}

impl BurnTally {
    /// An empty tally for plans measured with specific impulse `isp` (s),
    /// flown for one guidance `period` (s) each.
    pub fn new(isp: f64, period: f64) -> Self {
        Self {
            isp,
            period,
            relaxation: Relaxation::default(),
        }
    }

    /// Counts a landing plan made at `t`.
    pub fn add(&mut self, t: f64, plan: &Plan) {
        self.relaxation.add(t, plan, self.isp, self.period);
    }
}

impl FlightLog for BurnTally {
    fn plan(&mut self, t: f64, phase: Phase, plan: &Plan) {
        if phase == Phase::Landing {
            self.add(t, plan);
        }
    }
}

/// Everything a flight logged.
#[derive(Default)]
pub struct Recorder {
    /// The landing plans flown.
    pub tally: BurnTally,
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
            tally: BurnTally::new(isp, period),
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
        self.tally.plan(t, phase, plan);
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
            if s.coast > 0.0 {
                text.push_str(&format!(
                    "; free ignition: engines off for the first {:.2} s of it",
                    s.coast
                ));
            }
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
