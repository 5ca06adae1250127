//! `cargo xtask sim b-rigid`: case B (Falcon 9 first stage, Earth, from
//! (10 km, 20 km) at rest) flown by the 2-D rigid body (thesis §3.1.8)
//! instead of the point mass: the MPC's thrust direction is the reference
//! of an attitude controller driving the side thrusters
//! ([`firmware::attitude`]), the main engine pushes along the actual body
//! axis ([`firmware::rigid_flight`]).
//!
//! The plans are those of `spec/landing_limits_n150.toml`
//! ([`firmware::guidance::GeneratedLimits`]): the point mass's landing with
//! the thrust within [`APPROACH_TILT`] of vertical and turning at most
//! `rate_max` (0.1 rad/s), so the planned direction never flips and turns
//! no faster than a body can. The point mass's own plans
//! (`landing_n150`: coast, then thrust anywhere above the horizon, turning
//! instantly) ask for 180° turns; the command flies them too, for
//! comparison. The approach ends at a gate [`GATE_HEIGHT`] above the pad,
//! descending vertically; the terminal leg plans within [`TERMINAL_TILT`]
//! of vertical, so the body touches down upright.
//!
//! The side-thrust limit is a field of the flown vehicle, not a constant:
//! the command first flies the vehicle's own (1 % of one engine), then, if
//! that fails, searches for the smallest limit that lands (a coarse grid in
//! multiples of one engine's thrust, then bisection in log scale), flies
//! the grid's larger limits too (landing is not monotone in the limit) and
//! writes the outputs of the landing at the limit found: `trajectory.csv`
//! (with θ, ω, TL, TR), `scan.csv` (every limit flown), `summary.json`,
//! `summary.md` (beside the point-mass run and the thesis's case B),
//! `path.svg` (with the body axis drawn at intervals) and `states.svg`.
//! `--side-thrust KN` flies one limit instead.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use firmware::attitude::{AttitudeGains, Design};
use firmware::flight::End;
use firmware::guidance::{Decision, Horizon, Limits, Mpc, Planner, Search};
use firmware::plant::{RigidBody2, RigidCmd, RigidState2};
use firmware::rigid_flight::{self, Gate, RigidLog, RigidOutcome, RigidScenario, Steering};
use plotters::prelude::*;
use serde_json::json;

use super::backend::{Clarabel, ClarabelLimits, GeneratedLimitsOwned, GeneratedOwned, SolveRecord, Timed};
use super::cases::{self, Case, Guidance};
use super::plot::{fail, pad_legend_present, range};
use super::record::BurnTally;
use super::{Args, SolverChoice};
use crate::Failure;

/// Touchdown counts as a landing within these (the point-mass target).
const MAX_DISTANCE: f64 = 0.5;
/// Largest touchdown speed, m/s.
const MAX_SPEED: f64 = 0.5;
/// Largest tilt from vertical at touchdown, rad (2°).
const MAX_TILT: f64 = 0.034_906_585;
/// Largest angular rate at touchdown, rad/s (0.5°/s).
const MAX_RATE: f64 = 0.008_726_646;

/// Sample period of the attitude controller, s (50 Hz).
const CONTROL_PERIOD: f64 = 0.02;

/// One plant step.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    state: RigidState2,
    applied: RigidCmd,
    theta_ref: f64,
}

/// Everything a rigid-body flight logged.
#[derive(Default)]
struct Recorder {
    /// The flown plans, measured with the vehicle's specific impulse for
    /// one guidance period each.
    tally: BurnTally,
    samples: Vec<Sample>,
    notes: Vec<(f64, String)>,
    search: Option<Search>,
    holding_noted: bool,
}

impl RigidLog for Recorder {
    fn sample(&mut self, t: f64, state: &RigidState2, applied: RigidCmd, theta_ref: f64) {
        self.samples.push(Sample {
            t,
            state: *state,
            applied,
            theta_ref,
        });
    }

    fn decision(&mut self, t: f64, decision: &Decision, mpc: &Mpc) {
        if matches!(decision, Decision::Replanned { .. } | Decision::Retimed { .. })
            && let Some(p) = mpc.plan()
        {
            self.tally.add(t, p);
        }
        let text = match decision {
            Decision::Replanned { .. } => {
                self.holding_noted = false;
                return;
            }
            Decision::Retimed { horizon, failed, .. } => {
                format!(
                    "arrival time infeasible ({:?}): arriving later, horizon {horizon:.2} s",
                    failed.status
                )
            }
            Decision::KeptLastPlan { horizon, report } => format!(
                "solve with horizon {horizon:.2} s failed ({:?}): flying the last feasible plan",
                report.status
            ),
            Decision::NoPlan { horizon, report } => format!(
                "solve with horizon {horizon:.2} s failed ({:?}) and there is no plan: engine off",
                report.status
            ),
            Decision::Holding => {
                if self.holding_noted {
                    return;
                }
                self.holding_noted = true;
                "horizon below the guidance period: flying the last plan to its end".to_string()
            }
        };
        self.notes.push((t, text));
    }

    fn phase(&mut self, t: f64, s: &RigidState2, search: Option<&Search>) {
        let mut text = format!(
            "landing begins at x {:.1} m, z {:.1} m, v ({:.2}, {:.2}) m/s, θ {:.1}°, m {:.0} kg",
            s.x,
            s.z,
            s.vx,
            s.vz,
            s.theta.to_degrees(),
            s.m
        );
        if let Some(r) = search {
            let _ = write!(
                text,
                "; optimal time to go {:.2} s ({:.0} kg of propellant, {} solves)",
                r.horizon, r.propellant, r.solves
            );
            self.search = Some(*r);
        }
        self.notes.push((t, text));
    }
}

