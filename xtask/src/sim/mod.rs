//! `cargo xtask sim`: the thesis's cases flown in closed loop — the plant
//! (with drag and lift) guided by MPC over the generated solver or
//! clarabel — with a CSV of the trajectory, a JSON and a markdown summary
//! beside the thesis's numbers, and plots.

mod backend;
mod cases;
pub mod mc;
mod min_principle;
mod plot;
mod png;
mod record;
mod report;
mod rigid;
mod study;

use std::path::PathBuf;
use std::time::Instant;

use firmware::flight::{self, Outcome};
use firmware::guidance::{Config, Horizon, Ignition, Mpc, Phase, Planner, STAGES};

use crate::Failure;
use backend::{Clarabel, Timed};
pub(crate) use backend::{GeneratedF32Owned, GeneratedOwned};
use cases::{Case, Guidance};
use record::Recorder;

/// Arguments of `cargo xtask sim`.
#[derive(clap::Args)]
pub struct Args {
    /// The thesis's case: a (launch, Falcon 9, Earth), b (landing, Falcon 9,
    /// Earth), c (landing, Falcon 9, Mars), d (launch and landing, Falcon 9,
    /// Earth), e (launch and landing, Dummy Rocket, Mars); tpuf-study (table
    /// 5.16: the Dummy Rocket landing on Earth with TPUF 0.1 … 1.0 and the
    /// time-to-go horizon).
    /// min-principle-1d and min-principle-2d: the thesis's unconstrained
    /// Minimum Principle baselines (§3.3.1, §5.1), which go underground.
    /// b-rigid: case B flown by the 2-D rigid body (attitude control with the
    /// side thrusters; searches the smallest side-thrust limit that lands).
    #[arg(value_parser = ["a", "b", "c", "d", "e", "tpuf-study", "min-principle-1d", "min-principle-2d", "b-rigid"])]
    case: String,
    /// Solver back end of the guidance.
    #[arg(long, value_enum, default_value = "generated")]
    solver: SolverChoice,
    /// Horizon policy: `ttg` plans to the optimal arrival time (found once
    /// by a search over the horizon); `tpuf` is the thesis's decreasing
    /// horizon; `receding` the fixed one that never lands.
    #[arg(long, value_enum, default_value = "ttg")]
    horizon: HorizonChoice,
    /// Time Percentage Update Factor of `--horizon tpuf`, in (0, 1].
    #[arg(long, default_value_t = 0.2)]
    tpuf: f64,
    /// Guidance period (one solve per period), s (the thesis's "sim Δt").
    #[arg(long, default_value_t = 1.0)]
    period: f64,
    /// Fraction of the maximum thrust the guidance plans with (the rest is
    /// margin for the feedback), in (0, 1].
    #[arg(long, default_value_t = 0.95)]
    throttle: f64,
    /// Predict drag and lift along the previous plan (body upright) and hand
    /// them to the solver as a known acceleration per stage (`a_ext`); by
    /// default the guidance plans in vacuum, as the thesis's did.
    #[arg(long)]
    drag_guidance: bool,
    /// Fly without drag and lift in the plant.
    #[arg(long)]
    no_aero: bool,
    /// When the landing burn lights: `now` at the start of the landing phase
    /// (the thesis), or `free` at the propellant-optimal instant, coasting
    /// with the engine off until then (the thesis's further-work item 1;
    /// `--horizon ttg` only). It pays with a throttle floor
    /// (`--min-throttle`): without one a plan can coast inside itself.
    #[arg(long, value_enum, default_value = "now")]
    ignition: IgnitionChoice,
    /// Lowest throttle of the lit engine, as a fraction of the vehicle's
    /// maximum thrust, in [0, 1) (default: the vehicle's, 0 for both thesis
    /// vehicles). The plant cannot burn below it, and the guidance plans
    /// with the exact lower-bound cone of `spec/landing_n150.toml`. E.g.
    /// 0.04 is one Falcon 9 engine of nine at 40 %.
    #[arg(long, value_name = "FRACTION")]
    min_throttle: Option<f64>,
    /// b-rigid only: fly this side-thrust limit (kN per thruster) instead
    /// of searching for the smallest that lands.
    #[arg(long, value_name = "KN")]
    side_thrust: Option<f64>,
    /// Output directory (default `target/sim/<case>-<solver>-<horizon>`,
    /// with a suffix per option that changes the flight, e.g.
    /// `b-generated-ttg-no-aero`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Solver back ends.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverChoice {
    /// The no_std solvers generated from spec/landing_n150.toml and
    /// spec/launch_n150.toml.
    Generated,
    /// clarabel 0.11 on the same specs.
    Clarabel,
    /// The f32 solver generated from spec/landing_f32_n150.toml
    /// (landing_n150 in single precision, its KKT factorisation in f64):
    /// landings only (cases b and c, tpuf-study).
    #[value(name = "generated-f32")]
    GeneratedF32,
}

