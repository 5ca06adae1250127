//! `cargo xtask solve`: one spec, one parameter set, one solve.

use std::path::{Path, PathBuf};

use codegen::diag::{Diagnostic, SourceFile};
use codegen::oracle::{self, OracleSettings};
use codegen::params::ParamValues;
use codegen::problem::{Cone, ConicProblem};
use codegen::solution::{objective, primal_residual};
use codegen::spec;
use codegen::template::ProblemTemplate;
use serde_json::json;

use crate::Failure;

/// Arguments of `cargo xtask solve`.
#[derive(clap::Args)]
pub struct Args {
    /// The spec file, e.g. `spec/landing_n150.toml`.
    spec: PathBuf,
    /// Set one parameter, e.g. `--param dt=0.5` or `--param r0=[100,2000]`
    /// (repeatable; applied after `--params` files).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    param: Vec<String>,
    /// A TOML file of `name = value` lines, e.g. `spec/params/case_b.toml`
    /// (repeatable; later files win).
    #[arg(long = "params", value_name = "FILE.toml")]
    params: Vec<PathBuf>,
    /// Solve `cargo xtask verify`'s draw I (with `--seed`) instead of the
    /// defaults: the draw a verify line names, to look at it again.
    #[arg(long, value_name = "I", conflicts_with_all = ["param", "params"])]
    draw: Option<usize>,
    /// Seed of `--draw`, as `verify --seed`.
    #[arg(long, default_value_t = 1, requires = "draw")]
    seed: u64,
    /// Also write status, objective, outputs and every variable by stage
    /// to this JSON file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// The solver back end: clarabel, or the solver `cargo xtask gen`
    /// generated from this spec (its own iterations and timing).
    #[arg(long, value_enum, default_value = "clarabel")]
    solver: SolverChoice,
    /// Gap and feasibility tolerance handed to the solver (either back
    /// end). Default: the spec's `[options]` (`tol_gap_abs`, `tol_gap_rel`,
    /// `tol_feas`, each defaulting to 1e-8, clarabel's; a generated f32
    /// solver runs at its own 1e-6 where 1e-8 is left, and says so).
    #[arg(long)]
    tol: Option<f64>,
    /// Iteration limit. Default: the spec's `max_iter`, else 200.
    #[arg(long)]
    max_iter: Option<u32>,
    /// Print the solver's iteration log.
    #[arg(long)]
    verbose: bool,
    #[cfg(feature = "solvers")]
    #[command(flatten)]
    correctors: crate::verify::Correctors,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SolverChoice {
    /// clarabel 0.11, the reference solver.
    Clarabel,
    /// The no_std solver generated from the spec.
    Generated,
}

/// The tolerances and iteration limit of a solve, for either back end:
/// `--tol` and `--max-iter` where given, else the spec's `[options]`, else
/// clarabel's defaults (1e-8, 200 iterations). The generated back end takes
/// them as f64 settings (`Settings::from_f64`: an f32 solver rounds them,
/// and one left at 1e-8 becomes f32's own default, 1e-6).
fn limits(args: &Args, t: &ProblemTemplate) -> OracleSettings {
    let mut s = OracleSettings::for_spec(&t.options);
    if let Some(tol) = args.tol {
        (s.tol_gap_abs, s.tol_gap_rel, s.tol_feas) = (tol, tol, tol);
    }
    if let Some(m) = args.max_iter {
        s.max_iter = m;
    }
    s.verbose = args.verbose;
    s
}

/// What either back end returned.
struct Outcome {
    solver: String,
    status: String,
    solved: bool,
    iterations: u32,
    objective: f64,
    solve_time: f64,
    x: Vec<f64>,
}

// the bootstrap build (no `solvers`) solves with clarabel only
#[cfg_attr(not(feature = "solvers"), allow(unused_variables))]
fn solve_with(args: &Args, t: &ProblemTemplate, values: &ParamValues, prob: &ConicProblem) -> Result<Outcome, Failure> {
    let lim = limits(args, t);
    match args.solver {
        SolverChoice::Clarabel => {
            let res = oracle::solve(prob, &lim);
            Ok(Outcome {
                solver: format!("clarabel 0.11.1, {}", lim.describe_tolerances()),
                status: format!("{:?}", res.status),
                solved: res.status.is_solved(),
                iterations: res.iterations,
                objective: res.objective,
                solve_time: res.solve_time,
                x: res.x,
            })
        }
        #[cfg(not(feature = "solvers"))]
        SolverChoice::Generated => Err(Failure::Failed(
            "this xtask was built without the generated solvers (feature `solvers`)".into(),
        )),
        #[cfg(feature = "solvers")]
        SolverChoice::Generated => {
            let correctors = args.correctors.for_spec(t)?;
            let mut solver = crate::verify::solver_for(&t.name)?;
            let settings = generated_solver::ipm::Settings::<f64> {
                tol_gap_abs: lim.tol_gap_abs,
                tol_gap_rel: lim.tol_gap_rel,
                tol_feas: lim.tol_feas,
                max_iter: lim.max_iter,
                max_centrality_correctors: correctors,
                on_iteration: args.verbose.then_some(print_iteration as fn(&_)),
                ..Default::default()
            };
            if args.verbose {
                println!(
                    "iter    pcost           dcost           gap       pres      dres      k/t       mu        step"
                );
            }
            let slices: Vec<&[f64]> = values.values.iter().map(Vec::as_slice).collect();
            let start = std::time::Instant::now();
            let info = solver.solve_dyn(&slices, &settings);
            let solve_time = start.elapsed().as_secs_f64();
            let x = solver.primal_f64();
            let status = format!("{:?}", info.status);
            let solved = matches!(status.as_str(), "Solved" | "AlmostSolved");
            // what the solver runs at: an f32 one takes its own default
            // where the f64 default is asked (`Settings::from_f64`)
            let ran = match t.options.scalar {
                codegen::template::Scalar::F64 => lim,
                codegen::template::Scalar::F32 => {
                    let s32 = generated_solver::ipm::Settings::<f32>::from_f64(&settings);
                    // the f32 value's shortest decimal (1e-6, not 9.99…e-7)
                    let wide = |v: f32| v.to_string().parse().unwrap_or(f64::from(v));
                    OracleSettings {
                        tol_gap_abs: wide(s32.tol_gap_abs),
                        tol_gap_rel: wide(s32.tol_gap_rel),
                        tol_feas: wide(s32.tol_feas),
                        ..lim
                    }
                }
            };
            Ok(Outcome {
                solver: format!(
                    "generated (generated-solver/src/{}), {}",
                    t.name,
                    ran.describe_tolerances()
                ),
                status,
                solved,
                iterations: info.iterations,
                objective: objective(prob, &x),
                solve_time,
                x,
            })
        }
    }
}

/// One row of the generated solver's iteration log (`--verbose`), in the
/// columns of clarabel's.
#[cfg(feature = "solvers")]
fn print_iteration(i: &generated_solver::ipm::Info<f64>) {
    println!(
        "{:>4}  {:+.8e}  {:+.8e}  {:.2e}  {:.2e}  {:.2e}  {:.2e}  {:.2e}  {}",
        i.iterations,
        i.cost_primal,
        i.cost_dual,
        i.gap_abs.min(i.gap_rel),
        i.res_primal,
        i.res_dual,
        i.ktratio,
        i.mu,
        if i.iterations == 0 {
            "------".to_string()
        } else {
            format!("{:.2e}", i.step_length)
        }
    );
}

/// Loads a spec and a parameter set from command-line arguments.
pub fn load(
    spec_path: &Path,
    files: &[PathBuf],
    args: &[String],
) -> Result<(ProblemTemplate, ParamValues), Diagnostic> {
    let t = spec::load(spec_path)?;
    let mut values = ParamValues::defaults(&t.params);
    for f in files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| Diagnostic::new(format!("cannot read parameter file `{}`: {e}", f.display())))?;
        values.apply_file(&t.params, &SourceFile::new(f.display().to_string(), text))?;
    }
    for a in args {
        values.apply_arg(&t.params, a)?;
    }
    Ok((t, values))
}