/// One rigid-body landing.
struct Flight {
    /// Side-thrust limit flown, N (each thruster).
    side: f64,
    outcome: RigidOutcome,
    log: Recorder,
    solves: Vec<SolveRecord>,
    wall: f64,
}

/// Touchdown figures of a flight.
#[derive(Clone, Copy, Debug)]
struct Verdict {
    distance: f64,
    speed: f64,
    /// θ − π/2 at the end, rad.
    tilt: f64,
    omega: f64,
    propellant: f64,
    /// Largest |θ − θ_ref| while the main engine burnt, rad.
    max_error: f64,
    /// Median |θ − θ_ref| over the plant steps the main engine burnt, rad.
    median_error: f64,
    landed: bool,
}

fn verdict(f: &Flight) -> Verdict {
    let s = f.outcome.last.state;
    let distance = s.x.hypot(s.z);
    let speed = s.vx.hypot(s.vz);
    let tilt = firmware::attitude::wrap(s.theta - std::f64::consts::FRAC_PI_2);
    let mut errors: Vec<f64> = f
        .log
        .samples
        .iter()
        .filter(|x| x.applied.thrust > 0.0)
        .map(|x| firmware::attitude::wrap(x.theta_ref - x.state.theta).abs())
        .collect();
    let max_error = errors.iter().copied().fold(0.0, f64::max);
    errors.sort_by(f64::total_cmp);
    let median_error = errors.get(errors.len() / 2).copied().unwrap_or(0.0);
    Verdict {
        distance,
        speed,
        tilt,
        omega: s.omega,
        propellant: f.outcome.landing_start.state.m - s.m,
        max_error,
        median_error,
        landed: f.outcome.end == End::Touchdown
            && distance <= MAX_DISTANCE
            && speed <= MAX_SPEED
            && tilt.abs() <= MAX_TILT
            && s.omega.abs() <= MAX_RATE,
    }
}

/// Landing window of the rigid body, s (case B's point mass has 200 s): the
/// arrival time slips while the vacuum plans meet the drag of a tilted
/// body.
const WINDOW: f64 = 300.0;
/// Largest tilt of the planned thrust from vertical on the approach, rad
/// (60°).
const APPROACH_TILT: f64 = std::f64::consts::FRAC_PI_3;
/// The approach gate: this high above the pad, m …
const GATE_HEIGHT: f64 = 200.0;
/// … descending vertically at this speed, m/s.
const GATE_SPEED: f64 = 5.0;
/// Largest tilt of the planned thrust (and of the attitude reference) from
/// vertical on the terminal leg, rad (5°).
const TERMINAL_TILT: f64 = 0.087_266_463;
/// Gain of the velocity feedback `k (v_plan − v)` added to the plan's thrust
/// acceleration between solves, 1/s: the body drifts off each plan (lagging
/// attitude, thrust cut by cos(error), drag, the side thrusters' push), and
/// with this the 50 Hz loop pulls it back rather than the next solve.
const TRACK_GAIN: f64 = 0.5;
/// The terminal leg's reference blends to vertical over its last seconds, s.
const TERMINAL_BLEND: f64 = 2.0;

/// Which plans the rigid body flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Plans {
    /// `spec/landing_limits_n150.toml`: thrust within a tilt of vertical,
    /// turning at most `rate_max` (what the command flies).
    Limited,
    /// `spec/landing_n150.toml`, the point mass's plans (bang-off-bang,
    /// any direction above the horizon): the comparison.
    PointMass,
}

/// Case B as a rigid-body scenario with side thrusters of `side` N each,
/// starting upright at rest: an approach to the gate with the thrust within
/// [`APPROACH_TILT`] of vertical, then the terminal leg within
/// [`TERMINAL_TILT`].
fn scenario(case: &Case, guidance: &Guidance, aero: bool, side: f64) -> Result<RigidScenario, Failure> {
    let pm = case.scenario(guidance, aero);
    let Some(mut landing) = pm.landing else {
        return Err(Failure::Failed(format!("case {} has no landing", case.id)));
    };
    landing.config.max_time = WINDOW;
    // Whole-second retimes: the slower-turning body needs the slack (the
    // rigid flight was tuned with them).
    landing.config.retime_share = 1.0;
    if landing.config.policy == Horizon::TimeToGo {
        landing.config.horizon = WINDOW;
    }
    landing.mission.limits.tilt_max = APPROACH_TILT;
    let mut vehicle = case.vehicle;
    vehicle.side_thrust_max = side;
    let mut plant = RigidBody2::new(vehicle, case.planet);
    plant.aero = aero;
    let i = case.initial;
    // The plan's own tilt limit bounds the reference; no blend on the
    // approach (the gate is not the ground).
    let approach = Steering {
        blend_time: 0.0,
        track_gain: TRACK_GAIN,
        ..Steering::DEFAULT
    };
    let terminal = Steering {
        blend_time: TERMINAL_BLEND,
        tilt_max: TERMINAL_TILT,
        track_gain: TRACK_GAIN,
        ..Steering::DEFAULT
    };
    let mut config = landing.config;
    config.search_min = 1.0;
    config.horizon = 30.0;
    config.max_time = 60.0;
    Ok(RigidScenario {
        plant,
        initial: RigidState2 {
            x: i.x,
            z: i.z,
            vx: i.vx,
            vz: i.vz,
            theta: std::f64::consts::FRAC_PI_2,
            omega: 0.0,
            m: i.m,
        },
        landing,
        gains: AttitudeGains::DEFAULT,
        steering: approach,
        gate: Some(Gate {
            height: GATE_HEIGHT,
            speed: GATE_SPEED,
            config,
            limits: Limits {
                tilt_max: TERMINAL_TILT,
                ..landing.mission.limits
            },
            steering: terminal,
        }),
        control_period: CONTROL_PERIOD,
        max_step: CONTROL_PERIOD,
    })
}

