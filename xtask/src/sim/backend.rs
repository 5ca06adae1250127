//! Solver back ends of the host simulations: clarabel through the specs'
//! templates (the reference), the generated solvers (what the boards fly),
//! and a wrapper timing every solve.

use std::path::Path;
use std::time::Instant;

use codegen::oracle::{self, OracleSettings};
use codegen::params::ParamValues;
use codegen::template::ProblemTemplate;
use firmware::guidance::{Phase, Plan, Planner, Problem, Report, STAGES};
use generated_solver::ipm::Status;
use generated_solver::{landing_f32_n150, landing_limits_n150, landing_n150, launch_n150};

use crate::Failure;

/// clarabel on the spec templates of `spec/landing_n150.toml` and
/// `spec/launch_n150.toml`, given the very parameters the generated
/// solvers get ([`Problem::landing_params`], [`Problem::launch_params`]).
#[derive(Clone)]
pub struct Clarabel {
    landing: ProblemTemplate,
    launch: ProblemTemplate,
}

impl Clarabel {
    /// Loads both specs from `spec/` under `root`.
    pub fn load(root: &Path) -> Result<Self, Failure> {
        Ok(Self {
            landing: codegen::spec::load(&root.join("spec/landing_n150.toml"))?,
            launch: codegen::spec::load(&root.join("spec/launch_n150.toml"))?,
        })
    }
}

/// The generated status of the same name as clarabel's.
fn status(s: oracle::Status) -> Status {
    use oracle::Status as O;
    match s {
        O::Solved => Status::Solved,
        O::AlmostSolved => Status::AlmostSolved,
        O::PrimalInfeasible => Status::PrimalInfeasible,
        O::AlmostPrimalInfeasible => Status::AlmostPrimalInfeasible,
        O::DualInfeasible => Status::DualInfeasible,
        O::AlmostDualInfeasible => Status::AlmostDualInfeasible,
        O::MaxIterations | O::MaxTime => Status::MaxIterations,
        O::NumericalError => Status::NumericalError,
        O::InsufficientProgress => Status::InsufficientProgress,
        O::InvalidProblem => Status::InvalidParameters,
    }
}

/// Parameter values of a template from a generated `Params`' `values(i)`.
fn values(t: &ProblemTemplate, get: impl Fn(usize) -> Option<Vec<f64>>) -> ParamValues {
    let mut v = ParamValues::defaults(&t.params);
    for (i, slot) in v.values.iter_mut().enumerate() {
        if let Some(x) = get(i) {
            *slot = x;
        }
    }
    v
}

impl Planner for Clarabel {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        let (t, pv) = match problem.phase {
            Phase::Landing => {
                let p = problem.landing_params();
                if p.check().is_err() {
                    return Report::rejected(Status::InvalidParameters);
                }
                (
                    &self.landing,
                    values(&self.landing, |i| p.values(i).map(<[f64]>::to_vec)),
                )
            }
            Phase::Launch => {
                let p = problem.launch_params();
                if p.check().is_err() {
                    return Report::rejected(Status::InvalidParameters);
                }
                (&self.launch, values(&self.launch, |i| p.values(i).map(<[f64]>::to_vec)))
            }
            Phase::Coast => return Report::rejected(Status::InvalidParameters),
        };
        solve_template(t, &pv, problem, t0, plan)
    }
}

/// clarabel on `t` with the values `pv` of `problem`, at the spec's
/// tolerances (`OracleSettings::for_spec`, as the generated solver's
/// `SETTINGS`); a usable answer fills `plan`.
fn solve_template(t: &ProblemTemplate, pv: &ParamValues, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
    let Ok(prob) = t.instantiate(pv) else {
        return Report::rejected(Status::InvalidParameters);
    };
    let res = oracle::solve(&prob, &OracleSettings::for_spec(&t.options));
    let report = Report {
        status: status(res.status),
        iterations: res.iterations,
        cost: res.objective,
    };
    if report.usable() {
        let col = |name: &str, k: usize, c: usize| {
            t.var_index(name)
                .and_then(|v| t.layout.col(&t.vars, v, k as i64, c))
                .and_then(|j| res.x.get(j).copied())
                .unwrap_or(f64::NAN)
        };
        plan.phase = problem.phase;
        plan.t0 = t0;
        plan.dt = problem.dt();
        for k in 0..=STAGES {
            plan.r[k] = [col("r", k, 0), col("r", k, 1)];
            plan.v[k] = [col("v", k, 0), col("v", k, 1)];
            plan.mass[k] = col("eta", k, 0).exp();
            if k < STAGES {
                plan.accel[k] = [col("u", k, 0), col("u", k, 1)];
            }
        }
    }
    report
}

