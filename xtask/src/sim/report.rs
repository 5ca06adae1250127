//! What `cargo xtask sim` writes: `trajectory.csv`, `solves.csv`,
//! `summary.json`, `summary.md` (beside the thesis's numbers) and plots.

use std::fmt::Write as _;
use std::path::Path;

use firmware::flight::{End, Moment};
use firmware::guidance::Phase;
use serde_json::json;

use super::Run;
use super::record::Relaxation;
use crate::Failure;

fn io(path: &Path, e: std::io::Error) -> Failure {
    Failure::Failed(format!("cannot write `{}`: {e}", path.display()))
}

fn write_file(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| io(path, e))
}

/// Median and maximum of `v` (NaN when empty).
pub fn median_max(v: &[f64]) -> (f64, f64) {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    s.sort_by(f64::total_cmp);
    (s[s.len() / 2], s[s.len() - 1])
}

/// Time the landing phase spent below 50 m, s.
pub fn time_below_50m(run: &Run) -> f64 {
    let mut below = 0.0;
    let mut prev: Option<f64> = None;
    for s in &run.log.samples {
        if let Some(t0) = prev
            && s.phase == Phase::Landing
            && s.state.z < 50.0
        {
            below += s.t - t0;
        }
        prev = Some(s.t);
    }
    below
}

/// Figures of a run, for the summary and for campaigns.
pub struct Figures {
    /// Distance from the pad at the end, m.
    pub distance: f64,
    /// Speed at the end, m/s.
    pub speed: f64,
    /// Propellant burnt in the landing phase, kg.
    pub landing_propellant: Option<f64>,
    /// Closed-loop landing propellant over the open-loop optimum's, minus 1.
    pub propellant_excess: Option<f64>,
    /// Landing-phase time below 50 m, s.
    pub below_50m: f64,
    /// Median and maximum solve time, s.
    pub solve_time: (f64, f64),
    /// Median and maximum iterations.
    pub iterations: (f64, f64),
    /// Flight time over wall-clock time.
    pub realtime: f64,
    /// How lossless the landing plans' convexification was.
    pub relaxation: Relaxation,
}

/// The figures of `run`.
pub fn figures(run: &Run) -> Figures {
    let last = run.outcome.last;
    let landing_propellant = run.outcome.landing_start.map(|s| s.state.m - last.state.m);
    let times: Vec<f64> = run.solves.iter().map(|s| s.seconds).collect();
    let iters: Vec<f64> = run.solves.iter().map(|s| f64::from(s.report.iterations)).collect();
    Figures {
        distance: last.state.x.hypot(last.state.z),
        speed: last.state.vx.hypot(last.state.vz),
        landing_propellant,
        propellant_excess: match (landing_propellant, run.open_loop) {
            (Some(c), Some((o, _))) if o > 0.0 => Some(c / o - 1.0),
            _ => None,
        },
        below_50m: time_below_50m(run),
        solve_time: median_max(&times),
        iterations: median_max(&iters),
        realtime: if run.wall > 0.0 {
            last.t / run.wall
        } else {
            f64::INFINITY
        },
        relaxation: run.log.tally.relaxation,
    }
}

fn moment_json(m: &Option<Moment>) -> serde_json::Value {
    match m {
        Some(m) => json!({
            "t": m.t, "x": m.state.x, "z": m.state.z, "vx": m.state.vx, "vz": m.state.vz, "m": m.state.m,
        }),
        None => serde_json::Value::Null,
    }
}

fn end_name(e: End) -> &'static str {
    match e {
        End::Touchdown => "touchdown",
        End::Crash => "crash",
        End::LaunchComplete => "launch complete",
        End::Timeout => "timeout",
    }
}

fn row(label: &str, t: Option<f64>, s: [f64; 4], m: f64) -> String {
    let t = t.map_or("—".to_string(), |t| format!("{t:.1}"));
    format!(
        "| {label} | {t} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} |\n",
        s[0], s[1], s[2], s[3], m
    )
}