fn fly_with<P: Planner>(scenario: &RigidScenario, planner: P) -> Flight {
    let leg = scenario.landing;
    let mut mpc = Mpc::new(leg.config, leg.mission);
    let mut timed = Timed::new(planner);
    let mut log = Recorder {
        tally: BurnTally::new(scenario.plant.vehicle.isp, leg.config.period),
        ..Recorder::default()
    };
    let start = Instant::now();
    let outcome = rigid_flight::fly(scenario, &mut mpc, &mut timed, &mut log);
    Flight {
        side: scenario.plant.vehicle.side_thrust_max,
        outcome,
        log,
        solves: timed.solves,
        wall: start.elapsed().as_secs_f64(),
    }
}

fn fly(
    case: &Case,
    solver: SolverChoice,
    guidance: &Guidance,
    aero: bool,
    side: f64,
    plans: Plans,
) -> Result<Flight, Failure> {
    let s = scenario(case, guidance, aero, side)?;
    let root = crate::cross::workspace_root();
    Ok(match (solver, plans) {
        (SolverChoice::Generated, Plans::Limited) => fly_with(&s, GeneratedLimitsOwned::new()),
        (SolverChoice::Generated, Plans::PointMass) => fly_with(&s, GeneratedOwned::new()),
        (SolverChoice::Clarabel, Plans::Limited) => fly_with(&s, ClarabelLimits::load(&root)?),
        (SolverChoice::Clarabel, Plans::PointMass) => fly_with(&s, Clarabel::load(&root)?),
        (SolverChoice::GeneratedF32, _) => return Err(f32_refused()),
    })
}

/// b-rigid flies the limits spec (spec/landing_limits_n150.toml), which has
/// no f32 twin.
fn f32_refused() -> Failure {
    Failure::Input(
        codegen::diag::Diagnostic::new("b-rigid flies landing_limits_n150, which has no f32 solver")
            .with_help("fly b-rigid with `--solver generated` or `--solver clarabel`"),
    )
}

/// The coarse grid of side-thrust limits, as fractions of one engine.
const GRID: [f64; 7] = [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0];

/// One side-thrust limit flown and how it ended.
fn report_line(side: f64, engine: f64, v: &Verdict) {
    eprintln!(
        "  side thrust {:>9.1} kN ({:>6.2} % of one engine): {} ({:.3} m, {:.3} m/s, tilt {:+.2}°, ω {:+.3}°/s)",
        1e-3 * side,
        100.0 * side / engine,
        if v.landed { "lands" } else { "fails" },
        v.distance,
        v.speed,
        v.tilt.to_degrees(),
        v.omega.to_degrees()
    );
}

/// The smallest side-thrust limit (N) that lands, from `default` up: the
/// default first, then multiples of one engine's thrust, then bisection in
/// log scale between the last failure and the first success. Returns every
/// flight tried (limit, verdict) and the landing at the smallest limit.
fn search(
    case: &Case,
    solver: SolverChoice,
    guidance: &Guidance,
    aero: bool,
) -> Result<(Vec<(f64, Verdict)>, Flight), Failure> {
    let engine = case.vehicle.thrust_per_engine;
    let default = case.vehicle.side_thrust_max;
    let mut tried = Vec::new();
    let attempt = |side: f64, tried: &mut Vec<(f64, Verdict)>| -> Result<Flight, Failure> {
        let f = fly(case, solver, guidance, aero, side, Plans::Limited)?;
        let v = verdict(&f);
        report_line(side, engine, &v);
        tried.push((side, v));
        Ok(f)
    };
    let first = attempt(default, &mut tried)?;
    if verdict(&first).landed {
        return Ok((tried, first));
    }
    let mut lo = default;
    let mut hi = None;
    for fraction in GRID {
        let side = fraction * engine;
        if side <= default {
            continue;
        }
        let f = attempt(side, &mut tried)?;
        if verdict(&f).landed {
            hi = Some(f);
            break;
        }
        lo = side;
    }
    let Some(mut best) = hi else {
        // Nothing lands: the outputs show the flight at the largest limit.
        let last = tried.last().map_or(default, |t| t.0);
        let f = fly(case, solver, guidance, aero, last, Plans::Limited)?;
        return Ok((tried, f));
    };
    // Bisection to 5 % (geometric mean of the bracket).
    while best.side / lo > 1.05 {
        let mid = (lo * best.side).sqrt();
        let f = attempt(mid, &mut tried)?;
        if verdict(&f).landed {
            best = f;
        } else {
            lo = mid;
        }
    }
    Ok((tried, best))
}

fn io(path: &Path, e: std::io::Error) -> Failure {
    Failure::Failed(format!("cannot write `{}`: {e}", path.display()))
}

fn write_file(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| io(path, e))
}

