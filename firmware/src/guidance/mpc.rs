//! The model-predictive controller: once per guidance period it picks the
//! horizon, solves from the current state, and keeps flying the last
//! feasible plan when a solve fails.

use super::horizon::{Horizon, TpufSchedule, minimise};
use super::ignition::{Ignition, coasted, fall_time};
use super::plan::Plan;
use super::planner::{Planner, Report};
use super::problem::{Limits, Model, Phase, Problem, STAGES, Target};

/// Free ignition: a guidance step this close before the ignition instant
/// (s) lights the engine now instead of planning a coast to it.
const IGNITION_SLACK: f64 = 1e-6;

/// The state the guidance sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Position (x, z), m.
    pub r: [f64; 2],
    /// Velocity, m/s.
    pub v: [f64; 2],
    /// Mass, kg.
    pub m: f64,
}

/// How the controller runs a phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Horizon policy.
    pub policy: Horizon,
    /// Receding and TPUF: the horizon `t_h`, s. Time to go: the upper end of
    /// the search for the arrival time.
    pub horizon: f64,
    /// TPUF: the window `t_sim_max` of the phase, s.
    pub max_time: f64,
    /// Guidance period (one solve per period), s.
    pub period: f64,
    /// Below this horizon the controller stops solving and flies the last
    /// plan to its end, s.
    pub min_horizon: f64,
    /// Time to go: the lower end of the arrival-time search, s.
    pub search_min: f64,
    /// Time to go: grid points of the coarse search.
    pub search_grid: usize,
    /// Time to go: tolerance of the golden-section refinement, s.
    pub search_tol: f64,
    /// Time to go: when the arrival time becomes infeasible, the first
    /// delay tried is this share of the horizon (at most 1 s), then
    /// doubled up to 32 times.
    pub retime_share: f64,
    /// TPUF: after this many failed solves in a row the controller falls
    /// back to time to go for the rest of the phase (0: never). The
    /// schedule can shrink the horizon below what the vehicle can still
    /// fly, or keep it above what it can hover, and then the last plan
    /// grows stale while every later solve fails too.
    pub tpuf_fallback: u32,
    /// Landing with time to go: light the engine at the start of the phase,
    /// or search the propellant-optimal ignition instant and coast until
    /// then ([`Ignition`]).
    pub ignition: Ignition,
}

impl Config {
    /// The thesis's configuration (table 5.6) for a phase with horizon
    /// `t_h` and window `t_sim_max`: one solve per second, TPUF 0.2.
    pub fn thesis(horizon: f64, max_time: f64) -> Self {
        Self {
            policy: Horizon::Tpuf(0.2),
            horizon,
            max_time,
            period: 1.0,
            min_horizon: 1.0,
            search_min: 5.0,
            search_grid: 12,
            search_tol: 0.05,
            retime_share: 0.05,
            tpuf_fallback: 2,
            ignition: Ignition::Now,
        }
    }
}

/// What a phase flies to, and with what model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mission {
    /// Target of the phase.
    pub target: Target,
    /// The guidance model of vehicle and planet.
    pub model: Model,
    /// Phase constraints.
    pub limits: Limits,
}

/// What [`Mpc::update`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decision {
    /// Solved; the new plan is flown.
    Replanned {
        /// Horizon of the solve, s.
        horizon: f64,
        /// The solve.
        report: Report,
    },
    /// The solve failed; the last feasible plan is flown.
    KeptLastPlan {
        /// Horizon of the solve, s.
        horizon: f64,
        /// The failed solve.
        report: Report,
    },
    /// The solve failed and there is no plan: engine off.
    NoPlan {
        /// Horizon of the solve, s.
        horizon: f64,
        /// The failed solve.
        report: Report,
    },
    /// Time to go: the arrival time was infeasible and was moved; the new
    /// plan is flown. Also the decreasing horizon's fallback to time to go
    /// (after [`Config::tpuf_fallback`] failed solves in a row).
    Retimed {
        /// The new horizon, s.
        horizon: f64,
        /// The solve with it.
        report: Report,
        /// The solve that failed at the old arrival time.
        failed: Report,
    },
    /// The horizon is below [`Config::min_horizon`]: the last plan is flown
    /// to its end without solving.
    Holding,
}

/// What the plant flies, as it tells a controller that lost the phase
/// (a reset): [`Mpc::resume`] picks the phase up from it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flown {
    /// The start of the plan flown, s: a free ignition's instant while the
    /// engines are still off.
    pub start: f64,
    /// The end of the plan flown, s: the time-to-go policy's arrival.
    pub arrival: f64,
    /// The phase released its thrust reserve.
    pub reserve: bool,
    /// The elevation cone's share the phase planned with (a search that
    /// found no horizon shrinks it); negative when not known. A share
    /// wider than the mission's is ignored.
    pub cone_share: f64,
}