/// The markdown summary.
pub fn markdown(run: &Run) -> String {
    let f = figures(run);
    let o = &run.outcome;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Case {}: {}\n\nSolver: {}; horizon: {}; guidance period {} s, planning with {} % of the maximum thrust; plant: point mass 2-D, RK4{}.\n",
        run.case.id.to_uppercase(),
        run.case.title,
        run.solver.name(),
        match run.policy {
            firmware::guidance::Horizon::Tpuf(f) => format!("decreasing, TPUF {f}"),
            p => p.name().to_string(),
        },
        run.period,
        100.0 * run.throttle,
        if run.aero {
            ", drag and lift"
        } else {
            ", no aerodynamics"
        }
    );
    if run.case.vehicle.min_throttle > 0.0 {
        let _ = writeln!(
            md,
            "Throttle floor: the lit engine burns at least {:.1} % of the maximum thrust ({:.0} kN).\n",
            100.0 * run.case.vehicle.min_throttle,
            1e-3 * run.case.vehicle.t_min()
        );
    }
    if run.ignition == firmware::guidance::Ignition::Free
        && let Some(start) = o.landing_start
    {
        let _ = match run.ignited {
            Some(t) => writeln!(
                md,
                "Ignition: free; the engine stayed off for {:.2} s of the landing phase and lit at t = {t:.2} s.\n",
                t - start.t
            ),
            None => writeln!(
                md,
                "Ignition: free; the search found no delay better than lighting at the start of the landing phase.\n"
            ),
        };
    }
    md.push_str("| | t [s] | x [m] | z [m] | vx [m/s] | vz [m/s] | mass [kg] |\n|---|---|---|---|---|---|---|\n");
    let state = |m: &Moment| [m.state.x, m.state.z, m.state.vx, m.state.vz];
    for p in run.case.thesis {
        let ours = match p.phase {
            "launch" => o.launch_end,
            "coast" => o.apogee,
            _ => Some(o.last),
        };
        if let Some(m) = ours {
            md.push_str(&row(
                &format!("{} end, this run", p.phase),
                Some(m.t),
                state(&m),
                m.state.m,
            ));
        }
        md.push_str(&row(&format!("{} end, thesis", p.phase), None, p.state, p.mass));
    }
    let _ = writeln!(md, "\nEnd: {} at t = {:.2} s.", end_name(o.end), o.last.t);
    if run.case.landing.is_some() {
        let _ = writeln!(
            md,
            "Touchdown: {:.3} m from the pad at {:.3} m/s (target ≤ 0.5 m, ≤ 0.5 m/s).",
            f.distance, f.speed
        );
        if let (Some(c), Some((ol, ol_below))) = (f.landing_propellant, run.open_loop) {
            let _ = writeln!(
                md,
                "Landing propellant: {c:.0} kg closed loop vs {ol:.0} kg for the open-loop free-final-time optimum in vacuum from the landing start ({:+.2} %{}).",
                100.0 * (c / ol - 1.0),
                if run.aero {
                    "; the plant has drag, which brakes for free, so compare a `--no-aero` flight"
                } else {
                    ""
                }
            );
            let _ = writeln!(
                md,
                "Time below 50 m: {:.2} s closed loop vs {ol_below:.2} s in the open-loop optimum.",
                f.below_50m
            );
        }
        if f.relaxation.plans > 0 {
            let _ = writeln!(md, "{}", f.relaxation.line());
        }
    }
    if let (Some(m), Some(leg)) = (o.launch_end, run.case.launch) {
        let miss = (m.state.x - leg.target.r[0]).hypot(m.state.z - leg.target.r[1]);
        let _ = writeln!(
            md,
            "Launch: {miss:.1} m from the goal position; velocity ({:.1}, {:.1}) m/s against the least ({:.0}, {:.0}) m/s.",
            m.state.vx, m.state.vz, leg.target.v[0], leg.target.v[1]
        );
    }
    let _ = writeln!(
        md,
        "Solves: {} ({} failed), iterations median {:.0}, max {:.0}; solve time median {:.2} ms, max {:.2} ms; {:.0}x faster than real time ({:.2} s of wall-clock time for {:.1} s of flight).",
        o.stats.solves,
        o.stats.failures,
        f.iterations.0,
        f.iterations.1,
        1e3 * f.solve_time.0,
        1e3 * f.solve_time.1,
        f.realtime,
        run.wall,
        o.last.t
    );
    if !run.log.notes.is_empty() {
        md.push_str("\nGuidance log:\n\n");
        for n in &run.log.notes {
            let _ = writeln!(md, "- t = {:.2} s: {}", n.t, n.text);
        }
    }
    md
}