fn design_text(label: &str, d: &Design) -> String {
    format!(
        "| {label} | {:.4} | {:.3} | {:.2} | {:.3} | {:.3} | {:.2} | {:.3e} | {:.3e} |\n",
        d.alpha_max,
        d.omega_n,
        d.zeta,
        d.k,
        d.k_omega,
        d.linear_zone.to_degrees(),
        d.kp,
        d.kd
    )
}

/// Runs `cargo xtask sim b-rigid`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let Some(case) = cases::find("b") else {
        return Err(Failure::Failed("no case `b`".to_string()));
    };
    if args.solver == SolverChoice::GeneratedF32 {
        return Err(f32_refused());
    }
    if !(args.period > 0.0 && args.period <= 10.0) {
        return Err(Failure::Input(
            codegen::diag::Diagnostic::new(format!("--period {} is outside (0, 10] s", args.period))
                .with_help("the thesis re-plans once per second (table 5.6: sim Δt 1 s)"),
        ));
    }
    if !(args.throttle > 0.0 && args.throttle <= 1.0) {
        return Err(Failure::Input(
            codegen::diag::Diagnostic::new(format!("--throttle {} is outside (0, 1]", args.throttle))
                .with_help("e.g. 0.95: plan with 95 % of the maximum thrust, keep 5 % for the feedback"),
        ));
    }
    let guidance = Guidance {
        policy: super::policy(args)?,
        period: args.period,
        throttle: args.throttle,
        drag: args.drag_guidance,
        ignition: firmware::guidance::Ignition::Now,
    };
    let aero = !args.no_aero;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::cross::workspace_root().join("target/sim/b-rigid"));
    eprintln!("point mass (case B as `cargo xtask sim b`):");
    let pm = super::run_case(&case, args.solver, guidance, aero)?;
    let engine = case.vehicle.thrust_per_engine;
    let (tried, flight) = match args.side_thrust {
        Some(kn) if kn.is_finite() && kn >= 0.0 => {
            eprintln!("rigid body, side thrust {kn} kN:");
            let f = fly(&case, args.solver, &guidance, aero, 1e3 * kn, Plans::Limited)?;
            let v = verdict(&f);
            report_line(f.side, engine, &v);
            (vec![(f.side, v)], f)
        }
        Some(kn) => {
            return Err(Failure::Input(codegen::diag::Diagnostic::new(format!(
                "--side-thrust {kn} is not a force (kN, finite, not negative)"
            ))));
        }
        None => {
            eprintln!("rigid body, searching the smallest side-thrust limit that lands:");
            search(&case, args.solver, &guidance, aero)?
        }
    };
    // Every coarse-grid limit above the one found: does more authority
    // land too?
    let mut above = Vec::new();
    if args.side_thrust.is_none() && verdict(&flight).landed {
        eprintln!("rigid body, the larger limits of the grid:");
        for fraction in GRID {
            let side = fraction * engine;
            if side <= flight.side * (1.0 + 1e-9) || tried.iter().any(|t| (t.0 - side).abs() <= 1e-9 * side) {
                continue;
            }
            let f = fly(&case, args.solver, &guidance, aero, side, Plans::Limited)?;
            let v = verdict(&f);
            report_line(side, engine, &v);
            above.push((side, v));
        }
    }
    eprintln!(
        "rigid body at {:.1} kN flying the point mass's plans (landing_n150):",
        1e-3 * flight.side
    );
    let unlimited = verdict(&fly(
        &case,
        args.solver,
        &guidance,
        aero,
        flight.side,
        Plans::PointMass,
    )?);
    report_line(flight.side, engine, &unlimited);
    let study = Study {
        tried,
        above,
        unlimited,
    };
    write(&case, args, &guidance, aero, &pm, &study, &flight, &out)?;
    if verdict(&flight).landed {
        Ok(())
    } else {
        Err(Failure::Failed(format!(
            "no side-thrust limit up to {:.0} kN lands case B as a rigid body",
            1e-3 * flight.side
        )))
    }
}

/// The side-thrust limits flown.
struct Study {
    /// By the search (or the one asked for), in order.
    tried: Vec<(f64, Verdict)>,
    /// The coarse grid's limits above the one found.
    above: Vec<(f64, Verdict)>,
    /// The limit found, flying the point mass's plans.
    unlimited: Verdict,
}