/// Outcome of the time-to-go search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Search {
    /// Optimal time to the target, s.
    pub horizon: f64,
    /// Propellant of that plan, kg.
    pub propellant: f64,
    /// Solves spent.
    pub solves: u32,
    /// True if only the thrust reserve made a plan possible: the phase
    /// plans with [`Model::t_reserve`] released from then on.
    pub reserve: bool,
    /// Free ignition: the engines-off coast before the engine lights, s
    /// (included in `horizon`; 0 when it lights at once).
    pub coast: f64,
}

/// Counters over a flight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Solves (searches included).
    pub solves: u32,
    /// Solves that gave no usable plan.
    pub failures: u32,
    /// Most iterations of one solve.
    pub max_iterations: u32,
    /// Iterations over all solves.
    pub iterations: u64,
}

/// One of the [`Mpc`]'s plans.
#[derive(Clone, Copy)]
enum Slot {
    /// The plan flown.
    Plan,
    /// Where a solve writes its plan.
    Scratch,
}

/// The controller.
#[derive(Clone, Debug)]
pub struct Mpc {
    /// Configuration.
    pub config: Config,
    phase: Phase,
    mission: Mission,
    tpuf: TpufSchedule,
    arrival: f64,
    plan: Plan,
    /// Where a solve writes its plan ([`solve_fresh`](Self::solve_fresh)'s
    /// answer), copied into `plan` when it is usable. The plans live here,
    /// not on the stack: a plan is thousands of f64, and the controller
    /// boards' stacks are measured. Two are enough: a [`Planner`] writes a
    /// plan only when its report is usable, so a solve about `scratch`
    /// into `scratch` that fails leaves the plan it started from.
    scratch: Plan,
    have_plan: bool,
    /// The phase plans with the thrust reserve released (the search
    /// needed it, or the plant said so at a [`resume`](Self::resume)).
    reserve_released: bool,
    /// The arrival-time search's best solve at the start of a phase, its
    /// plan kept in `plan` (not yet flown): (t, horizon, report), for the
    /// phase's first `update`, which would solve that same problem again.
    searched: Option<(f64, f64, Report)>,
    replanning: bool,
    failures_in_row: u32,
    /// Free ignition: the instant the engine lights, when the ignition
    /// search delayed it past the start of the phase.
    ignition: Option<f64>,
    /// Counters.
    pub stats: Stats,
}

impl Mpc {
    /// A controller with no phase begun.
    pub fn new(config: Config, mission: Mission) -> Self {
        Self {
            config,
            phase: Phase::Coast,
            mission,
            tpuf: TpufSchedule::new(0.2, 0.0, config.horizon, config.max_time),
            arrival: 0.0,
            plan: Plan::EMPTY,
            scratch: Plan::EMPTY,
            have_plan: false,
            reserve_released: false,
            searched: None,
            replanning: false,
            failures_in_row: 0,
            ignition: None,
            stats: Stats::default(),
        }
    }

    /// The phase being flown.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The plan being flown, if any.
    pub fn plan(&self) -> Option<&Plan> {
        self.have_plan.then_some(&self.plan)
    }

    /// The mission flown: the phase's, with the thrust reserve released
    /// (`model.t_reserve` 0, added to `model.t_max`) and the elevation cone
    /// shrunk when the search needed them.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Whether the phase plans with the thrust reserve released (for the
    /// rest of the phase, once a search needed it).
    pub fn reserve_released(&self) -> bool {
        self.reserve_released
    }

    /// Time-to-go policy: the arrival time, s.
    pub fn arrival(&self) -> Option<f64> {
        matches!(self.config.policy, Horizon::TimeToGo).then_some(self.arrival)
    }

    /// Free ignition: the instant the engine lights, when the search put it
    /// after the start of the phase (before it the plan is engines off).
    pub fn ignition(&self) -> Option<f64> {
        self.ignition
    }

    /// Commanded thrust acceleration at `t` (zero without a plan, or past
    /// its end).
    pub fn accel(&self, t: f64) -> [f64; 2] {
        if self.have_plan {
            self.plan.accel_at(t)
        } else {
            [0.0; 2]
        }
    }

    /// Starts `phase` at `t` with new `config` and `mission`, forgetting the
    /// last plan. For the time-to-go policy this runs the arrival-time search
    /// from `est` and returns it (`None` also when no horizon is feasible:
    /// the controller then solves with the longest one and reports failure).
    pub fn begin<P: Planner>(
        &mut self,
        planner: &mut P,
        phase: Phase,
        config: Config,
        mission: Mission,
        t: f64,
        est: &Estimate,
    ) -> Option<Search> {
        self.start(phase, config, mission, t);
        if phase == Phase::Coast || config.policy != Horizon::TimeToGo {
            return None;
        }
        if phase == Phase::Landing && config.ignition == Ignition::Free {
            return self.ignition_search(planner, t, est);
        }
        self.search(planner, t, est, true)
    }