/// clarabel on the template of `spec/landing_limits_n150.toml` (landings
/// only), given the parameters the generated solver gets
/// ([`Problem::landing_limits_params`]): the reference of
/// [`firmware::guidance::GeneratedLimits`].
pub struct ClarabelLimits {
    landing: ProblemTemplate,
}

impl ClarabelLimits {
    /// Loads the spec from `spec/` under `root`.
    pub fn load(root: &Path) -> Result<Self, Failure> {
        Ok(Self {
            landing: codegen::spec::load(&root.join("spec/landing_limits_n150.toml"))?,
        })
    }
}

impl Planner for ClarabelLimits {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        if problem.phase != Phase::Landing {
            return Report::rejected(Status::InvalidParameters);
        }
        let p = problem.landing_limits_params();
        if p.check().is_err() {
            return Report::rejected(Status::InvalidParameters);
        }
        let pv = values(&self.landing, |i| p.values(i).map(<[f64]>::to_vec));
        solve_template(&self.landing, &pv, problem, t0, plan)
    }
}

/// A one-phase planner of `firmware::guidance` (`$planner`) over a generated
/// solver of type `$solver` it owns (boxed: about half a megabyte), with
/// the planner's default settings.
macro_rules! owned_planner {
    ($(#[$doc:meta])* $ty:ident, $solver:ty, $planner:ident) => {
        $(#[$doc])*
        pub struct $ty {
            solver: Box<$solver>,
        }

        impl $ty {
            /// A fresh solver.
            pub fn new() -> Self {
                Self {
                    solver: Box::new(<$solver>::new()),
                }
            }
        }

        impl Planner for $ty {
            fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
                firmware::guidance::$planner::new(&mut self.solver).solve(problem, t0, plan)
            }
        }
    };
}

owned_planner!(
    /// The generated `landing_limits_n150` solver, owned.
    GeneratedLimitsOwned,
    landing_limits_n150::Solver,
    GeneratedLimits
);

owned_planner!(
    /// The generated `landing_f32_n150` solver (f32), owned: landings only.
    GeneratedF32Owned,
    landing_f32_n150::Solver,
    GeneratedLandingF32
);

/// The generated solvers, owned (boxed: each is about half a megabyte).
pub struct GeneratedOwned {
    landing: Box<landing_n150::Solver>,
    launch: Box<launch_n150::Solver>,
}

impl GeneratedOwned {
    /// Fresh solvers.
    pub fn new() -> Self {
        Self {
            landing: Box::new(landing_n150::Solver::new()),
            launch: Box::new(launch_n150::Solver::new()),
        }
    }
}

impl Planner for GeneratedOwned {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        firmware::guidance::Generated::new(&mut self.landing, &mut self.launch).solve(problem, t0, plan)
    }
}

/// One solve as the timing wrapper saw it.
#[derive(Clone, Copy, Debug)]
pub struct SolveRecord {
    /// Flight time of the solve, s.
    pub t: f64,
    /// Phase.
    pub phase: Phase,
    /// Horizon, s.
    pub horizon: f64,
    /// Outcome.
    pub report: Report,
    /// Wall-clock time of the solve, s.
    pub seconds: f64,
}

/// Times every solve of the planner it wraps.
pub struct Timed<P> {
    /// The back end.
    pub inner: P,
    /// Every solve, in order.
    pub solves: Vec<SolveRecord>,
}

impl<P: Planner> Timed<P> {
    /// Wraps `inner`.
    pub fn new(inner: P) -> Self {
        Self {
            inner,
            solves: Vec::new(),
        }
    }
}

impl<P: Planner> Planner for Timed<P> {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        let start = Instant::now();
        let report = self.inner.solve(problem, t0, plan);
        self.solves.push(SolveRecord {
            t: t0,
            phase: problem.phase,
            horizon: problem.horizon,
            report,
            seconds: start.elapsed().as_secs_f64(),
        });
        report
    }
}