#[allow(clippy::too_many_arguments)]
fn write(
    case: &Case,
    args: &Args,
    guidance: &Guidance,
    aero: bool,
    pm: &super::Run,
    study: &Study,
    flight: &Flight,
    dir: &PathBuf,
) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut csv = String::from("t,x,z,vx,vz,theta,omega,m,thrust,thrust_x,thrust_z,TL,TR,theta_ref\n");
    for s in &flight.log.samples {
        let st = s.state;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.t,
            st.x,
            st.z,
            st.vx,
            st.vz,
            st.theta,
            st.omega,
            st.m,
            s.applied.thrust,
            s.applied.thrust * st.theta.cos(),
            s.applied.thrust * st.theta.sin(),
            s.applied.left,
            s.applied.right,
            s.theta_ref
        );
    }
    write_file(&dir.join("trajectory.csv"), &csv)?;
    let engine = case.vehicle.thrust_per_engine;
    let mut scan = String::from(
        "flown_by,side_thrust_n,percent_of_engine,landed,distance_m,speed_m_s,tilt_deg,omega_deg_s,propellant_kg,max_error_deg\n",
    );
    let rows: Vec<(&str, f64, Verdict)> = study
        .tried
        .iter()
        .map(|(s, v)| ("search", *s, *v))
        .chain(study.above.iter().map(|(s, v)| ("grid", *s, *v)))
        .chain([("point-mass plans", flight.side, study.unlimited)])
        .collect();
    for (by, side, v) in &rows {
        let _ = writeln!(
            scan,
            "{by},{side},{},{},{},{},{},{},{},{}",
            100.0 * side / engine,
            v.landed,
            v.distance,
            v.speed,
            v.tilt.to_degrees(),
            v.omega.to_degrees(),
            v.propellant,
            v.max_error.to_degrees()
        );
    }
    write_file(&dir.join("scan.csv"), &scan)?;
    let v = verdict(flight);
    let default = case.vehicle.side_thrust_max;
    let default_v = if args.side_thrust.is_none() {
        study.tried.first().map(|t| t.1)
    } else {
        None
    };
    let sc = scenario(case, guidance, aero, flight.side)?;
    let att = sc.attitude();
    let d_wet = att.design(case.initial.m);
    let d_end = att.design(flight.outcome.last.state.m);
    let pf = super::report::figures(pm);
    let pm_last = pm.outcome.last;
    let last = flight.outcome.last;
    let solve_ms: Vec<f64> = flight.solves.iter().map(|s| 1e3 * s.seconds).collect();
    let (solve_median, solve_max) = super::report::median_max(&solve_ms);
    let plans_json = json!({"spec": "landing_limits_n150", "tilt_max_deg": sc.landing.mission.limits.tilt_max.to_degrees(),
        "rate_max_deg_s": sc.landing.mission.limits.rate_max.to_degrees(), "v_max_m_s": sc.landing.mission.limits.v_max,
        "window_s": sc.landing.config.max_time});
    let gate_json = json!({"height_m": GATE_HEIGHT, "speed_m_s": GATE_SPEED, "terminal_tilt_max_deg": TERMINAL_TILT.to_degrees(),
        "terminal_blend_s": TERMINAL_BLEND,
        "reached": flight.outcome.gate.map(|g| json!({"t": g.t, "x": g.state.x, "z": g.state.z, "vx": g.state.vx, "vz": g.state.vz, "theta_deg": g.state.theta.to_degrees()}))});
    let unlimited_json = json!({"landed": study.unlimited.landed, "distance_m": study.unlimited.distance, "speed_m_s": study.unlimited.speed,
        "tilt_deg": study.unlimited.tilt.to_degrees(), "omega_deg_s": study.unlimited.omega.to_degrees()});
    let mut summary = json!({
        "case": "b-rigid",
        "title": "landing, Falcon 9 first stage, Earth, rigid body 2-D",
        "solver": args.solver.name(),
        "horizon": guidance.policy.name(),
        "period_s": guidance.period,
        "throttle": guidance.throttle,
        "aero": aero,
        "attitude_period_s": CONTROL_PERIOD,
        "side_thrust_default_n": default,
        "side_thrust_n": flight.side,
        "side_thrust_percent_of_engine": 100.0 * flight.side / engine,
        "default_lands": default_v.map(|d| d.landed),
        "end": match flight.outcome.end { End::Touchdown => "touchdown", End::Timeout => "timeout", End::Crash => "crash", End::LaunchComplete => "launch complete" },
        "last": {"t": last.t, "x": last.state.x, "z": last.state.z, "vx": last.state.vx, "vz": last.state.vz,
                  "theta": last.state.theta, "omega": last.state.omega, "m": last.state.m},
        "distance_m": v.distance,
        "speed_m_s": v.speed,
        "tilt_deg": v.tilt.to_degrees(),
        "omega_deg_s": v.omega.to_degrees(),
        "landing_propellant_kg": v.propellant,
        "max_attitude_error_burning_deg": v.max_error.to_degrees(),
        "median_attitude_error_burning_deg": v.median_error.to_degrees(),
        "landed": v.landed,
        "criteria": {"distance_m": MAX_DISTANCE, "speed_m_s": MAX_SPEED, "tilt_deg": MAX_TILT.to_degrees(), "omega_deg_s": MAX_RATE.to_degrees()},
        "solves": flight.outcome.stats.solves,
        "failed_solves": flight.outcome.stats.failures,
        "solve_ms_median": solve_median,
        "solve_ms_max": solve_max,
        "wall_s": flight.wall,
        "attitude_design": {
            "zeta": att.gains.zeta, "linear_zone_min_deg": att.gains.linear_zone.to_degrees(),
            "brake_fraction": att.gains.brake_fraction, "rate_max_deg_s": att.gains.rate_max.to_degrees(),
            "wet": {"alpha_max": d_wet.alpha_max, "omega_n": d_wet.omega_n, "kp_n_per_rad": d_wet.kp, "kd_n_s_per_rad": d_wet.kd},
            "touchdown": {"alpha_max": d_end.alpha_max, "omega_n": d_end.omega_n, "kp_n_per_rad": d_end.kp, "kd_n_s_per_rad": d_end.kd},
        },
        "scan": rows.iter().map(|(by, s, v)| json!({"flown_by": by, "side_thrust_n": s, "landed": v.landed, "distance_m": v.distance,
            "speed_m_s": v.speed, "tilt_deg": v.tilt.to_degrees(), "omega_deg_s": v.omega.to_degrees(), "propellant_kg": v.propellant})).collect::<Vec<_>>(),
        "point_mass": {"t": pm_last.t, "x": pm_last.state.x, "z": pm_last.state.z, "vx": pm_last.state.vx, "vz": pm_last.state.vz,
                        "m": pm_last.state.m, "distance_m": pf.distance, "speed_m_s": pf.speed, "landing_propellant_kg": pf.landing_propellant},
        "thesis": case.thesis.iter().map(|p| json!({"phase": p.phase, "x": p.state[0], "z": p.state[1], "vx": p.state[2], "vz": p.state[3], "m": p.mass})).collect::<Vec<_>>(),
        "notes": flight.log.notes.iter().map(|(t, n)| json!({"t": t, "text": n})).collect::<Vec<_>>(),
    });
    summary["plans"] = plans_json;
    summary["gate"] = gate_json;
    summary["point_mass_plans"] = unlimited_json;
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Failure::Failed(e.to_string()))?;
    write_file(&dir.join("summary.json"), &text)?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Case B as a rigid body: {}, Earth\n\nSolver: {}; horizon: {}; guidance period {} s, planning with {} % of the maximum thrust; plant: rigid body 2-D (thesis §3.1.8), RK4 {} s{}; attitude control at {:.0} Hz; start upright at rest.\n",
        case.vehicle.name,
        args.solver.name(),
        guidance.policy.name(),
        guidance.period,
        100.0 * guidance.throttle,
        CONTROL_PERIOD,
        if aero { ", drag and lift" } else { ", no aerodynamics" },
        1.0 / CONTROL_PERIOD
    );
    md.push_str("| | t [s] | x [m] | z [m] | vx [m/s] | vz [m/s] | θ [°] | ω [°/s] | mass [kg] |\n|---|---|---|---|---|---|---|---|---|\n");
    let _ = writeln!(
        md,
        "| rigid body, side thrust {:.1} kN | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {:.0} |",
        1e-3 * flight.side,
        last.t,
        last.state.x,
        last.state.z,
        last.state.vx,
        last.state.vz,
        last.state.theta.to_degrees(),
        last.state.omega.to_degrees(),
        last.state.m
    );
    let _ = writeln!(
        md,
        "| point mass (`sim b`) | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | — | — | {:.0} |",
        pm_last.t, pm_last.state.x, pm_last.state.z, pm_last.state.vx, pm_last.state.vz, pm_last.state.m
    );
    for p in case.thesis {
        let _ = writeln!(
            md,
            "| thesis, case B (point mass) | — | {:.2} | {:.2} | {:.2} | {:.2} | — | — | {:.0} |",
            p.state[0], p.state[1], p.state[2], p.state[3], p.mass
        );
    }
    let _ = writeln!(
        md,
        "\nEnd: {} at t = {:.2} s.\nTouchdown: {:.3} m from the pad at {:.3} m/s, tilt {:+.2}° from vertical, ω {:+.3}°/s (landed: {}; within {} m, {} m/s, {:.0}°, {:.1}°/s); point mass: {:.3} m at {:.3} m/s.",
        match flight.outcome.end {
            End::Touchdown => "touchdown",
            _ => "no touchdown",
        },
        last.t,
        v.distance,
        v.speed,
        v.tilt.to_degrees(),
        v.omega.to_degrees(),
        if v.landed { "yes" } else { "no" },
        MAX_DISTANCE,
        MAX_SPEED,
        MAX_TILT.to_degrees(),
        MAX_RATE.to_degrees(),
        pf.distance,
        pf.speed
    );
    let _ = writeln!(
        md,
        "Landing propellant: {:.0} kg rigid body vs {:.0} kg point mass ({:+.2} %).",
        v.propellant,
        pf.landing_propellant.unwrap_or(f64::NAN),
        100.0 * (v.propellant / pf.landing_propellant.unwrap_or(f64::NAN) - 1.0)
    );
    let _ = writeln!(
        md,
        "Attitude error while the main engine burnt: largest {:.2}° (a new plan may turn the thrust faster than the body), median {:.2}°.",
        v.max_error.to_degrees(),
        v.median_error.to_degrees()
    );
    let _ = writeln!(md, "\n## Side-thrust limit\n");
    match default_v {
        Some(d) if d.landed => {
            let _ = writeln!(
                md,
                "The vehicle's own limit, {:.2} kN per thruster ({:.2} % of one engine), lands.",
                1e-3 * default,
                100.0 * default / engine
            );
        }
        Some(d) => {
            let _ = writeln!(
                md,
                "The vehicle's own limit, {:.2} kN per thruster ({:.2} % of one engine), does not land ({:.1} m from the pad at {:.1} m/s, tilt {:+.1}°): it turns Falcon 9 at most {:.4} rad/s² at the wet mass. The smallest limit that lands (found to 5 % by bisection) is **{:.1} kN per thruster, {:.2} % of one engine** ({:.1}× the default).",
                1e-3 * default,
                100.0 * default / engine,
                d.distance,
                d.speed,
                d.tilt.to_degrees(),
                6.0 * default / (case.initial.m * case.vehicle.length),
                1e-3 * flight.side,
                100.0 * flight.side / engine,
                flight.side / default
            );
        }
        None => {}
    }
    if let Some(kn) = args.side_thrust {
        let _ = writeln!(
            md,
            "Flown at the limit asked for, {kn} kN per thruster (`--side-thrust`): no search."
        );
    }
    let failing_above: Vec<String> = study
        .tried
        .iter()
        .chain(&study.above)
        .filter(|t| t.0 > flight.side && !t.1.landed)
        .map(|t| format!("{:.1}", 1e-3 * t.0))
        .collect();
    if !failing_above.is_empty() && args.side_thrust.is_none() {
        let _ = writeln!(
            md,
            "\nLanding is not monotone in the limit: {} kN, above the limit found, do not land (rows below). The bisection assumes it is, so the limit found is the smallest of the flights tried, not a threshold.",
            failing_above.join(", ")
        );
    }
    let landed_above = study.above.iter().filter(|t| t.1.landed).count();
    if !study.above.is_empty() {
        let _ = writeln!(
            md,
            "\nThe coarse grid's larger limits land in {} of {} flights (rows \"grid\").",
            landed_above,
            study.above.len()
        );
    }
    let u = &study.unlimited;
    let _ = writeln!(
        md,
        "\nAt {:.1} kN, flying the point mass's own plans (`landing_n150`: bang-off-bang, the thrust anywhere above the horizon, instantaneous turns) instead of the direction-limited ones: {} ({:.3} m from the pad at {:.3} m/s, tilt {:+.2}°, ω {:+.3}°/s; row \"point-mass plans\").",
        1e-3 * flight.side,
        if u.landed { "lands" } else { "does not land" },
        u.distance,
        u.speed,
        u.tilt.to_degrees(),
        u.omega.to_degrees()
    );
    md.push_str("\n| flown by | side thrust [kN] | % of one engine | lands | distance [m] | speed [m/s] | tilt [°] | ω [°/s] | propellant [kg] | max error burning [°] |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (by, side, t) in &rows {
        let _ = writeln!(
            md,
            "| {by} | {:.1} | {:.2} | {} | {:.3} | {:.3} | {:+.2} | {:+.3} | {:.0} | {:.1} |",
            1e-3 * side,
            100.0 * side / engine,
            if t.landed { "yes" } else { "no" },
            t.distance,
            t.speed,
            t.tilt.to_degrees(),
            t.omega.to_degrees(),
            t.propellant,
            t.max_error.to_degrees()
        );
    }
    let _ = writeln!(
        md,
        "\n## Attitude controller\n\nPD on the angle error with rate damping inside a linear zone, a braking-limited rate command beyond it (`firmware::attitude`), gains scheduled on the mass through I = m L²/12: ζ = {}, linear zone ≥ {:.1}°, braking with {:.0} % of the authority, ω_n T_s ≤ {}, rate ≤ {:.0}°/s. At side thrust {:.1} kN:\n",
        att.gains.zeta,
        att.gains.linear_zone.to_degrees(),
        100.0 * att.gains.brake_fraction,
        att.gains.max_bandwidth_period,
        att.gains.rate_max.to_degrees(),
        1e-3 * flight.side
    );
    md.push_str("| mass | α_max [rad/s²] | ω_n [rad/s] | ζ | k [1/s] | k_ω [1/s] | linear zone [°] | K_p [N/rad] | K_d [N s/rad] |\n|---|---|---|---|---|---|---|---|---|\n");
    md.push_str(&design_text(&format!("{:.0} kg (start)", case.initial.m), &d_wet));
    md.push_str(&design_text(&format!("{:.0} kg (touchdown)", last.state.m), &d_end));
    let _ = writeln!(
        md,
        "\nPlans: `spec/landing_limits_n150.toml` (the point-mass landing with the thrust within {:.0}° of vertical, turning at most {:.1}°/s, which keeps the engine lit; speed ≤ {:.0} m/s; in vacuum), once per guidance period from the rigid body's position, velocity and mass. Approach: to a gate {} m above the pad, descending vertically at {} m/s, in a window of {:.0} s; terminal leg: gate to pad with the thrust within {:.0}° of vertical, the reference blended to vertical over its last {} s. Steering: the direction of the plan's thrust acceleration {} ahead (the next burn's while the plan coasts) plus {} s⁻¹ (v_plan − v); main thrust m·max(0, a·b) (the commanded thrust times cos(angle error)).",
        sc.landing.mission.limits.tilt_max.to_degrees(),
        sc.landing.mission.limits.rate_max.to_degrees(),
        sc.landing.mission.limits.v_max,
        GATE_HEIGHT,
        GATE_SPEED,
        sc.landing.config.max_time,
        TERMINAL_TILT.to_degrees(),
        TERMINAL_BLEND,
        if sc.steering.lead >= 0.0 {
            format!("{} s", sc.steering.lead)
        } else {
            format!("1/k (≤ {} s)", sc.steering.lead_max)
        },
        sc.steering.track_gain
    );
    let _ = writeln!(
        md,
        "Solves: {} ({} failed), solve time median {:.2} ms, max {:.2} ms; {:.2} s of wall-clock time for {:.1} s of flight.",
        flight.outcome.stats.solves, flight.outcome.stats.failures, solve_median, solve_max, flight.wall, last.t
    );
    let _ = writeln!(md, "{}", flight.log.tally.relaxation.line());
    if !flight.log.notes.is_empty() {
        md.push_str("\nGuidance log:\n\n");
        for (t, n) in &flight.log.notes {
            let _ = writeln!(md, "- t = {t:.2} s: {n}");
        }
    }
    write_file(&dir.join("summary.md"), &md)?;
    path_svg(flight, &dir.join("path.svg"))?;
    states_svg(flight, &dir.join("states.svg"))?;
    print!("{md}");
    println!(
        "\nwrote {}/{{trajectory.csv,scan.csv,summary.json,summary.md,path.svg,states.svg}}",
        dir.display()
    );
    crate::sim::png::beside_svgs(dir);
    Ok(())
}