    /// Picks `phase` up at `t` after the controller lost it (a reset in
    /// mid-flight), from the plant's word of what it flies (`flown`): the
    /// span of its plan, and whether the phase had released the thrust
    /// reserve. Like [`begin`](Self::begin) without the search: the
    /// time-to-go policy keeps the plan's arrival, a free ignition still
    /// ahead (the plan starts after `t`) keeps its instant, and the next
    /// [`update`](Self::update) solves fresh to them, with the usual
    /// retiming (and a search) if that is infeasible. Returns false,
    /// changing nothing, when there is nothing to resume (a coast, a fixed
    /// horizon, an arrival not after `t`): [`begin`](Self::begin) the phase
    /// then. The elevation cone is the one the phase planned with
    /// (`flown.cone_share`), when that is known and not wider than the
    /// mission's.
    pub fn resume(&mut self, phase: Phase, config: Config, mission: Mission, t: f64, flown: &Flown) -> bool {
        // NaN is no time either
        let after = |s: f64| s.partial_cmp(&t) == Some(core::cmp::Ordering::Greater);
        if phase == Phase::Coast || config.policy != Horizon::TimeToGo || !after(flown.arrival) {
            return false;
        }
        self.start(phase, config, mission, t);
        self.arrival = flown.arrival;
        if phase == Phase::Landing && config.ignition == Ignition::Free && after(flown.start) {
            self.ignition = Some(flown.start);
        }
        if flown.reserve {
            self.release_reserve();
        }
        // a share of the cone, never a wider one (NaN: none)
        let cone = &mut self.mission.limits.glide_slope_share;
        if (0.0..*cone).contains(&flown.cone_share) {
            *cone = flown.cone_share;
        }
        true
    }

    /// What [`begin`](Self::begin) and [`resume`](Self::resume) share:
    /// `phase` from `t` with `config` and `mission`, no plan.
    fn start(&mut self, phase: Phase, config: Config, mission: Mission, t: f64) {
        self.config = config;
        self.phase = phase;
        self.mission = mission;
        self.have_plan = false;
        self.reserve_released = false;
        self.searched = None;
        self.replanning = phase != Phase::Coast;
        self.failures_in_row = 0;
        self.ignition = None;
        let factor = match config.policy {
            Horizon::Tpuf(f) => f,
            _ => 1.0,
        };
        self.tpuf = TpufSchedule::new(factor, t, config.horizon, config.max_time);
        self.arrival = t + config.horizon;
    }

    /// Plans with the thrust reserve released for the rest of the phase.
    fn release_reserve(&mut self) {
        let model = &mut self.mission.model;
        model.t_max += model.t_reserve;
        model.t_reserve = 0.0;
        self.reserve_released = true;
    }

    /// Free ignition: minimises the propellant over the engines-off coast
    /// `c` before the engine lights, each `c` scored by the arrival-time
    /// search from the predicted coasted state, without the fallbacks that
    /// spend the planning margins (a delay that needs them is infeasible).
    /// Then searches again at the best delay, which sets the arrival time
    /// and keeps the first plan. No feasible delay: the engine lights now.
    fn ignition_search<P: Planner>(&mut self, planner: &mut P, t: f64, est: &Estimate) -> Option<Search> {
        let before = self.stats.solves;
        let model = self.mission.model;
        let longest = fall_time(model.g, est, self.mission.target.r[1]).min(self.config.horizon);
        let (grid, tol) = (self.config.search_grid, self.config.search_tol);
        let found = if longest > tol {
            minimise(0.0, longest, grid, tol, |c| {
                let s = self.search(planner, t + c, &coasted(&model, est, c), false)?;
                Some(s.propellant)
            })
        } else {
            None
        };
        let coast = match found {
            Some((c, _)) if c > 0.0 => c,
            _ => 0.0,
        };
        let search = match self.search(planner, t + coast, &coasted(&model, est, coast), true) {
            Some(s) if coast > 0.0 => {
                self.ignition = Some(t + coast);
                Some(Search {
                    horizon: coast + s.horizon,
                    coast,
                    ..s
                })
            }
            // lights now: the search from the start of the phase
            None if coast > 0.0 => self.search(planner, t, est, true),
            s => s,
        };
        search.map(|s| Search {
            solves: self.stats.solves - before,
            ..s
        })
    }