impl SolverChoice {
    fn name(self) -> &'static str {
        match self {
            SolverChoice::Generated => "generated",
            SolverChoice::Clarabel => "clarabel",
            SolverChoice::GeneratedF32 => "generated-f32",
        }
    }
}

/// Horizon policies.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum HorizonChoice {
    /// Time to go: plan to the optimal arrival time.
    Ttg,
    /// Decreasing horizon with the thesis's TPUF.
    Tpuf,
    /// Fixed horizon (hovers).
    Receding,
}

/// When the landing burn lights.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IgnitionChoice {
    /// At the start of the landing phase.
    Now,
    /// At the propellant-optimal instant (engines off until then).
    Free,
}

impl From<IgnitionChoice> for Ignition {
    fn from(c: IgnitionChoice) -> Self {
        match c {
            IgnitionChoice::Now => Ignition::Now,
            IgnitionChoice::Free => Ignition::Free,
        }
    }
}

/// One closed-loop flight and everything measured about it.
pub struct Run {
    /// The case.
    pub case: Case,
    /// Solver back end.
    pub solver: SolverChoice,
    /// Horizon policy.
    pub policy: Horizon,
    /// Guidance period, s.
    pub period: f64,
    /// Fraction of the maximum thrust planned with.
    pub throttle: f64,
    /// Aerodynamics in the plant.
    pub aero: bool,
    /// When the landing burn was to light.
    pub ignition: Ignition,
    /// Free ignition: the instant the engine lit, when the search delayed
    /// it past the start of the landing phase.
    pub ignited: Option<f64>,
    /// The outcome.
    pub outcome: Outcome,
    /// The log.
    pub log: Recorder,
    /// Every solve, timed.
    pub solves: Vec<backend::SolveRecord>,
    /// Wall-clock time of the flight, s.
    pub wall: f64,
    /// The open-loop optimum of the landing from where the landing phase
    /// began: (propellant kg, time below 50 m s), if a landing was flown.
    pub open_loop: Option<(f64, f64)>,
}

fn policy(args: &Args) -> Result<Horizon, Failure> {
    Ok(match args.horizon {
        HorizonChoice::Ttg => Horizon::TimeToGo,
        HorizonChoice::Receding => Horizon::Receding,
        HorizonChoice::Tpuf => {
            if !(args.tpuf > 0.0 && args.tpuf <= 1.0) {
                return Err(Failure::Input(
                    codegen::diag::Diagnostic::new(format!("--tpuf {} is outside (0, 1]", args.tpuf))
                        .with_help("the thesis's value is 0.2 (table 5.6); its study spans 0.1 to 1.0 (table 5.16)"),
                ));
            }
            Horizon::Tpuf(args.tpuf)
        }
    })
}

/// `--period`: a guidance period in (0, 10] s.
pub(crate) fn check_period(period: f64) -> Result<(), Failure> {
    if period > 0.0 && period <= 10.0 {
        return Ok(());
    }
    Err(Failure::Input(
        codegen::diag::Diagnostic::new(format!("--period {period} is outside (0, 10] s"))
            .with_help("the thesis re-plans once per second (table 5.6: sim Δt 1 s)"),
    ))
}

/// `--min-throttle`: a throttle floor in [0, 1) of the maximum thrust.
pub(crate) fn check_min_throttle(floor: Option<f64>) -> Result<(), Failure> {
    match floor {
        Some(f) if !(0.0..1.0).contains(&f) => Err(Failure::Input(
            codegen::diag::Diagnostic::new(format!("--min-throttle {f} is outside [0, 1)")).with_help(
                "a fraction of the vehicle's maximum thrust, e.g. 0.04 for one Falcon 9 engine of nine at 40 %",
            ),
        )),
        _ => Ok(()),
    }
}

/// `--ignition free` needs the time-to-go horizon.
pub(crate) fn check_ignition(ignition: IgnitionChoice, policy: Horizon) -> Result<(), Failure> {
    if ignition == IgnitionChoice::Free && policy != Horizon::TimeToGo {
        return Err(Failure::Input(
            codegen::diag::Diagnostic::new(format!("--ignition free needs --horizon ttg, not {}", policy.name()))
                .with_help(
                    "the ignition search scores each delay by the arrival-time search of the time-to-go horizon",
                ),
        ));
    }
    Ok(())
}

