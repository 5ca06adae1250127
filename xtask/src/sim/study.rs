//! `cargo xtask sim tpuf-study`: the thesis's table 5.16 — the Dummy
//! Rocket landing on Earth flown with TPUF 0.1, 0.2, 0.5, 0.8 and 1.0 —
//! plus the time-to-go horizon in the same table and plot.

use std::fmt::Write as _;
use std::path::Path;

use firmware::guidance::{Horizon, Target};
use firmware::plant::{self, State2};
use plotters::prelude::*;

use super::cases::{Case, Guidance, LegSpec};
use super::{Run, SolverChoice, report, run_case};
use crate::Failure;

/// The study's landing. The thesis gives the vehicle and planet but not the
/// initial state or horizon: 1 km out, 5 km up, at rest, horizon 50 s,
/// window 100 s is the choice here.
pub fn case() -> Case {
    Case {
        id: "tpuf-study",
        title: "landing, Dummy Rocket, Earth (TPUF study)",
        vehicle: plant::DUMMY,
        planet: plant::EARTH,
        initial: State2 {
            x: 1000.0,
            z: 5000.0,
            vx: 0.0,
            vz: 0.0,
            m: plant::DUMMY.wet_mass,
        },
        launch: None,
        landing: Some(LegSpec {
            horizon: 50.0,
            max_time: 100.0,
            target: Target {
                r: [0.0; 2],
                v: [0.0; 2],
            },
        }),
        thesis: &[],
    }
}

/// Table 5.16: TPUF, final x, vx, vz, mass.
const THESIS: [(f64, f64, f64, f64, f64); 5] = [
    (0.1, -0.07, 0.09, -1.19, 17841.0),
    (0.2, -0.12, -0.60, -1.61, 17933.0),
    (0.5, -0.27, -2.20, -2.70, 17769.0),
    (0.8, -1.08, -0.50, -2.62, 17470.0),
    (1.0, 4.72, -2.27, -2.82, 17028.0),
];

fn label(p: Horizon) -> String {
    match p {
        Horizon::Tpuf(f) => format!("TPUF {f}"),
        p => p.name().to_string(),
    }
}

/// Runs the study with `solver`, writing under `dir`.
pub fn run(solver: SolverChoice, period: f64, dir: &Path) -> Result<(), Failure> {
    let case = case();
    let mut policies: Vec<Horizon> = THESIS.iter().map(|t| Horizon::Tpuf(t.0)).collect();
    policies.push(Horizon::TimeToGo);
    let mut runs: Vec<Run> = Vec::new();
    for p in &policies {
        eprintln!("tpuf-study: flying {} …", label(*p));
        let g = Guidance {
            policy: *p,
            period,
            ..Guidance::DEFAULT
        };
        runs.push(run_case(&case, solver, g, true)?);
    }
    std::fs::create_dir_all(dir).map_err(|e| Failure::Failed(format!("cannot create `{}`: {e}", dir.display())))?;
    let mut md = String::from(
        "# TPUF study (thesis table 5.16): Dummy Rocket landing on Earth\n\nFrom (1000, 5000) m at rest, horizon 50 s, window 100 s (the thesis does not give its initial state), guidance period ",
    );
    let _ = writeln!(md, "{period} s, plant with drag and lift, solver {}.\n", solver.name());
    md.push_str("| horizon | end | final x [m] | final vx, vz [m/s] | final mass [kg] | time below 50 m [s] | flight time [s] | solves (failed) | thesis: x, (vx, vz), mass |\n|---|---|---|---|---|---|---|---|---|\n");
    let mut csv = String::from("horizon,end,t,x,z,vx,vz,m,below_50m_s,solves,failed_solves,wall_s\n");
    for (k, r) in runs.iter().enumerate() {
        let f = report::figures(r);
        let s = r.outcome.last.state;
        let thesis = THESIS.get(k).map_or("— (not in the thesis)".to_string(), |t| {
            format!("{}, ({}, {}), {}", t.1, t.2, t.3, t.4)
        });
        let _ = writeln!(
            md,
            "| {} | {:?} | {:.2} | {:.2}, {:.2} | {:.0} | {:.2} | {:.1} | {} ({}) | {thesis} |",
            label(r.policy),
            r.outcome.end,
            s.x,
            s.vx,
            s.vz,
            s.m,
            f.below_50m,
            r.outcome.last.t,
            r.outcome.stats.solves,
            r.outcome.stats.failures
        );
        let _ = writeln!(
            csv,
            "{},{:?},{},{},{},{},{},{},{},{},{},{:.3}",
            label(r.policy),
            r.outcome.end,
            r.outcome.last.t,
            s.x,
            s.z,
            s.vx,
            s.vz,
            s.m,
            f.below_50m,
            r.outcome.stats.solves,
            r.outcome.stats.failures,
            r.wall
        );
    }
    let io = |p: &Path, e: std::io::Error| Failure::Failed(format!("cannot write `{}`: {e}", p.display()));
    let p = dir.join("summary.md");
    std::fs::write(&p, &md).map_err(|e| io(&p, e))?;
    let p = dir.join("study.csv");
    std::fs::write(&p, &csv).map_err(|e| io(&p, e))?;
    paths(&runs, &dir.join("paths.svg"))?;
    print!("{md}");
    println!("\nwrote {}/{{summary.md,study.csv,paths.svg}}", dir.display());
    crate::sim::png::beside_svgs(dir);
    Ok(())
}

/// `paths.svg`: every run's altitude against x (as the thesis's figure
/// 5.11), one colour per horizon.
fn paths(runs: &[Run], file: &Path) -> Result<(), Failure> {
    let fail = |e: &dyn std::fmt::Display| Failure::Failed(format!("cannot draw `{}`: {e}", file.display()));
    let root = SVGBackend::new(file, (1000, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let all = runs.iter().flat_map(|r| r.log.samples.iter());
    let (mut x0, mut x1, mut z1) = (0.0f64, 0.0f64, 0.0f64);
    for s in all {
        x0 = x0.min(s.state.x);
        x1 = x1.max(s.state.x);
        z1 = z1.max(s.state.z);
    }
    let pad = 0.05 * (x1 - x0).max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Flight path for each horizon policy (thesis figure 5.11)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), -0.02 * z1..1.05 * z1)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("z [m]")
        .draw()
        .map_err(|e| fail(&e))?;
    for (k, r) in runs.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                r.log.samples.iter().map(|s| (s.state.x, s.state.z)),
                color.stroke_width(2),
            ))
            .map_err(|e| fail(&e))?
            .label(label(r.policy))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}
