//! The solver behind the guidance: a trait with two back ends — the
//! generated solvers here (`no_std`, what the boards fly), clarabel on the
//! host (`xtask`, the reference).

use generated_solver::ipm::{Float, Info, Settings, Status};
use generated_solver::{landing_f32_n150, landing_limits_n150, landing_n150, launch_n150};

use super::plan::Plan;
use super::problem::{Phase, Problem, STAGES};

/// What one solve reported.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Solver status (clarabel's names).
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Objective (landing: propellant per unit mass, Σ σ dt; launch: Δv).
    pub cost: f64,
}

impl Report {
    /// Whether the plan may be flown: solved, or solved to the reduced
    /// tolerances.
    pub fn usable(&self) -> bool {
        matches!(self.status, Status::Solved | Status::AlmostSolved)
    }

    /// The report of a generated solver's `Info` (of either scalar).
    pub fn of<T: Float>(info: &Info<T>) -> Report {
        Report {
            status: info.status,
            iterations: info.iterations,
            cost: info.cost_primal.to_f64(),
        }
    }

    /// A report for a problem that was never handed to a solver.
    pub const fn rejected(status: Status) -> Report {
        Report {
            status,
            iterations: 0,
            cost: f64::NAN,
        }
    }
}

/// A solver for guidance problems.
pub trait Planner {
    /// Solves `problem`, whose stage 0 is flight time `t0`. When the report
    /// is [`Report::usable`], `plan` holds the answer; otherwise `plan` is
    /// left as it was: [`Mpc`](super::Mpc) re-solves about a plan into that
    /// same plan, and falls back on it when the solve fails.
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report;
}

/// The generated solvers of `spec/landing_n150.toml` and
/// `spec/launch_n150.toml`, borrowed (each is about half a megabyte: on a
/// board they live in `static`s, on the host in a `Box`).
pub struct Generated<'a> {
    landing: &'a mut landing_n150::Solver,
    launch: &'a mut launch_n150::Solver,
    /// Settings of the landing solves (the spec's defaults,
    /// `landing_n150::SETTINGS`: clarabel's unless its `[options]` say
    /// otherwise, tolerances 1e-8).
    pub landing_settings: Settings<f64>,
    /// Settings of the launch solves (`launch_n150::SETTINGS`).
    pub launch_settings: Settings<f64>,
}

impl<'a> Generated<'a> {
    /// Back end over two solvers, with the specs' default settings.
    pub fn new(landing: &'a mut landing_n150::Solver, launch: &'a mut launch_n150::Solver) -> Self {
        Self {
            landing,
            launch,
            landing_settings: landing_n150::SETTINGS,
            launch_settings: launch_n150::SETTINGS,
        }
    }
}

/// Copies a generated solver's solution of `problem`, started at `t0`, into
/// `plan` (the accessors of every landing and launch spec have the same
/// names and shapes; an f32 spec's values are widened to f64).
macro_rules! fill_plan {
    ($solver:expr, $problem:expr, $t0:expr, $plan:expr) => {{
        let s = $solver;
        let plan: &mut Plan = $plan;
        plan.phase = $problem.phase;
        plan.t0 = $t0;
        plan.dt = $problem.dt();
        for k in 0..=STAGES {
            if let (Some(r), Some(v), Some(eta)) = (s.r(k), s.v(k), s.eta(k)) {
                plan.r[k] = r.map(f64::from);
                plan.v[k] = v.map(f64::from);
                plan.mass[k] = libm::exp(f64::from(eta));
            }
            if let (Some(u), Some(a)) = (s.u(k), plan.accel.get_mut(k)) {
                *a = u.map(f64::from);
            }
        }
    }};
}

/// `solver` on the landing parameters of `problem`: apart from
/// [`solve_launch`] (never inlined), so that a [`Generated`] solve holds
/// one of the two parameter sets on its stack, not both.
#[inline(never)]
fn solve_landing(solver: &mut landing_n150::Solver, problem: &Problem, settings: &Settings<f64>) -> Info<f64> {
    solver.solve(&problem.landing_params(), settings)
}

/// `solver` on the launch parameters of `problem` (see [`solve_landing`]).
#[inline(never)]
fn solve_launch(solver: &mut launch_n150::Solver, problem: &Problem, settings: &Settings<f64>) -> Info<f64> {
    solver.solve(&problem.launch_params(), settings)
}

