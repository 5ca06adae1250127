//! clarabel as the reference solver.

use clarabel::algebra::CscMatrix as ClCsc;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::problem::{Cone, ConicProblem, CscMatrix};
use crate::template::Options;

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
    /// Absolute duality-gap tolerance (clarabel's `tol_gap_abs`; its
    /// default is 1e-8).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance (`tol_gap_rel`, 1e-8).
    pub tol_gap_rel: f64,
    /// Feasibility tolerance (`tol_feas`, 1e-8).
    pub tol_feas: f64,
    /// Iteration limit.
    pub max_iter: u32,
    /// Print clarabel's iteration log.
    pub verbose: bool,
}

impl Default for OracleSettings {
    fn default() -> Self {
        Self::with_tol(1e-8)
    }
}

impl OracleSettings {
    /// clarabel's defaults with the gap and feasibility tolerances all `tol`.
    pub fn with_tol(tol: f64) -> Self {
        Self {
            tol_gap_abs: tol,
            tol_gap_rel: tol,
            tol_feas: tol,
            max_iter: 200,
            verbose: false,
        }
    }

    /// clarabel's defaults with a spec's `[options]` tolerances and
    /// iteration limit: what the spec's generated solver defaults to (its
    /// `SETTINGS`), for clarabel.
    pub fn for_spec(options: &Options) -> Self {
        let d = Self::default();
        Self {
            tol_gap_abs: options.tol_gap_abs.unwrap_or(d.tol_gap_abs),
            tol_gap_rel: options.tol_gap_rel.unwrap_or(d.tol_gap_rel),
            tol_feas: options.tol_feas.unwrap_or(d.tol_feas),
            max_iter: options.max_iter.unwrap_or(d.max_iter),
            verbose: false,
        }
    }

    /// "tolerance 1e-8", or the three tolerances when they differ.
    pub fn describe_tolerances(&self) -> String {
        if self.tol_gap_abs == self.tol_feas && self.tol_gap_rel == self.tol_feas {
            format!("tolerance {:e}", self.tol_feas)
        } else {
            format!(
                "tolerances gap {:e} absolute, {:e} relative, feasibility {:e}",
                self.tol_gap_abs, self.tol_gap_rel, self.tol_feas
            )
        }
    }

    /// Tight settings for reference solutions (objectives compared to 1e-8).
    pub fn reference() -> Self {
        Self::with_tol(1e-10)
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
        tol_gap_abs: settings.tol_gap_abs,
        tol_gap_rel: settings.tol_gap_rel,
        tol_feas: settings.tol_feas,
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

#[cfg(test)]
mod tests {
    use super::OracleSettings;
    use crate::template::Options;

    #[test]
    fn a_spec_without_options_gets_clarabel_defaults() {
        let s = OracleSettings::for_spec(&Options::default());
        assert_eq!(s, OracleSettings::default());
        assert_eq!(s.describe_tolerances(), "tolerance 1e-8");
    }

    #[test]
    fn a_spec_option_replaces_only_its_own_setting() {
        let o = Options {
            tol_feas: Some(1e-5),
            max_iter: Some(40),
            ..Options::default()
        };
        let s = OracleSettings::for_spec(&o);
        assert_eq!(
            (s.tol_gap_abs, s.tol_gap_rel, s.tol_feas, s.max_iter),
            (1e-8, 1e-8, 1e-5, 40)
        );
        assert_eq!(
            s.describe_tolerances(),
            "tolerances gap 1e-8 absolute, 1e-8 relative, feasibility 1e-5"
        );
    }
}