    /// The time-to-go search from `est` at `t`: sets the arrival time.
    /// Without a plan (at the start of a phase) it also keeps its best
    /// solve's plan and report for the first [`update`](Self::update).
    /// With `fallbacks`, when no horizon is feasible it releases the thrust
    /// reserve, then shrinks the elevation cone, for the rest of the phase.
    fn search<P: Planner>(&mut self, planner: &mut P, t: f64, est: &Estimate, fallbacks: bool) -> Option<Search> {
        let before = self.stats.solves;
        let (lo, hi) = (self.config.search_min, self.config.horizon.max(self.config.search_min));
        let keep = !self.have_plan;
        // (horizon, propellant, report) of the best solve so far, its plan
        // in `plan`
        let mut best: Option<(f64, f64, Report)> = None;
        let mut search = |mpc: &mut Self, best: &mut Option<(f64, f64, Report)>| {
            *best = None;
            let found = minimise(lo, hi, mpc.config.search_grid, mpc.config.search_tol, |tf| {
                let report = mpc.solve_fresh(planner, t, est, tf).ok()?;
                let used = est.m - mpc.scratch.mass[STAGES];
                if keep && best.is_none_or(|(_, b, _)| used < b) {
                    mpc.plan = mpc.scratch;
                    *best = Some((tf, used, report));
                }
                Some(used)
            });
            // the plan kept is the search's answer only if it is the point
            // the search returns
            if best
                .zip(found)
                .is_some_and(|((tf, used, _), (h, p))| (tf, used) != (h, p))
            {
                *best = None;
            }
            found
        };
        let mut found = search(self, &mut best);
        let (mission, released) = (self.mission, self.reserve_released);
        if found.is_none() && fallbacks && mission.model.t_reserve > 0.0 {
            // No plan within the margin: release the reserve for the rest
            // of the phase (the engine has it; the margin was for tracking).
            self.release_reserve();
            found = search(self, &mut best);
        }
        // Nor within the elevation cone: a fifth of it, a 25th, then without it
        // (z ≥ 0 at the nodes only).
        for shrink in [0.2, 0.04, 0.0] {
            if found.is_some() || !fallbacks || mission.limits.glide_slope_share <= 0.0 {
                break;
            }
            self.mission.limits.glide_slope_share = shrink * mission.limits.glide_slope_share;
            found = search(self, &mut best);
        }
        if found.is_none() {
            (self.mission, self.reserve_released) = (mission, released);
        }
        let reserve = self.reserve_released && !released;
        let solves = self.stats.solves - before;
        let (horizon, propellant) = found?;
        self.arrival = t + horizon;
        if keep {
            self.searched = best.map(|(h, _, report)| (t, h, report));
        }
        Some(Search {
            horizon,
            propellant,
            solves,
            reserve,
            coast: 0.0,
        })
    }

    /// The problem from `est` at `t` with `horizon`, linearised about
    /// `reference` (tangent masses, and the aerodynamics predicted along
    /// it when the model has them), or in vacuum about the least-mass
    /// profile without one.
    // never inlined: the reference's masses and aerodynamics are
    // temporaries of this frame, gone before the solve
    #[inline(never)]
    fn problem(&self, est: &Estimate, t: f64, horizon: f64, reference: Option<&Plan>) -> Problem {
        let dt = horizon / STAGES as f64;
        let (m_ref, a_ext) = match reference {
            Some(p) => (
                p.reference_masses(t, dt),
                match &self.mission.model.drag {
                    Some(d) => p.predicted_aero(d, t, dt),
                    None => [[0.0; 2]; STAGES],
                },
            ),
            None => ([0.0; STAGES], [[0.0; 2]; STAGES]),
        };
        Problem {
            phase: self.phase,
            r0: est.r,
            v0: est.v,
            m0: est.m,
            horizon,
            target: self.mission.target,
            model: self.mission.model,
            limits: self.mission.limits,
            m_ref,
            a_ext,
        }
    }

    fn count(&mut self, report: &Report) {
        self.stats.solves += 1;
        self.stats.iterations += u64::from(report.iterations);
        self.stats.max_iterations = self.stats.max_iterations.max(report.iterations);
        if !report.usable() {
            self.stats.failures += 1;
        }
    }

    /// Solves without a previous plan: first with the least-mass tangent
    /// profile in vacuum, then again about that answer: its masses (which
    /// restores lossless convexification, see `spec/landing_n150.toml`) and
    /// the aerodynamics along it (one step of successive approximation). `Ok` with
    /// the last usable report, `scratch` holding its plan; `Err` with the failed
    /// first solve.
    fn solve_fresh<P: Planner>(
        &mut self,
        planner: &mut P,
        t: f64,
        est: &Estimate,
        horizon: f64,
    ) -> Result<Report, Report> {
        let first = self.solve_into(planner, t, est, horizon, None, Slot::Scratch);
        if !first.usable() {
            return Err(first);
        }
        // its problem is made before the solve, so the solve may write
        // into the plan it is linearised about (only if usable: the
        // planner's contract; else `scratch` keeps the first answer)
        let second = self.solve_into(planner, t, est, horizon, Some(Slot::Scratch), Slot::Scratch);
        Ok(if second.usable() { second } else { first })
    }

    /// One solve from `est` at `t` with `horizon` about the plan in
    /// `reference` (or fresh), its plan written into `into`, counted. Never
    /// inlined: its problem (thousands of f64) is the one on the stack under
    /// the solver, whichever of [`solve_at`](Self::solve_at) and
    /// [`solve_fresh`](Self::solve_fresh) asks, where each of them held its
    /// own (and `solve_fresh` two).
    #[inline(never)]
    fn solve_into<P: Planner>(
        &mut self,
        planner: &mut P,
        t: f64,
        est: &Estimate,
        horizon: f64,
        reference: Option<Slot>,
        into: Slot,
    ) -> Report {
        let problem = self.problem(est, t, horizon, reference.map(|r| self.slot(r)));
        let plan = match into {
            Slot::Plan => &mut self.plan,
            Slot::Scratch => &mut self.scratch,
        };
        let report = planner.solve(&problem, t, plan);
        self.count(&report);
        report
    }

