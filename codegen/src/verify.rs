//! Agreement of a generated solver with clarabel on one parameter set: the
//! check behind `cargo xtask verify` and the agreement tests.
//!
//! The generated solver is passed in as a closure (taking the tolerance),
//! so this crate (which the generator is) never depends on generated code.
//! Status and iterations are compared with clarabel at the same tolerance
//! (1e-8, both solvers' default). Accuracy is compared at 1e-10: the
//! generated solver's objective against clarabel's at 1e-10 (the reference,
//! see DESIGN.md: at 1e-8 an interior-point method may stop 1e-6 short),
//! and its primal residual, computed here from its x on the problem
//! assembled by [`ProblemTemplate::instantiate`], independently of the
//! generated coefficient code. An f32 solver cannot reach 1e-10: its
//! accuracy is compared at its own default tolerance
//! ([`fine_tolerance`]), against the same reference.

use crate::diag::Diagnostic;
use crate::oracle::{self, OracleSettings, Status};
use crate::params::ParamValues;
use crate::solution::{objective, primal_residual};
use crate::template::{ProblemTemplate, Scalar};

/// The tolerance the accuracy comparison runs the generated solver at:
/// 1e-10 for an f64 solver; for an f32 one its default gap and
/// feasibility tolerance, 1e-6 (generated-solver's `Settings::<f32>::new`),
/// where a stop at the reduced tolerances (`AlmostSolved`) counts as
/// reaching it.
pub fn fine_tolerance(t: &ProblemTemplate) -> f64 {
    match t.options.scalar {
        Scalar::F64 => 1e-10,
        Scalar::F32 => 1e-6,
    }
}

/// The objective difference from clarabel's reference a solver of `t`'s
/// scalar type is held to: 1e-6 (issue 3's target) in f64, 1e-3 in f32.
pub fn objective_target(t: &ProblemTemplate) -> f64 {
    match t.options.scalar {
        Scalar::F64 => 1e-6,
        Scalar::F32 => 1e-3,
    }
}

/// What the generated solver returned.
#[derive(Clone, Debug)]
pub struct GenOutcome {
    /// Its status, by variant name (`Solved`, `PrimalInfeasible`, …).
    pub status: String,
    /// Iterations.
    pub iterations: u32,
    /// Primal solution.
    pub x: Vec<f64>,
}

/// The comparison on one draw.
#[derive(Clone, Debug)]
pub struct DrawCheck {
    /// clarabel's status at 1e-8.
    pub clarabel: Status,
    /// clarabel's iterations at 1e-8.
    pub clarabel_iterations: u32,
    /// The generated solver's outcome at 1e-8.
    pub generated: GenOutcome,
    /// The generated solver's status at [`DrawCheck::fine_tol`], when it
    /// solved at 1e-8.
    pub tight: Option<String>,
    /// The tolerance of the accuracy comparison ([`fine_tolerance`]).
    pub fine_tol: f64,
    /// Whether the statuses are in the same class.
    pub agree: bool,
    /// (f_gen − f_ref) / max(1, |f_ref|) when both reached 1e-10 (status
    /// `Solved` at 1e-10 for clarabel and the generated solver): positive
    /// when the generated solver's point costs more than clarabel's.
    pub objective_rel: Option<f64>,
    /// Solved at 1e-8, but clarabel or the generated solver stopped short of
    /// 1e-10 (AlmostSolved, iteration limit): the reference is not reliable
    /// there, so no objective is compared.
    pub hard: bool,
    /// Largest violation of Ax + s = b, s ∈ K by the generated x, relative
    /// to max(1, ‖b‖∞), when it solved.
    pub residual: Option<f64>,
}

/// The class a status name belongs to: solved, primal infeasible, dual
/// infeasible (reduced-accuracy variants included), or itself.
pub fn class(status: &str) -> &str {
    match status {
        "Solved" | "AlmostSolved" => "solved",
        "PrimalInfeasible" | "AlmostPrimalInfeasible" => "primal infeasible",
        "DualInfeasible" | "AlmostDualInfeasible" => "dual infeasible",
        other => other,
    }
}