impl Planner for Generated<'_> {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        let info = match problem.phase {
            Phase::Landing => solve_landing(self.landing, problem, &self.landing_settings),
            Phase::Launch => solve_launch(self.launch, problem, &self.launch_settings),
            Phase::Coast => return Report::rejected(Status::InvalidParameters),
        };
        let report = Report::of(&info);
        if report.usable() {
            match problem.phase {
                Phase::Landing => fill_plan!(&*self.landing, problem, t0, plan),
                _ => fill_plan!(&*self.launch, problem, t0, plan),
            }
        }
        report
    }
}

/// A back end over one borrowed generated solver (of the generated module
/// `$module`) and its `settings`, for problems of phase `$phase` only,
/// whose parameters come from `Problem::$params`: any other phase is
/// rejected as `InvalidParameters`. The attributes (the type's doc) come
/// first.
macro_rules! one_phase_planner {
    ($(#[$doc:meta])* $ty:ident, $module:ident, $phase:expr, $params:ident) => {
        $(#[$doc])*
        pub struct $ty<'a> {
            solver: &'a mut $module::Solver,
            /// Solver settings (the spec's defaults, `SETTINGS` of its
            /// generated module: unless its `[options]` say otherwise, the
            /// scalar's, in f64 clarabel's, tolerances 1e-8; in f32 1e-6).
            pub settings: Settings<$module::R>,
        }

        impl<'a> $ty<'a> {
            /// Back end over `solver`, with the spec's default settings.
            pub fn new(solver: &'a mut $module::Solver) -> Self {
                Self {
                    solver,
                    settings: $module::SETTINGS,
                }
            }
        }

        impl Planner for $ty<'_> {
            // never inlined: a planner that dispatches to two of these
            // (the Teensy's whole-flight `Shared`) then holds one parameter
            // set on its stack, not both
            #[inline(never)]
            fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
                if problem.phase != $phase {
                    return Report::rejected(Status::InvalidParameters);
                }
                let info = self.solver.solve(&problem.$params(), &self.settings);
                let report = Report::of(&info);
                if report.usable() {
                    fill_plan!(&*self.solver, problem, t0, plan);
                }
                report
            }
        }
    };
}

one_phase_planner!(
    /// The generated solver of `spec/landing_limits_n150.toml`, borrowed: a
    /// landing whose thrust direction turns at most [`Limits::rate_max`]
    /// (which also keeps the engine lit and its throttle smooth) and stays
    /// within [`Limits::tilt_max`] of the vertical, at most [`Limits::v_max`]
    /// fast. A plan a rigid body can follow: its attitude turns with the
    /// thrust ([`rigid_flight`](crate::rigid_flight)). Landing only (it rejects
    /// launches), in vacuum (it ignores `a_ext`).
    ///
    /// [`Limits::rate_max`]: super::Limits::rate_max
    /// [`Limits::tilt_max`]: super::Limits::tilt_max
    /// [`Limits::v_max`]: super::Limits::v_max
    GeneratedLimits,
    landing_limits_n150,
    Phase::Landing,
    landing_limits_params
);

one_phase_planner!(
    /// The generated back end for landings only: what a board whose RAM holds
    /// one solver flies (the launch solver is not even linked). A launch
    /// problem is rejected as `InvalidParameters`.
    GeneratedLanding,
    landing_n150,
    Phase::Landing,
    landing_params
);

one_phase_planner!(
    /// [`GeneratedLanding`] in single precision: the generated solver of
    /// `spec/landing_f32_n150.toml` (landing_n150 with `scalar = "f32"`: its
    /// data, iterates and scalings in f32, its KKT factorisation in f64),
    /// borrowed, at its f32 defaults (tolerances 1e-6). The parameters are
    /// rounded to f32 ([`Problem::landing_f32_params`]), the plan widened
    /// back to f64. Landing only.
    ///
    /// [`Problem::landing_f32_params`]: super::Problem::landing_f32_params
    GeneratedLandingF32,
    landing_f32_n150,
    Phase::Landing,
    landing_f32_params
);

one_phase_planner!(
    /// The generated back end for launches only: with [`GeneratedLanding`],
    /// what a board flies whose two solvers share one region of RAM (one at a
    /// time). A landing problem is rejected as `InvalidParameters`.
    GeneratedLaunch,
    launch_n150,
    Phase::Launch,
    launch_params
);