    /// The plan in `slot`.
    fn slot(&self, slot: Slot) -> &Plan {
        match slot {
            Slot::Plan => &self.plan,
            Slot::Scratch => &self.scratch,
        }
    }

    /// Whether the controller still solves (not yet holding its last plan).
    pub fn replanning(&self) -> bool {
        self.replanning
    }

    /// Stops solving: the last plan is flown to its end.
    pub fn hold(&mut self) {
        self.replanning = false;
    }

    /// The horizon in force at `t`.
    pub fn horizon_at(&mut self, t: f64) -> f64 {
        match self.config.policy {
            Horizon::Receding => self.config.horizon,
            Horizon::Tpuf(_) => self.tpuf.horizon_at(t),
            Horizon::TimeToGo => self.arrival - t,
        }
    }

    /// One guidance step at `t` from `est`: solve (unless holding) and
    /// say what is flown now.
    pub fn update<P: Planner>(&mut self, planner: &mut P, t: f64, est: &Estimate) -> Decision {
        if self.phase == Phase::Coast || !self.replanning {
            return Decision::Holding;
        }
        let horizon = self.horizon_at(t);
        // NaN (a broken clock or configuration) also stops the solving.
        if horizon.is_nan() || horizon < self.config.min_horizon {
            self.replanning = false;
            return Decision::Holding;
        }
        // Free ignition still ahead: plan the burn from the coast predicted
        // to the ignition instant (engines off until then).
        if let Some(ti) = self.ignition.filter(|&ti| t < ti - IGNITION_SLACK) {
            // the first step flies the search's plan from the ignition (the
            // arrival it set, whatever the rounding of `arrival - ti`)
            if let Some((ts, hs, report)) = self.searched.take()
                && !self.have_plan
                && ts == ti
                && ts + hs == self.arrival
            {
                self.have_plan = true;
                self.failures_in_row = 0;
                return Decision::Replanned { horizon: hs, report };
            }
            let h = self.arrival - ti;
            let report = self.solve_at(planner, ti, &coasted(&self.mission.model, est, ti - t), h);
            if report.usable() {
                self.failures_in_row = 0;
                return Decision::Replanned { horizon: h, report };
            }
            self.failures_in_row += 1;
            if self.have_plan {
                return Decision::KeptLastPlan { horizon: h, report };
            }
            // nothing to coast on: light now, and plan as without a delay
            self.ignition = Some(t);
        }
        // the phase's first step solves what the search solved last at its
        // best horizon: fly that plan (the same bits, two solves fewer)
        if let Some((ts, hs, report)) = self.searched.take()
            && !self.have_plan
            && (ts, hs) == (t, horizon)
        {
            self.have_plan = true;
            self.failures_in_row = 0;
            return Decision::Replanned { horizon, report };
        }
        let report = self.solve_at(planner, t, est, horizon);
        if report.usable() {
            self.failures_in_row = 0;
            return Decision::Replanned { horizon, report };
        }
        self.failures_in_row += 1;
        if let policy @ Horizon::Tpuf(_) = self.config.policy
            && self.config.tpuf_fallback > 0
            && self.failures_in_row >= self.config.tpuf_fallback
            && horizon > 5.0 * self.config.period
            && let Some(found) = self.search(planner, t, est, true)
        {
            // The shrinking horizon has become infeasible and flying the
            // last plan has not mended it: fall back to time to go for the
            // rest of the phase, from the optimal arrival time found here.
            self.config.policy = Horizon::TimeToGo;
            let retry = self.solve_at(planner, t, est, found.horizon);
            if retry.usable() {
                self.failures_in_row = 0;
                return Decision::Retimed {
                    horizon: found.horizon,
                    report: retry,
                    failed: report,
                };
            }
            // No fallback after all (the flight learns of one from the
            // retime): the next failure tries again.
            self.config.policy = policy;
        }
        if self.config.policy == Horizon::TimeToGo {
            // The arrival time became infeasible: the plant is not the model
            // (drag slows the fall, and the thrust cannot pull down). Arrive
            // later: by a step of a share of the horizon (at most 1 s, so a
            // retime near the pad does not stretch the final descent) doubled
            // up to 32 times, then search again from here.
            let step = (self.config.retime_share * horizon).min(1.0);
            for factor in [1.0, 2.0, 4.0, 8.0, 16.0, 32.0] {
                let later = horizon + factor * step;
                let retry = self.solve_at(planner, t, est, later);
                if retry.usable() {
                    self.arrival = t + later;
                    self.failures_in_row = 0;
                    return Decision::Retimed {
                        horizon: later,
                        report: retry,
                        failed: report,
                    };
                }
            }
            // A new search only pays far from the target: close to it the
            // last plan is as good as any.
            if horizon > 5.0 * self.config.period && self.search(planner, t, est, true).is_some() {
                let h = self.arrival - t;
                let retry = self.solve_at(planner, t, est, h);
                if retry.usable() {
                    self.failures_in_row = 0;
                    return Decision::Retimed {
                        horizon: h,
                        report: retry,
                        failed: report,
                    };
                }
            }
        }
        if self.have_plan {
            Decision::KeptLastPlan { horizon, report }
        } else {
            Decision::NoPlan { horizon, report }
        }
    }