/// Solves `values` with clarabel and with `generated`, and compares.
pub fn check(
    t: &ProblemTemplate,
    values: &ParamValues,
    generated: &mut dyn FnMut(&[&[f64]], f64) -> GenOutcome,
) -> Result<DrawCheck, Diagnostic> {
    let prob = t.instantiate(values)?;
    let fine_tol = fine_tolerance(t);
    let same = oracle::solve(&prob, &OracleSettings::default());
    let slices: Vec<&[f64]> = values.values.iter().map(Vec::as_slice).collect();
    let g = generated(&slices, 1e-8);
    let clarabel_name = format!("{:?}", same.status);
    let agree = class(&clarabel_name) == class(&g.status);
    let solved = class(&g.status) == "solved";
    let mut hard = false;
    let (objective_rel, residual, tight) = if solved && agree {
        let reference = oracle::solve(&prob, &OracleSettings::reference());
        let fine = generated(&slices, fine_tol);
        let bmax = prob.b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let residual = primal_residual(&prob, &fine.x) / bmax.max(1.0);
        let reached = match t.options.scalar {
            Scalar::F64 => fine.status == "Solved",
            Scalar::F32 => class(&fine.status) == "solved",
        };
        hard = reference.status != Status::Solved || !reached;
        let rel = (!hard).then(|| {
            let f = objective(&prob, &fine.x);
            (f - reference.objective) / reference.objective.abs().max(1.0)
        });
        (rel, Some(residual), Some(fine.status))
    } else {
        (None, None, None)
    };
    Ok(DrawCheck {
        clarabel: same.status,
        clarabel_iterations: same.iterations,
        generated: g,
        tight,
        fine_tol,
        hard,
        agree,
        objective_rel,
        residual,
    })
}

/// Totals over many draws.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Draws.
    pub draws: usize,
    /// Draws whose statuses agree.
    pub agree: usize,
    /// Largest objective excess of the generated solver over clarabel.
    pub max_objective_rel: f64,
    /// Draws where the generated solver's objective is lower than
    /// clarabel's by more than 1e-8 (relative), with its point feasible to
    /// the residual reported: clarabel's "reference" stopped short there.
    pub below_reference: usize,
    /// The largest such shortfall of clarabel.
    pub max_below: f64,
    /// Largest relative residual.
    pub max_residual: f64,
    /// Draws where the generated solver took more iterations than clarabel.
    pub more_iterations: usize,
    /// Draws solved by both whose objectives were compared.
    pub solved: usize,
    /// Draws solved at 1e-8 that one solver could not take to 1e-10 (to
    /// [`Summary::fine_tol`]).
    pub hard: usize,
    /// The tolerance of the accuracy comparison (the draws' largest
    /// [`DrawCheck::fine_tol`]).
    pub fine_tol: f64,
}

impl Summary {
    /// Adds one draw.
    pub fn add(&mut self, c: &DrawCheck) {
        self.draws += 1;
        self.agree += usize::from(c.agree);
        if let Some(r) = c.objective_rel {
            self.max_objective_rel = self.max_objective_rel.max(r);
            if r < -1e-8 {
                self.below_reference += 1;
                self.max_below = self.max_below.max(-r);
            }
            self.solved += 1;
        }
        self.hard += usize::from(c.hard);
        self.fine_tol = self.fine_tol.max(c.fine_tol);
        if let Some(r) = c.residual {
            self.max_residual = self.max_residual.max(r);
        }
        self.more_iterations += usize::from(c.generated.iterations > c.clarabel_iterations);
    }

    /// The verdict line `cargo xtask verify` ends with.
    pub fn line(&self) -> String {
        format!(
            "agreement: {}/{} statuses, max objective rel diff {:.1e}, max residual {:.1e}",
            self.agree, self.draws, self.max_objective_rel, self.max_residual
        )
    }

    /// What the objective comparison covered.
    pub fn coverage(&self) -> String {
        format!(
            "objectives compared on {} draws solved to {:e} by both ({} with the generated objective below clarabel's, by up to {:.1e}); {} solved at 1e-8 but not to {:e} by one of them",
            self.solved, self.fine_tol, self.below_reference, self.max_below, self.hard, self.fine_tol
        )
    }
}