fn fmt_value(v: &[f64]) -> String {
    let one = |x: f64| {
        if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) {
            format!("{x:.6e}")
        } else {
            format!("{x:.6}")
        }
    };
    match v {
        [x] => one(*x),
        _ => format!("[{}]", v.iter().map(|&x| one(x)).collect::<Vec<_>>().join(", ")),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    if let Some(tol) = args.tol.filter(|t| !(t.is_finite() && *t > 0.0 && *t < 1.0)) {
        return Err(Failure::Input(Diagnostic::new(format!(
            "`--tol {tol}` must be between 0 and 1"
        ))));
    }
    if args.max_iter == Some(0) {
        return Err(Failure::Input(Diagnostic::new(
            "`--max-iter 0`: give at least one iteration",
        )));
    }
    let (t, mut values) = load(&args.spec, &args.params, &args.param)?;
    if let Some(i) = args.draw {
        values = codegen::draws::draw(&t.params, args.seed, i);
    }
    let prob = t.instantiate(&values)?;
    let lim = limits(args, &t);
    let res = solve_with(args, &t, &values, &prob)?;

    let count = |f: fn(&Cone) -> bool| prob.cones.iter().filter(|c| f(c)).map(Cone::dim).sum::<usize>();
    let socs = prob.cones.iter().filter(|c| matches!(c, Cone::Soc(_))).count();
    println!("spec        {} ({}, N = {})", args.spec.display(), t.name, t.stages);
    println!(
        "problem     {} variables, {} rows: {} equality, {} inequality, {} in {socs} second-order cones; nnz(A) = {}, nnz(P) = {}",
        t.num_cols(),
        t.num_rows(),
        count(|c| matches!(c, Cone::Zero(_))),
        count(|c| matches!(c, Cone::Nonneg(_))),
        count(|c| matches!(c, Cone::Soc(_))),
        prob.a.nnz(),
        prob.p.nnz()
    );
    println!("solver      {}", res.solver);
    println!("status      {}", res.status);
    println!("iterations  {}", res.iterations);
    println!("objective   {:.10e}", res.objective);
    println!("solve time  {:.3} ms", res.solve_time * 1e3);
    let outputs = if res.solved {
        let residual = primal_residual(&prob, &res.x);
        println!("residual    {residual:.3e} (max violation of Ax + s = b, s in K)");
        let outs = t.outputs(&values, &res.x);
        if !outs.is_empty() {
            println!("outputs");
            let w = outs.iter().map(|o| o.name.len()).max().unwrap_or(0);
            for o in &outs {
                let unit = o.unit.as_deref().map(|u| format!(" {u}")).unwrap_or_default();
                match o.first_stage {
                    None => println!("  {:w$}  {}{unit}", o.name, fmt_value(&o.values[0])),
                    Some(first) => println!(
                        "  {:w$}  stages {first}..={}: first {}, last {}{unit}",
                        o.name,
                        first + o.values.len() as i64 - 1,
                        fmt_value(&o.values[0]),
                        fmt_value(o.values.last().map_or(&[][..], |v| v))
                    ),
                }
            }
        }
        Some((outs, residual))
    } else {
        None
    };

    if let Some(path) = &args.json {
        let vars: serde_json::Map<String, serde_json::Value> = t
            .vars
            .iter()
            .enumerate()
            .map(|(i, v)| {
                (
                    v.name.clone(),
                    json!({ "first_stage": v.stages.first, "unit": v.unit, "values": t.var_values(i, &res.x) }),
                )
            })
            .collect();
        let params: serde_json::Map<String, serde_json::Value> = t
            .params
            .iter()
            .zip(&values.values)
            .map(|(d, v)| (d.name.clone(), json!(v)))
            .collect();
        let doc = json!({
            "spec": args.spec.display().to_string(),
            "problem": t.name,
            "stages": t.stages,
            "solver": res.solver,
            "tolerance": lim.tol_feas,
            "tolerances": { "gap_abs": lim.tol_gap_abs, "gap_rel": lim.tol_gap_rel, "feas": lim.tol_feas },
            "max_iter": lim.max_iter,
            "status": res.status,
            "iterations": res.iterations,
            "objective": res.objective,
            "objective_recomputed": objective(&prob, &res.x),
            "solve_time_s": res.solve_time,
            "primal_residual": outputs.as_ref().map(|o| o.1),
            "outputs": outputs.as_ref().map(|o| &o.0),
            "parameters": params,
            "variables": vars,
        });
        let text = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Failed(e.to_string()))?;
        std::fs::write(path, text + "\n")
            .map_err(|e| Failure::Failed(format!("cannot write `{}`: {e}", path.display())))?;
        println!("wrote       {}", path.display());
    }
    if res.solved {
        Ok(())
    } else {
        Err(Failure::Failed(format!("the problem did not solve: {}", res.status)))
    }
}