/// `path.svg`: z against x with the body axis (black) and the thrust (red)
/// drawn about every 2 % of the flight, and in the last 10 s.
fn path_svg(flight: &Flight, file: &Path) -> Result<(), Failure> {
    let samples = &flight.log.samples;
    let (w, h) = (1000u32, 900u32);
    let (mut x0, mut x1) = range(samples.iter().map(|s| s.state.x).chain([0.0]));
    let (mut z0, mut z1) = range(samples.iter().map(|s| s.state.z).chain([0.0]));
    let (pw, ph) = (f64::from(w - 110), f64::from(h - 110));
    let scale = ((x1 - x0) / pw).max((z1 - z0) / ph);
    let (cx, cz) = ((x0 + x1) / 2.0, (z0 + z1) / 2.0);
    (x0, x1) = (cx - scale * pw / 2.0, cx + scale * pw / 2.0);
    (z0, z1) = (cz - scale * ph / 2.0, cz + scale * ph / 2.0);
    let root = SVGBackend::new(file, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(file, e))?;
    let title = format!(
        "Case B, rigid body — side thrust {:.1} kN (body axis not to scale)",
        1e-3 * flight.side
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(|e| fail(file, e))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("z [m]")
        .draw()
        .map_err(|e| fail(file, e))?;
    let green = RGBColor(44, 160, 44);
    chart
        .draw_series(LineSeries::new(
            samples.iter().map(|s| (s.state.x, s.state.z)),
            green.stroke_width(2),
        ))
        .map_err(|e| fail(file, e))?
        .label("landing")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green.stroke_width(2)));
    let t_end = samples.last().map_or(1.0, |s| s.t);
    let f_max = samples.iter().map(|s| s.applied.thrust).fold(0.0, f64::max).max(1.0);
    let body = 0.04 * (x1 - x0);
    let len = 0.06 * (x1 - x0) / f_max;
    let (mut axes, mut thrusts) = (Vec::new(), Vec::new());
    let mut next = 0.0;
    for s in samples {
        if s.t >= next {
            next = s.t + if t_end - s.t < 10.0 { 1.0 } else { 0.02 * t_end };
            let (x, z) = (s.state.x, s.state.z);
            let (c, sn) = (s.state.theta.cos(), s.state.theta.sin());
            axes.push(vec![
                (x - 0.5 * body * c, z - 0.5 * body * sn),
                (x + 0.5 * body * c, z + 0.5 * body * sn),
            ]);
            if s.applied.thrust > 0.0 {
                let l = len * s.applied.thrust;
                thrusts.push(vec![(x, z), (x + l * c, z + l * sn)]);
            }
        }
    }
    let red = RGBColor(214, 39, 40);
    chart
        .draw_series(thrusts.into_iter().map(|p| PathElement::new(p, red.stroke_width(1))))
        .map_err(|e| fail(file, e))?
        .label("thrust")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));
    chart
        .draw_series(axes.into_iter().map(|p| PathElement::new(p, BLACK.stroke_width(3))))
        .map_err(|e| fail(file, e))?
        .label("body axis")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
    pad_legend_present(&mut chart, &root, file)
}

