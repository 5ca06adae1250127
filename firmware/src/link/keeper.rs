//! The simulation board's hold on the last valid plan.
//!
//! Only accepted plans ([`Receiver`](super::Receiver) output: intact, new,
//! finite) reach the keeper. When plans stop arriving or arrive corrupted the
//! plant keeps flying the last valid one; the keeper says how old it is and
//! whether its window has run out, so the caller can decide what to do past
//! the end.

use super::message::Plan;

/// Where a commanded thrust acceleration came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// A sample of the plan covering the time asked for.
    InPlan,
    /// Before the plan's first sample: its first sample.
    BeforeStart,
    /// After the plan's window: its last sample, held.
    PastEnd,
    /// No plan yet (or an empty one): zero thrust.
    NoPlan,
}

/// A thrust-acceleration command with its provenance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Thrust acceleration (x, z), m/s²: the plant multiplies it by its mass.
    pub accel: [f64; 2],
    /// Where it came from.
    pub hold: Hold,
}

/// The last valid plan and when it arrived.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanKeeper {
    plan: Option<Plan>,
    received_us: u64,
    max_age_us: u64,
    plans: u32,
}

impl PlanKeeper {
    /// A keeper that calls a plan stale `max_age_us` after it arrived.
    pub const fn new(max_age_us: u64) -> Self {
        PlanKeeper {
            plan: None,
            received_us: 0,
            max_age_us,
            plans: 0,
        }
    }

    /// Takes a newly accepted plan received at `now_us`.
    pub fn offer(&mut self, plan: Plan, now_us: u64) {
        self.plan = Some(plan);
        self.received_us = now_us;
        self.plans = self.plans.saturating_add(1);
    }

    /// The plan being flown.
    pub const fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// Plans taken so far.
    pub const fn plans(&self) -> u32 {
        self.plans
    }

    /// Time since the current plan arrived (`None` without a plan).
    pub fn age_us(&self, now_us: u64) -> Option<u64> {
        self.plan.map(|_| now_us.saturating_sub(self.received_us))
    }

    /// No plan, or the plan is older than the maximum age.
    pub fn is_stale(&self, now_us: u64) -> bool {
        self.age_us(now_us).is_none_or(|age| age > self.max_age_us)
    }

    /// The thrust acceleration to fly at simulation time `t`.
    pub fn command(&self, t: f64) -> Command {
        let Some(plan) = self.plan.as_ref() else {
            return Command {
                accel: [0.0; 2],
                hold: Hold::NoPlan,
            };
        };
        let samples = plan.accel();
        let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
            return Command {
                accel: [0.0; 2],
                hold: Hold::NoPlan,
            };
        };
        if let Some(accel) = plan.accel_at(t) {
            Command {
                accel,
                hold: Hold::InPlan,
            }
        } else if t < plan.t0 {
            Command {
                accel: *first,
                hold: Hold::BeforeStart,
            }
        } else {
            // Past the end, or a NaN time: hold the last sample.
            Command {
                accel: *last,
                hold: Hold::PastEnd,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(t0: f64, samples: &[[f64; 2]]) -> Option<Plan> {
        Plan::new(t0, 0.5, samples).ok()
    }

    #[test]
    fn flies_the_last_valid_plan_and_ages_it() {
        let mut k = PlanKeeper::new(1_000);
        assert_eq!(
            k.command(0.0),
            Command {
                accel: [0.0; 2],
                hold: Hold::NoPlan
            }
        );
        assert!(k.is_stale(0));
        assert_eq!(k.age_us(5), None);
        let p = plan(10.0, &[[1.0, 2.0], [3.0, 4.0]]);
        assert!(p.is_some());
        let Some(p) = p else { return };
        k.offer(p, 500);
        assert_eq!(
            k.command(10.2),
            Command {
                accel: [1.0, 2.0],
                hold: Hold::InPlan
            }
        );
        assert_eq!(
            k.command(10.5),
            Command {
                accel: [3.0, 4.0],
                hold: Hold::InPlan
            }
        );
        assert_eq!(
            k.command(9.0),
            Command {
                accel: [1.0, 2.0],
                hold: Hold::BeforeStart
            }
        );
        assert_eq!(
            k.command(11.0),
            Command {
                accel: [3.0, 4.0],
                hold: Hold::PastEnd
            }
        );
        assert_eq!(k.command(f64::NAN).hold, Hold::PastEnd);
        assert_eq!(k.age_us(1_200), Some(700));
        assert!(!k.is_stale(1_500));
        assert!(k.is_stale(1_501));
        assert_eq!(k.plans(), 1);
    }

    #[test]
    fn an_empty_plan_commands_nothing() {
        let mut k = PlanKeeper::new(1_000);
        let p = plan(0.0, &[]);
        assert!(p.is_some());
        let Some(p) = p else { return };
        k.offer(p, 0);
        assert_eq!(k.command(0.0).hold, Hold::NoPlan);
    }
}
