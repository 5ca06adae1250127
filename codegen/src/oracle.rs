//! clarabel as the reference solver.

use clarabel::algebra::CscMatrix as ClCsc;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::problem::{Cone, ConicProblem, CscMatrix};

/// Solver outcome, named like clarabel's statuses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Status {
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// A certificate of primal infeasibility was found.
    PrimalInfeasible,
    /// Primal infeasible, reduced accuracy.
    AlmostPrimalInfeasible,
    /// A certificate of dual infeasibility (unboundedness) was found.
    DualInfeasible,
    /// Dual infeasible, reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The solver failed numerically.
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// The problem data was rejected.
    InvalidProblem,
}

impl Status {
    /// Whether the solution vector is a usable optimum.
    pub fn is_solved(self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved)
    }
}

/// Solver settings the front end exposes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OracleSettings {
    /// Gap and feasibility tolerance (clarabel's `tol_gap_abs`, `tol_gap_rel`,
    /// `tol_feas`); clarabel's default is 1e-8.
    pub tol: f64,
    /// Iteration limit.
    pub max_iter: u32,
    /// Print clarabel's iteration log.
    pub verbose: bool,
}

impl Default for OracleSettings {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iter: 200,
            verbose: false,
        }
    }
}

impl OracleSettings {
    /// Tight settings for reference solutions (objectives compared to 1e-8).
    pub fn reference() -> Self {
        Self {
            tol: 1e-10,
            ..Self::default()
        }
    }
}

/// What clarabel returned.
#[derive(Clone, Debug, PartialEq)]
pub struct OracleResult {
    /// Outcome.
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Primal objective, including the constant term.
    pub objective: f64,
    /// clarabel's own solve time, seconds.
    pub solve_time: f64,
    /// Primal solution (a certificate when infeasible).
    pub x: Vec<f64>,
    /// Slacks.
    pub s: Vec<f64>,
    /// Duals.
    pub z: Vec<f64>,
}

fn csc(m: &CscMatrix) -> ClCsc<f64> {
    ClCsc::new(m.nrows, m.ncols, m.colptr.clone(), m.rowval.clone(), m.nzval.clone())
}

/// Solves `prob` with clarabel.
pub fn solve(prob: &ConicProblem, settings: &OracleSettings) -> OracleResult {
    let cones: Vec<SupportedConeT<f64>> = prob
        .cones
        .iter()
        .map(|c| match *c {
            Cone::Zero(d) => SupportedConeT::ZeroConeT(d),
            Cone::Nonneg(d) => SupportedConeT::NonnegativeConeT(d),
            Cone::Soc(d) => SupportedConeT::SecondOrderConeT(d),
        })
        .collect();
    let s = DefaultSettings::<f64> {
        verbose: settings.verbose,
        max_iter: settings.max_iter,
        tol_gap_abs: settings.tol,
        tol_gap_rel: settings.tol,
        tol_feas: settings.tol,
        // Keep every structural entry: the pattern must not depend on values.
        presolve_enable: false,
        ..DefaultSettings::default()
    };
    let failed = |_| OracleResult {
        status: Status::InvalidProblem,
        iterations: 0,
        objective: f64::NAN,
        solve_time: 0.0,
        x: vec![f64::NAN; prob.q.len()],
        s: vec![f64::NAN; prob.b.len()],
        z: vec![f64::NAN; prob.b.len()],
    };
    let mut solver = match DefaultSolver::new(&csc(&prob.p), &prob.q, &csc(&prob.a), &prob.b, &cones, s) {
        Ok(solver) => solver,
        Err(e) => return failed(e),
    };
    solver.solve();
    let sol = &solver.solution;
    let status = match sol.status {
        SolverStatus::Solved => Status::Solved,
        SolverStatus::AlmostSolved => Status::AlmostSolved,
        SolverStatus::PrimalInfeasible => Status::PrimalInfeasible,
        SolverStatus::AlmostPrimalInfeasible => Status::AlmostPrimalInfeasible,
        SolverStatus::DualInfeasible => Status::DualInfeasible,
        SolverStatus::AlmostDualInfeasible => Status::AlmostDualInfeasible,
        SolverStatus::MaxIterations => Status::MaxIterations,
        SolverStatus::MaxTime => Status::MaxTime,
        SolverStatus::NumericalError => Status::NumericalError,
        SolverStatus::InsufficientProgress => Status::InsufficientProgress,
        _ => Status::NumericalError,
    };
    OracleResult {
        status,
        iterations: sol.iterations,
        objective: sol.obj_val + prob.c,
        solve_time: sol.solve_time,
        x: sol.x.clone(),
        s: sol.s.clone(),
        z: sol.z.clone(),
    }
}