/// Writes every output of `run` under `dir` and prints the summary.
pub fn write(run: &Run, dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut csv = String::from("t,phase,x,z,vx,vz,m,thrust_x,thrust_z,thrust\n");
    for s in &run.log.samples {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            s.t,
            s.phase.name(),
            s.state.x,
            s.state.z,
            s.state.vx,
            s.state.vz,
            s.state.m,
            s.thrust[0],
            s.thrust[1],
            s.thrust[0].hypot(s.thrust[1])
        );
    }
    write_file(&dir.join("trajectory.csv"), &csv)?;
    let mut solves = String::from("t,phase,horizon,status,iterations,solve_ms\n");
    for s in &run.solves {
        let _ = writeln!(
            solves,
            "{},{},{},{:?},{},{:.4}",
            s.t,
            s.phase.name(),
            s.horizon,
            s.report.status,
            s.report.iterations,
            1e3 * s.seconds
        );
    }
    write_file(&dir.join("solves.csv"), &solves)?;
    let f = figures(run);
    let o = &run.outcome;
    let ignition = json!({
        "mode": run.ignition.name(),
        "t": run.ignited,
        "min_throttle": run.case.vehicle.min_throttle,
    });
    let thesis: Vec<_> = run.case.thesis.iter().map(|p| json!({"phase": p.phase, "x": p.state[0], "z": p.state[1], "vx": p.state[2], "vz": p.state[3], "m": p.mass})).collect();
    let summary = json!({
        "case": run.case.id,
        "title": run.case.title,
        "solver": run.solver.name(),
        "horizon": run.policy.name(),
        "tpuf": match run.policy { firmware::guidance::Horizon::Tpuf(f) => Some(f), _ => None },
        "period_s": run.period,
        "throttle": run.throttle,
        "aero": run.aero,
        "ignition": ignition,
        "end": end_name(o.end),
        "last": moment_json(&Some(o.last)),
        "launch_end": moment_json(&o.launch_end),
        "apogee": moment_json(&o.apogee),
        "landing_start": moment_json(&o.landing_start),
        "distance_m": f.distance,
        "speed_m_s": f.speed,
        "landing_propellant_kg": f.landing_propellant,
        "open_loop_propellant_kg": run.open_loop.map(|o| o.0),
        "propellant_excess": f.propellant_excess,
        "below_50m_s": f.below_50m,
        "open_loop_below_50m_s": run.open_loop.map(|o| o.1),
        "solves": o.stats.solves,
        "failed_solves": o.stats.failures,
        "iterations_median": f.iterations.0,
        "iterations_max": f.iterations.1,
        "solve_ms_median": 1e3 * f.solve_time.0,
        "solve_ms_max": 1e3 * f.solve_time.1,
        "wall_s": run.wall,
        "realtime_factor": f.realtime,
        "landing_plans": f.relaxation.plans,
        "lossy_landing_plans": f.relaxation.lossy,
        "flown_burned_kg": f.relaxation.flown.burned,
        "flown_unthrusted_kg": f.relaxation.flown.unthrusted,
        "worst_plan_unthrusted": f.relaxation.worst.map(|(t, w)| json!({"t": t, "burned_kg": w.burned, "unthrusted_kg": w.unthrusted})),
        "thesis": thesis,
        "notes": run.log.notes.iter().map(|n| json!({"t": n.t, "text": n.text})).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Failure::Failed(e.to_string()))?;
    write_file(&dir.join("summary.json"), &text)?;
    let md = markdown(run);
    write_file(&dir.join("summary.md"), &md)?;
    super::plot::flight(run, dir)?;
    print!("{md}");
    println!(
        "\nwrote {}/{{trajectory.csv,solves.csv,summary.json,summary.md,path.svg,states.svg}}",
        dir.display()
    );
    crate::sim::png::beside_svgs(dir);
    Ok(())
}