    /// One solve from `est` at `t` with `horizon`, about the current plan's
    /// masses (or fresh, without a plan); a usable answer becomes the plan.
    fn solve_at<P: Planner>(&mut self, planner: &mut P, t: f64, est: &Estimate, horizon: f64) -> Report {
        let report = if self.have_plan {
            self.solve_into(planner, t, est, horizon, Some(Slot::Plan), Slot::Scratch)
        } else {
            match self.solve_fresh(planner, t, est, horizon) {
                Ok(r) | Err(r) => r,
            }
        };
        if report.usable() {
            self.plan = self.scratch;
            self.have_plan = true;
        }
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use generated_solver::ipm::Status;

    /// A mock planner's answer: `accel` at every stage from `t0`, `used` kg
    /// of propellant burnt by the last stage.
    fn solved(problem: &Problem, t0: f64, accel: [f64; 2], used: f64, plan: &mut Plan) -> Report {
        plan.t0 = t0;
        plan.dt = problem.dt();
        plan.accel = [accel; STAGES];
        plan.mass = [problem.m0; STAGES + 1];
        plan.mass[STAGES] = problem.m0 - used;
        Report {
            status: Status::Solved,
            iterations: 1,
            cost: used,
        }
    }

    /// Feasible only with at least `t_max` of thrust and a cone of at most
    /// `cone` rad; the propellant is smallest at a 40 s horizon.
    struct Needs {
        t_max: f64,
        cone: f64,
    }

    impl Planner for Needs {
        fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
            let cone = problem.limits.glide_slope_from(problem.r0, problem.target.r);
            if problem.model.t_max < self.t_max || cone > self.cone {
                return Report::rejected(Status::PrimalInfeasible);
            }
            solved(problem, t0, [0.0; 2], 100.0 + (problem.horizon - 40.0).powi(2), plan)
        }
    }

    /// A landing to the origin, planned with 95 N of thrust (and
    /// `t_reserve` held back), a floor of `t_min` and an elevation cone of
    /// `share` of the start's.
    fn mission(t_reserve: f64, t_min: f64, share: f64) -> Mission {
        Mission {
            target: Target {
                r: [0.0; 2],
                v: [0.0; 2],
            },
            model: Model {
                g: 9.81,
                isp: 300.0,
                t_max: 95.0,
                t_reserve,
                t_min,
                m_dry: 1.0e3,
                drag: None,
            },
            limits: Limits {
                glide_slope: 0.0,
                glide_slope_share: share,
                ..Limits::DEFAULT
            },
        }
    }

    /// 1 km out and 1 km up, at rest, 2 t: where [`begin`] starts.
    const START: Estimate = Estimate {
        r: [1000.0, 1000.0],
        v: [0.0; 2],
        m: 2.0e3,
    };

    /// A time-to-go landing begun at [`START`] with `planner`.
    fn begin<P: Planner>(planner: &mut P, t_reserve: f64, share: f64) -> (Mpc, Option<Search>) {
        let mut config = Config::thesis(100.0, 100.0);
        config.policy = Horizon::TimeToGo;
        let mission = mission(t_reserve, 0.0, share);
        let mut mpc = Mpc::new(config, mission);
        let search = mpc.begin(planner, Phase::Landing, config, mission, 0.0, &START);
        (mpc, search)
    }

    #[test]
    fn the_reserve_is_released_only_when_no_plan_exists_without_it() {
        let mut within = Needs { t_max: 90.0, cone: 1.0 };
        let (_, s) = begin(&mut within, 5.0, 0.0);
        // Feasible within the margin, at the best horizon.
        assert!(s.is_some_and(|s| !s.reserve && (s.horizon - 40.0).abs() < 0.1), "{s:?}");

        let mut beyond = Needs {
            t_max: 100.0,
            cone: 1.0,
        };
        let (mpc, s) = begin(&mut beyond, 5.0, 0.0);
        assert!(s.is_some_and(|s| s.reserve), "{s:?}");
        assert_eq!(mpc.mission.model.t_max, 100.0);

        let (mpc, s) = begin(&mut beyond, 0.0, 0.0);
        assert!(s.is_none(), "no reserve, no plan");
        assert_eq!(mpc.mission.model.t_max, 95.0);
    }

    #[test]
    fn the_first_step_flies_the_searchs_best_plan_without_solving_it_again() {
        let mut planner = Needs { t_max: 0.0, cone: 1.0 };
        let (mut mpc, s) = begin(&mut planner, 0.0, 0.0);
        assert!(s.is_some(), "a horizon");
        let (h, p) = s.map_or((f64::NAN, f64::NAN), |s| (s.horizon, s.propellant));
        let est = START;
        let solves = mpc.stats.solves;
        let d = mpc.update(&mut planner, 0.0, &est);
        assert!(
            matches!(d, Decision::Replanned { horizon, .. } if horizon == h),
            "{d:?}"
        );
        assert_eq!(mpc.stats.solves, solves, "no solve for the first step");
        // the plan is the search's answer: its horizon and its propellant
        let plan = mpc.plan();
        assert!(plan.is_some_and(|q| q.dt == h / STAGES as f64), "horizon");
        assert!(plan.is_some_and(|q| est.m - q.mass[STAGES] == p), "propellant");
        // later steps solve again, and so does a first step at another time
        let _ = mpc.update(&mut planner, 1.0, &est);
        assert!(mpc.stats.solves > solves);
        let (mut late, _) = begin(&mut planner, 0.0, 0.0);
        let solves = late.stats.solves;
        let _ = late.update(&mut planner, 0.5, &est);
        assert!(late.stats.solves > solves, "a step at another time solves");
    }

