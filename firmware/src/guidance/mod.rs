//! Guidance: model-predictive control over the generated solvers.
//!
//! Once per guidance period the [`Mpc`] builds a [`Problem`] from the
//! current state (phase, horizon from the [`Horizon`] policy, target,
//! model), hands it to a [`Planner`] — the generated solvers here
//! ([`Generated`]), clarabel on the host — and flies the newest [`Plan`]
//! between solves: thrust acceleration held over each step. When a solve
//! fails it keeps the last feasible plan and says so ([`Decision`]).

mod horizon;
mod ignition;
mod mpc;
mod plan;
mod planner;
mod problem;

pub use horizon::{Horizon, TpufSchedule, minimise};
pub use ignition::{Ignition, coasted, fall_time};
pub use mpc::{Config, Decision, Estimate, Flown, Mission, Mpc, Search, Stats};
pub use plan::{Burn, Plan};
pub use planner::{
    Generated, GeneratedLanding, GeneratedLandingF32, GeneratedLaunch, GeneratedLimits, Planner, Report,
};
pub use problem::{Limits, Model, Phase, Problem, STAGES, Target};