/// `states.svg`: position, velocity, θ (with its reference), ω, mass, main
/// thrust, side thrusters and the attitude error against time.
fn states_svg(flight: &Flight, file: &Path) -> Result<(), Failure> {
    let samples = &flight.log.samples;
    let root = SVGBackend::new(file, (1200, 1400)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(file, e))?;
    let panels = root.split_evenly((5, 2));
    type Get = fn(&Sample) -> f64;
    let blue = RGBColor(31, 119, 180);
    let orange = RGBColor(255, 127, 14);
    let series: [(&str, Get, Option<Get>); 10] = [
        ("x [m]", |s| s.state.x, None),
        ("z [m]", |s| s.state.z, None),
        ("vx [m/s]", |s| s.state.vx, None),
        ("vz [m/s]", |s| s.state.vz, None),
        (
            "θ, θ_ref (orange) [°]",
            |s| s.state.theta.to_degrees(),
            Some(|s| s.theta_ref.to_degrees()),
        ),
        ("ω [°/s]", |s| s.state.omega.to_degrees(), None),
        ("mass [kg]", |s| s.state.m, None),
        ("main thrust [kN]", |s| 1e-3 * s.applied.thrust, None),
        (
            "TR, TL (orange) [kN]",
            |s| 1e-3 * s.applied.right,
            Some(|s| 1e-3 * s.applied.left),
        ),
        (
            "θ_ref − θ [°]",
            |s| firmware::attitude::wrap(s.theta_ref - s.state.theta).to_degrees(),
            None,
        ),
    ];
    let (t0, t1) = range(samples.iter().map(|s| s.t));
    for (area, (label, get, second)) in panels.iter().zip(series) {
        let (y0, y1) = range(
            samples
                .iter()
                .map(get)
                .chain(samples.iter().filter_map(|s| second.map(|g| g(s)))),
        );
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| fail(file, e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(label)
            .draw()
            .map_err(|e| fail(file, e))?;
        if let Some(g) = second {
            chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|s| (s.t, g(s))),
                    orange.stroke_width(1),
                ))
                .map_err(|e| fail(file, e))?;
        }
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.t, get(s))),
                blue.stroke_width(2),
            ))
            .map_err(|e| fail(file, e))?;
    }
    root.present().map_err(|e| fail(file, e))
}