/// The output directory's suffix for a throttle floor, free ignition and a
/// guidance period other than the thesis's 1 s (empty for the thesis's
/// configuration), so a variant never overwrites the thesis's flight.
pub(crate) fn variant_suffix(floor: Option<f64>, ignition: IgnitionChoice, period: f64) -> String {
    let mut name = floor.map_or(String::new(), |f| format!("-floor{f}"));
    if ignition == IgnitionChoice::Free {
        name.push_str("-ignition-free");
    }
    if period != 1.0 {
        name.push_str(&format!("-period{period}"));
    }
    name
}

/// `sim`'s default output directory name: case, back end, horizon (with
/// its fraction for TPUF) and a suffix per option that changes the flight.
fn default_out_name(case: &str, args: &Args, policy: Horizon) -> String {
    let mut name = format!("{case}-{}-{}", args.solver.name(), policy.name());
    if let Horizon::Tpuf(f) = policy {
        name.push_str(&format!("{f}"));
    }
    name.push_str(&variant_suffix(args.min_throttle, args.ignition, args.period));
    if args.throttle != 0.95 {
        name.push_str(&format!("-throttle{}", args.throttle));
    }
    if args.drag_guidance {
        name.push_str("-drag-guidance");
    }
    if args.no_aero {
        name.push_str("-no-aero");
    }
    name
}

/// Flies `case` with `planner`.
fn fly_with<P: Planner>(
    case: &Case,
    guidance: &Guidance,
    aero: bool,
    planner: P,
) -> (Outcome, Recorder, Vec<backend::SolveRecord>, f64, Option<f64>) {
    let scenario = case.scenario(guidance, aero);
    let first = scenario.launch.or(scenario.landing);
    let (config, mission) = match first {
        Some(l) => (l.config, l.mission),
        None => (
            Config::thesis(100.0, 200.0),
            firmware::guidance::Mission {
                target: firmware::guidance::Target {
                    r: [0.0; 2],
                    v: [0.0; 2],
                },
                model: cases::model(&case.vehicle, &case.planet),
                limits: firmware::guidance::Limits::DEFAULT,
            },
        ),
    };
    let mut mpc = Mpc::new(config, mission);
    let mut timed = Timed::new(planner);
    let mut log = Recorder::new(case.vehicle.isp, guidance.period);
    let start = Instant::now();
    let outcome = flight::fly(&scenario, &mut mpc, &mut timed, &mut log);
    let wall = start.elapsed().as_secs_f64();
    (outcome, log, timed.solves, wall, mpc.ignition())
}

/// The open-loop free-final-time optimum of the landing from `outcome`'s
/// landing start, in vacuum (the physics the planner models; compare it
/// with a `--no-aero` flight): propellant and time spent below 50 m.
fn open_loop<P: Planner>(case: &Case, guidance: &Guidance, outcome: &Outcome, planner: &mut P) -> Option<(f64, f64)> {
    let start = outcome.landing_start?;
    let scenario = case.scenario(
        &Guidance {
            policy: Horizon::TimeToGo,
            period: guidance.period,
            throttle: 1.0,
            drag: false,
            ignition: guidance.ignition,
        },
        false,
    );
    let leg = scenario.landing?;
    let mut mpc = Mpc::new(leg.config, leg.mission);
    let est = firmware::guidance::Estimate {
        r: [start.state.x, start.state.z],
        v: [start.state.vx, start.state.vz],
        m: start.state.m,
    };
    let search = mpc.begin(planner, Phase::Landing, leg.config, leg.mission, start.t, &est)?;
    let _ = mpc.update(planner, start.t, &est);
    let plan = mpc.plan()?;
    // Time from the last crossing of 50 m (going down) to the end.
    let mut below = 0.0;
    for k in (0..STAGES).rev() {
        let (z0, z1) = (plan.r[k][1], plan.r[k + 1][1]);
        if z0 >= 50.0 {
            let w = if z0 > z1 { (z0 - 50.0) / (z0 - z1) } else { 0.0 };
            below = plan.dt * ((STAGES - k) as f64 - w);
            break;
        }
        below = plan.dt * (STAGES - k) as f64;
    }
    Some((search.propellant, below))
}

/// The error for a case with a launch flown by the f32 landing solver
/// (`sim --solver generated-f32`, `pil landing_f32_n150`), with `help`.
pub(crate) fn f32_has_no_launch(case: &str, help: &str) -> Failure {
    Failure::Input(
        codegen::diag::Diagnostic::new(format!(
            "case {case} has a launch, and the f32 solver (spec/landing_f32_n150.toml) plans landings only"
        ))
        .with_help(help),
    )
}