    /// Answers the vacuum solve of a fresh start (no reference: its masses
    /// are zero) with a vertical thrust of 1 m/s²; the solve about that
    /// answer with 2 m/s², or fails if `second_fails`.
    struct Fresh {
        second_fails: bool,
    }

    impl Planner for Fresh {
        fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
            let about = problem.m_ref.iter().any(|&m| m != 0.0);
            if about && self.second_fails {
                return Report::rejected(Status::NumericalError);
            }
            let a = if about { 2.0 } else { 1.0 };
            solved(problem, t0, [0.0, a], 100.0 + (problem.horizon - 40.0).powi(2), plan)
        }
    }

    #[test]
    fn a_fresh_start_flies_its_second_answer_or_else_its_first() {
        for (second_fails, thrust) in [(false, 2.0), (true, 1.0)] {
            let mut planner = Fresh { second_fails };
            let (mut mpc, s) = begin(&mut planner, 0.0, 0.0);
            assert!(s.is_some(), "a horizon ({second_fails})");
            // the first step flies the search's best plan
            let _ = mpc.update(&mut planner, 0.0, &START);
            let plan = mpc.plan();
            assert!(
                plan.is_some_and(|p| p.accel.iter().all(|&a| a == [0.0, thrust])),
                "second solve fails: {second_fails}; {:?}",
                plan.map(|p| p.accel[0])
            );
            // every second solve failed, and was counted as a failure
            let failures = if second_fails { mpc.stats.solves / 2 } else { 0 };
            assert_eq!(mpc.stats.failures, failures);
        }
    }

    /// A hoverslam: from `r0` the propellant falls with the height the
    /// burn starts at, and the burn is feasible only up to a sink rate of
    /// 60 m/s at the planned thrust (80 m/s with the reserve released).
    struct Slam;

    impl Planner for Slam {
        fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
            let limit = if problem.model.t_reserve > 0.0 { 60.0 } else { 80.0 };
            if -problem.v0[1] > limit {
                return Report::rejected(Status::PrimalInfeasible);
            }
            let used = 100.0 + 0.1 * problem.r0[1] + (problem.horizon - 40.0).powi(2);
            solved(problem, t0, [0.0, 12.0], used, plan)
        }
    }

    fn slam(ignition: Ignition) -> (Mpc, Option<Search>, Estimate) {
        let mut config = Config::thesis(100.0, 100.0);
        config.policy = Horizon::TimeToGo;
        config.search_tol = 1e-3;
        config.ignition = ignition;
        let mission = mission(5.0, 50.0, 0.0);
        let est = Estimate {
            r: [0.0, 1000.0],
            v: [0.0; 2],
            m: 2.0e3,
        };
        let mut mpc = Mpc::new(config, mission);
        let search = mpc.begin(&mut Slam, Phase::Landing, config, mission, 0.0, &est);
        (mpc, search, est)
    }

    #[test]
    fn free_ignition_coasts_to_the_latest_burn_the_margins_allow() {
        // 60 m/s of sink after 60 / 9.81 s of free fall; the reserve would
        // allow 80 m/s, but a delay that needs it counts as infeasible
        let latest = 60.0 / 9.81;
        let (mut mpc, s, est) = slam(Ignition::Free);
        let ti = mpc.ignition().unwrap_or(f64::NAN);
        assert!(ti <= latest && ti > latest - 2e-3, "ignition at {ti}");
        assert!(
            s.is_some_and(|s| s.coast == ti && (s.horizon - ti - 40.0).abs() < 1e-2 && !s.reserve),
            "{s:?}"
        );
        assert_eq!(mpc.mission.model.t_reserve, 5.0, "the reserve stays held");
        // the first step flies the search's plan: engines off until the
        // ignition, its first step after it
        let solves = mpc.stats.solves;
        let d = mpc.update(&mut Slam, 0.0, &est);
        assert!(matches!(d, Decision::Replanned { .. }), "{d:?}");
        assert_eq!(mpc.stats.solves, solves);
        assert!(mpc.plan().is_some_and(|p| p.t0 == ti));
        assert_eq!(mpc.accel(0.5 * ti), [0.0; 2]);
        assert_eq!(mpc.accel(ti + 1e-9), [0.0, 12.0]);
        assert_eq!(mpc.plan().and_then(|p| p.next_switch(0.0)), Some(ti));
        // a later step before the ignition plans from the predicted coast,
        // still lighting at the same instant
        let at_1s = coasted(&mpc.mission.model, &est, 1.0);
        let d = mpc.update(&mut Slam, 1.0, &at_1s);
        assert!(matches!(d, Decision::Replanned { .. }), "{d:?}");
        assert_eq!(mpc.stats.solves, solves + 1);
        assert!(mpc.plan().is_some_and(|p| p.t0 == ti));
        // after it, the steps plan from the state itself
        let d = mpc.update(&mut Slam, ti + 0.5, &coasted(&mpc.mission.model, &est, ti));
        assert!(matches!(d, Decision::Replanned { .. }), "{d:?}");
        assert!(mpc.plan().is_some_and(|p| p.t0 == ti + 0.5));
    }

    #[test]
    fn a_resumed_free_ignition_landing_still_lights_at_its_instant() {
        let (mpc, _, est) = slam(Ignition::Free);
        let ti = mpc.ignition().unwrap_or(f64::NAN);
        let arrival = mpc.arrival().unwrap_or(f64::NAN);
        assert!(ti > 1.0 && arrival > ti, "ignition {ti}, arrival {arrival}");
        // a controller reset 1 s into the coast, told what the plant flies
        let at_1s = coasted(&mpc.mission.model, &est, 1.0);
        let flown = Flown {
            start: ti,
            arrival,
            reserve: false,
            cone_share: -1.0,
        };
        let mut resumed = Mpc::new(mpc.config, mpc.mission);
        assert!(resumed.resume(Phase::Landing, mpc.config, mpc.mission, 1.0, &flown));
        assert_eq!((resumed.ignition(), resumed.arrival()), (Some(ti), Some(arrival)));
        let d = resumed.update(&mut Slam, 1.0, &at_1s);
        assert!(matches!(d, Decision::Replanned { .. }), "{d:?}");
        assert_eq!(resumed.stats.solves, 2, "a fresh start's two solves, no search");
        assert!(resumed.plan().is_some_and(|p| p.t0 == ti));
        assert_eq!(resumed.accel(0.5 * (1.0 + ti)), [0.0; 2]);
        // told of no plan start ahead, it lights at once
        let mut lit = Mpc::new(mpc.config, mpc.mission);
        let now = Flown { start: 0.0, ..flown };
        assert!(lit.resume(Phase::Landing, mpc.config, mpc.mission, 1.0, &now));
        assert_eq!(lit.ignition(), None);
        let d = lit.update(&mut Slam, 1.0, &at_1s);
        assert!(matches!(d, Decision::Replanned { .. }), "{d:?}");
        assert!(lit.plan().is_some_and(|p| p.t0 == 1.0));
        // nothing to resume without an arrival ahead
        let mut fresh = Mpc::new(mpc.config, mpc.mission);
        let past = Flown { arrival: 0.5, ..flown };
        assert!(!fresh.resume(Phase::Landing, mpc.config, mpc.mission, 1.0, &past));
        let nan = Flown {
            arrival: f64::NAN,
            ..flown
        };
        assert!(!fresh.resume(Phase::Landing, mpc.config, mpc.mission, 1.0, &nan));
    }

    #[test]
    fn without_free_ignition_the_burn_starts_at_once() {
        let (mpc, s, _) = slam(Ignition::Now);
        assert_eq!(mpc.ignition(), None);
        assert!(
            s.is_some_and(|s| s.coast == 0.0 && (s.horizon - 40.0).abs() < 1e-2),
            "{s:?}"
        );
        // nor with it when the burn cannot wait: already sinking at the limit
        let mut config = mpc.config;
        config.ignition = Ignition::Free;
        let mut late = Mpc::new(config, mpc.mission);
        let est = Estimate {
            r: [0.0, 1000.0],
            v: [0.0, -60.0],
            m: 2.0e3,
        };
        let s = late.begin(&mut Slam, Phase::Landing, config, mpc.mission, 0.0, &est);
        assert_eq!(late.ignition(), None);
        assert!(s.is_some_and(|s| s.coast == 0.0), "{s:?}");
    }

    #[test]
    fn the_elevation_cone_shrinks_before_the_search_gives_up() {
        // 45° up: a share of 0.5 asks for 5° (the cap), a fifth of it for
        // 4.5°, a 25th for 0.9°.
        let mut some = Needs { t_max: 0.0, cone: 0.08 };
        let (mpc, s) = begin(&mut some, 0.0, 0.5);
        assert!(s.is_some());
        assert!((mpc.mission.limits.glide_slope_share - 0.1).abs() < 1e-15);
        let mut small = Needs { t_max: 0.0, cone: 0.02 };
        let (mpc, s) = begin(&mut small, 0.0, 0.5);
        assert!(s.is_some());
        assert!((mpc.mission.limits.glide_slope_share - 0.02).abs() < 1e-15);
        // Only without any cone.
        let mut none = Needs { t_max: 0.0, cone: 0.0 };
        let (mpc, s) = begin(&mut none, 0.0, 0.5);
        assert!(s.is_some());
        assert_eq!(mpc.mission.limits.glide_slope_share, 0.0);
    }
}