/// Flies one case as the arguments say.
pub fn run_case(case: &Case, solver: SolverChoice, guidance: Guidance, aero: bool) -> Result<Run, Failure> {
    let (policy, period) = (guidance.policy, guidance.period);
    if solver == SolverChoice::GeneratedF32 && case.scenario(&guidance, aero).launch.is_some() {
        return Err(f32_has_no_launch(
            case.id,
            "fly case b or c with `--solver generated-f32`, or case a, d or e with `--solver generated`",
        ));
    }
    let ((outcome, log, solves, wall, ignited), open) = match solver {
        SolverChoice::Generated => {
            let flown = fly_with(case, &guidance, aero, GeneratedOwned::new());
            let open = open_loop(case, &guidance, &flown.0, &mut GeneratedOwned::new());
            (flown, open)
        }
        SolverChoice::GeneratedF32 => {
            let flown = fly_with(case, &guidance, aero, GeneratedF32Owned::new());
            let open = open_loop(case, &guidance, &flown.0, &mut GeneratedF32Owned::new());
            (flown, open)
        }
        SolverChoice::Clarabel => {
            let root = crate::cross::workspace_root();
            let flown = fly_with(case, &guidance, aero, Clarabel::load(&root)?);
            let open = open_loop(case, &guidance, &flown.0, &mut Clarabel::load(&root)?);
            (flown, open)
        }
    };
    Ok(Run {
        case: *case,
        solver,
        policy,
        period,
        throttle: guidance.throttle,
        aero,
        ignition: guidance.ignition,
        ignited,
        outcome,
        log,
        solves,
        wall,
        open_loop: open,
    })
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    if args.case == "b-rigid" {
        return rigid::run(args);
    }
    if matches!(args.case.as_str(), "min-principle-1d" | "min-principle-2d") {
        return min_principle::run(&args.case, args.out.as_deref());
    }
    if args.case == "tpuf-study" {
        let dir = args
            .out
            .clone()
            .unwrap_or_else(|| crate::cross::workspace_root().join("target/sim/tpuf-study"));
        return study::run(args.solver, args.period, &dir);
    }
    let Some(mut case) = cases::find(&args.case) else {
        return Err(Failure::Failed(format!("no case `{}`", args.case)));
    };
    check_min_throttle(args.min_throttle)?;
    if let Some(f) = args.min_throttle {
        case.vehicle.min_throttle = f;
    }
    check_period(args.period)?;
    let policy = policy(args)?;
    if !(args.throttle > 0.0 && args.throttle <= 1.0) {
        return Err(Failure::Input(
            codegen::diag::Diagnostic::new(format!("--throttle {} is outside (0, 1]", args.throttle))
                .with_help("e.g. 0.95: plan with 95 % of the maximum thrust, keep 5 % for the feedback"),
        ));
    }
    check_ignition(args.ignition, policy)?;
    let guidance = Guidance {
        policy,
        period: args.period,
        throttle: args.throttle,
        drag: args.drag_guidance,
        ignition: args.ignition.into(),
    };
    let run = run_case(&case, args.solver, guidance, !args.no_aero)?;
    let out = args.out.clone().unwrap_or_else(|| {
        crate::cross::workspace_root()
            .join("target/sim")
            .join(default_out_name(case.id, args, policy))
    });
    report::write(&run, &out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    fn out_name(argv: &[&str]) -> String {
        let cli = Cli::try_parse_from(argv).unwrap_or_else(|e| panic!("{e}"));
        let Ok(policy) = policy(&cli.args) else {
            panic!("{argv:?}: no horizon")
        };
        default_out_name(&cli.args.case, &cli.args, policy)
    }

    #[test]
    fn each_option_that_changes_the_flight_names_its_own_directory() {
        assert_eq!(out_name(&["sim", "b"]), "b-generated-ttg");
        assert_eq!(out_name(&["sim", "b", "--no-aero"]), "b-generated-ttg-no-aero");
        assert_eq!(
            out_name(&[
                "sim",
                "e",
                "--min-throttle",
                "0.3",
                "--ignition",
                "free",
                "--period",
                "0.25"
            ]),
            "e-generated-ttg-floor0.3-ignition-free-period0.25"
        );
        assert_eq!(
            out_name(&["sim", "c", "--solver", "clarabel", "--horizon", "tpuf", "--tpuf", "0.5"]),
            "c-clarabel-tpuf0.5"
        );
        assert_eq!(
            out_name(&["sim", "b", "--solver", "generated-f32"]),
            "b-generated-f32-ttg"
        );
        assert_eq!(
            out_name(&["sim", "d", "--drag-guidance", "--throttle", "0.9"]),
            "d-generated-ttg-throttle0.9-drag-guidance"
        );
    }
}
