//! `cargo xtask mc`: the thesis's Monte Carlo landings (tables 5.12–5.15),
//! parallel over cores, deterministic for a seed, shardable; every run is
//! also classified *landable* or not by the open-loop free-final-time
//! optimum from its initial state.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use codegen::draws::Rng;
use firmware::flight::{self, End, Scenario};
use firmware::guidance::{Burn, Estimate, Horizon, Ignition, Mpc, Phase, Planner};
use firmware::plant::{self, Planet, State2, Vehicle};
use plotters::prelude::*;
use serde_json::json;

use super::SolverChoice;
use super::backend::{Clarabel, GeneratedF32Owned, GeneratedOwned};
use super::cases::{Case, Guidance, LegSpec, PAD};
use super::record::{BurnTally, LOSSY_SHARE};
use crate::Failure;

/// Arguments of `cargo xtask mc`.
#[derive(clap::Args)]
pub struct Args {
    /// `mc1` (Falcon 9, Earth, velocity components up to 50 m/s, 250 runs)
    /// or `mc2` (Dummy Rocket, Mars, up to 500 m/s, 500 runs); `merge DIR…`
    /// combines the `runs.csv` of shards.
    #[arg(value_parser = ["mc1", "mc2", "merge"])]
    test: String,
    /// `merge`: the shard directories.
    dirs: Vec<PathBuf>,
    /// Runs of the whole campaign (default: the thesis's 250 / 500).
    #[arg(long)]
    runs: Option<usize>,
    /// Seed: run i of a seed always starts from the same state.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run only shard I of N (runs i with i mod N = I), e.g. `--shard 3/16`
    /// for task 3 of a 16-task job array; combine with `mc merge`.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Fly only these runs of the campaign (comma-separated indices, e.g.
    /// `--only 19,109` to replay the misses a summary lists).
    #[arg(long, value_delimiter = ',', value_name = "I,J,…")]
    only: Vec<usize>,
    /// Solver back end of the guidance (see `cargo xtask sim --help`):
    /// `generated-f32` flies every run with the f32 landing solver. Whether
    /// a run is landable is judged with the f64 generated solver whatever
    /// flies it, so campaigns of different back ends count the same runs.
    #[arg(long, value_enum, default_value = "generated")]
    solver: SolverChoice,
    /// Horizon policy (see `cargo xtask sim --help`).
    #[arg(long, value_enum, default_value = "ttg")]
    horizon: super::HorizonChoice,
    /// Guidance period (one solve per period), s.
    #[arg(long, default_value_t = 1.0)]
    period: f64,
    /// When the landing burn lights (see `cargo xtask sim --help`).
    #[arg(long, value_enum, default_value = "now")]
    ignition: super::IgnitionChoice,
    /// Throttle floor of the vehicle, a fraction of its maximum thrust in
    /// [0, 1) (default: the vehicle's, 0). With a floor, *landable* is
    /// judged with free ignition: the physics lets the vehicle coast.
    #[arg(long, value_name = "FRACTION")]
    min_throttle: Option<f64>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory (default `target/mc/<test>`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// A campaign's configuration (thesis tables 5.12 and 5.14).
struct Campaign {
    name: &'static str,
    vehicle: Vehicle,
    planet: Planet,
    max_speed: f64,
    runs: usize,
    thesis: &'static str,
}

fn campaign(name: &str) -> Option<Campaign> {
    match name {
        "mc1" => Some(Campaign {
            name: "mc1",
            vehicle: plant::FALCON9,
            planet: plant::EARTH,
            max_speed: 50.0,
            runs: 250,
            thesis: "235/250 within 2 m and 2 m/s; distance min/median/max 0 / 0.74 / 1.99 m, touchdown speed 0.27 / 1.56 / 1.99 m/s, final mass 164755 / 233256 / 337571 kg",
        }),
        "mc2" => Some(Campaign {
            name: "mc2",
            vehicle: plant::DUMMY,
            planet: plant::MARS,
            max_speed: 500.0,
            runs: 500,
            thesis: "186/500 within 2 m and 2 m/s; distance 0.25 / 1.23 / 1.99 m, touchdown speed 0.78 / 1.50 / 1.99 m/s, final mass 8028 / 9657 / 14952 kg",
        }),
        _ => None,
    }
}

/// Largest position component, m, and the horizon there, s (table 5.12).
const BOX: f64 = 10_000.0;
const MAX_HORIZON: f64 = 120.0;
const MAX_TIME: f64 = 300.0;

/// The initial state of run `i`: x and z uniform in [0, 10 km] (z at least
/// 100 m), each velocity component uniform in ±`max_speed`, wet mass.
fn initial(c: &Campaign, seed: u64, i: usize) -> State2 {
    let mut rng = Rng::new(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (i as u64).wrapping_add(1));
    State2 {
        x: BOX * rng.unit(),
        z: 100.0 + (BOX - 100.0) * rng.unit(),
        vx: c.max_speed * rng.sym(),
        vz: c.max_speed * rng.sym(),
        m: c.vehicle.wet_mass,
    }
}

/// One run's result.
#[derive(Clone, Debug)]
struct RunResult {
    i: usize,
    start: State2,
    landable: bool,
    end: &'static str,
    last: State2,
    t: f64,
    solves: u32,
    failures: u32,
    wall: f64,
    /// Propellant the flown landing plans burned over their periods, kg,
    /// and of it beyond their thrust (σ > |u|), kg ([`BurnTally`]).
    burn: Burn,
}

impl RunResult {
    fn distance(&self) -> f64 {
        self.last.x.hypot(self.last.z)
    }
    fn speed(&self) -> f64 {
        self.last.vx.hypot(self.last.vz)
    }
    fn landed(&self, d: f64, v: f64) -> bool {
        self.end == "touchdown" && self.distance() <= d && self.speed() <= v
    }
}

/// The thesis's Monte Carlo had no glide-slope cone, and its box holds
/// starts below any: 4 % of the runs start lower than 5° above the pad.
/// The closed loop flies with a cone through `share` of the vehicle's
/// elevation instead (see `firmware::guidance::Limits::glide_slope_share`); the landable
/// classification with none.
fn without_glide_slope(mut s: Scenario, share: f64) -> Scenario {
    if let Some(leg) = s.landing.as_mut() {
        leg.mission.limits.glide_slope = 0.0;
        leg.mission.limits.glide_slope_share = share;
    }
    s
}

/// The share of the current elevation the closed loop's cone takes.
const GLIDE_SLOPE_SHARE: f64 = 0.5;

/// Flies run `i` of campaign `c` with `guidance` and `planner`, and judges
/// it landable with `judge` (the f64 generated solvers, whatever flies).
fn fly_one<P: Planner>(
    c: &Campaign,
    guidance: &Guidance,
    seed: u64,
    i: usize,
    judge: &mut GeneratedOwned,
    planner: &mut P,
) -> RunResult {
    let start = initial(c, seed, i);
    let horizon = MAX_HORIZON * (start.x.hypot(start.z) / (BOX * 2f64.sqrt())).clamp(0.05, 1.0);
    let case = Case {
        id: "mc",
        title: "Monte Carlo landing",
        vehicle: c.vehicle,
        planet: c.planet,
        initial: start,
        launch: None,
        landing: Some(LegSpec {
            horizon,
            max_time: MAX_TIME,
            target: PAD,
        }),
        thesis: &[],
    };
    // Landable: the open-loop free-final-time optimum exists (full thrust,
    // in vacuum: drag only brakes a falling vehicle, so this errs on the
    // side of calling a run landable; with a throttle floor, after the best
    // engines-off coast).
    let open = case.scenario(
        &Guidance {
            throttle: 1.0,
            ignition: if c.vehicle.min_throttle > 0.0 {
                Ignition::Free
            } else {
                Ignition::Now
            },
            ..Guidance::DEFAULT
        },
        false,
    );
    let open = without_glide_slope(open, 0.0);
    let landable = open.landing.is_some_and(|leg| {
        let mut mpc = Mpc::new(leg.config, leg.mission);
        let est = Estimate {
            r: [start.x, start.z],
            v: [start.vx, start.vz],
            m: start.m,
        };
        mpc.begin(judge, Phase::Landing, leg.config, leg.mission, 0.0, &est)
            .is_some()
    });
    let scenario = case.scenario(guidance, true);
    let scenario = without_glide_slope(scenario, GLIDE_SLOPE_SHARE);
    let clock = Instant::now();
    let Some(leg) = scenario.landing else {
        unreachable!("a landing case has a landing leg")
    };
    let mut mpc = Mpc::new(leg.config, leg.mission);
    let mut tally = BurnTally::new(c.vehicle.isp, leg.config.period);
    let o = flight::fly(&scenario, &mut mpc, planner, &mut tally);
    RunResult {
        i,
        start,
        landable,
        end: match o.end {
            End::Touchdown => "touchdown",
            End::Crash => "crash",
            End::LaunchComplete => "launch complete",
            End::Timeout => "timeout",
        },
        last: o.last.state,
        t: o.last.t,
        solves: o.stats.solves,
        failures: o.stats.failures,
        wall: clock.elapsed().as_secs_f64(),
        burn: tally.relaxation.flown,
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), Failure> {
    let bad = || {
        Failure::Input(
            codegen::diag::Diagnostic::new(format!("--shard `{s}` is not I/N with 0 <= I < N"))
                .with_help("e.g. `--shard 0/4` … `--shard 3/4` for a job array of four tasks (Slurm: `--shard $SLURM_ARRAY_TASK_ID/4`)"),
        )
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

const HEADER: &str = "run,x0,z0,vx0,vz0,m0,landable,end,t,x,z,vx,vz,m,distance,speed,solves,failed_solves,wall_s,burned_kg,unthrusted_kg";

fn csv_line(r: &RunResult) -> String {
    let (s, l) = (&r.start, &r.last);
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{},{}",
        r.i,
        s.x,
        s.z,
        s.vx,
        s.vz,
        s.m,
        r.landable,
        r.end,
        r.t,
        l.x,
        l.z,
        l.vx,
        l.vz,
        l.m,
        r.distance(),
        r.speed(),
        r.solves,
        r.failures,
        r.wall,
        r.burn.burned,
        r.burn.unthrusted
    )
}

fn parse_line(line: &str) -> Option<RunResult> {
    let f: Vec<&str> = line.split(',').collect();
    let n = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok());
    let end = match *f.get(7)? {
        "touchdown" => "touchdown",
        "crash" => "crash",
        "timeout" => "timeout",
        _ => "launch complete",
    };
    Some(RunResult {
        i: f.first()?.parse().ok()?,
        start: State2 {
            x: n(1)?,
            z: n(2)?,
            vx: n(3)?,
            vz: n(4)?,
            m: n(5)?,
        },
        landable: *f.get(6)? == "true",
        end,
        t: n(8)?,
        last: State2 {
            x: n(9)?,
            z: n(10)?,
            vx: n(11)?,
            vz: n(12)?,
            m: n(13)?,
        },
        solves: n(16)? as u32,
        failures: n(17)? as u32,
        wall: n(18)?,
        // shards written before these columns existed: unknown
        burn: Burn {
            burned: n(19).unwrap_or(f64::NAN),
            unthrusted: n(20).unwrap_or(f64::NAN),
        },
    })
}

fn stats(v: &mut [f64]) -> String {
    if v.is_empty() {
        return "—".into();
    }
    v.sort_by(f64::total_cmp);
    format!("{:.3} / {:.3} / {:.3}", v[0], v[v.len() / 2], v[v.len() - 1])
}

/// The runs' flown landing burn summed (runs whose CSV rows predate the
/// columns left out), how many runs burned over [`LOSSY_SHARE`] of it
/// beyond the thrust, and how many runs were counted.
fn flown_burn(runs: &[RunResult]) -> (Burn, usize, usize) {
    let known = runs
        .iter()
        .filter(|r| r.burn.burned.is_finite() && r.burn.unthrusted.is_finite());
    known.fold((Burn::default(), 0, 0), |(b, lossy, n), r| {
        let sum = Burn {
            burned: b.burned + r.burn.burned,
            unthrusted: b.unthrusted + r.burn.unthrusted,
        };
        let lossy = lossy + usize::from(r.burn.unthrusted > LOSSY_SHARE * r.burn.burned);
        (sum, lossy, n + 1)
    })
}

/// The markdown summary of a campaign's runs.
fn summary(name: &str, variant: &str, thesis: &str, runs: &[RunResult], wall: Option<f64>) -> String {
    let n = runs.len();
    let landable: Vec<&RunResult> = runs.iter().filter(|r| r.landable).collect();
    let ok = |d: f64, v: f64, set: &[&RunResult]| set.iter().filter(|r| r.landed(d, v)).count();
    let all: Vec<&RunResult> = runs.iter().collect();
    let landed: Vec<&RunResult> = runs.iter().filter(|r| r.landed(0.5, 0.5)).collect();
    let mut md = String::new();
    let _ = writeln!(md, "# Monte Carlo {}\n", name.to_uppercase());
    if !variant.is_empty() {
        let _ = writeln!(md, "{variant}\n");
    }
    let _ = writeln!(md, "| figure | this campaign | thesis |\n|---|---|---|");
    let _ = writeln!(
        md,
        "| landed within 0.5 m and 0.5 m/s | {}/{n} | — |",
        ok(0.5, 0.5, &all)
    );
    let _ = writeln!(
        md,
        "| landed within 2 m and 2 m/s (the thesis's margin) | {}/{n} | {thesis} |",
        ok(2.0, 2.0, &all)
    );
    let _ = writeln!(
        md,
        "| landable (open-loop free-final-time optimum exists) | {}/{n} | not classified |",
        landable.len()
    );
    let _ = writeln!(
        md,
        "| landed within 0.5 m, 0.5 m/s among landable runs | {}/{} ({:.1} %) | — |",
        ok(0.5, 0.5, &landable),
        landable.len(),
        100.0 * ok(0.5, 0.5, &landable) as f64 / landable.len().max(1) as f64
    );
    let mut d: Vec<f64> = landed.iter().map(|r| r.distance()).collect();
    let mut v: Vec<f64> = landed.iter().map(|r| r.speed()).collect();
    let mut m: Vec<f64> = landed.iter().map(|r| r.last.m).collect();
    let _ = writeln!(md, "| distance min / median / max (landed) [m] | {} | |", stats(&mut d));
    let _ = writeln!(md, "| touchdown speed min / median / max [m/s] | {} | |", stats(&mut v));
    let _ = writeln!(md, "| final mass min / median / max [kg] | {} | |", stats(&mut m));
    let solves: u32 = runs.iter().map(|r| r.solves).sum();
    let failed: u32 = runs.iter().map(|r| r.failures).sum();
    let _ = writeln!(md, "| solves (failed) | {solves} ({failed}) | |");
    let (flown, lossy, known) = flown_burn(runs);
    let _ = writeln!(
        md,
        "| flown landing plans: propellant burned beyond the thrust (σ > ‖u‖) | {:.0} of {:.0} kg ({:.1} %); over {:.0} % in {lossy}/{known} runs | not measured |",
        flown.unthrusted,
        flown.burned,
        if flown.burned > 0.0 {
            100.0 * flown.unthrusted / flown.burned
        } else {
            0.0
        },
        100.0 * LOSSY_SHARE,
    );
    if let Some(w) = wall {
        let _ = writeln!(md, "| wall-clock time | {w:.1} s | |");
    }
    let missed: Vec<String> = landable
        .iter()
        .filter(|r| !r.landed(0.5, 0.5))
        .map(|r| format!("{} ({}, {:.2} m, {:.2} m/s)", r.i, r.end, r.distance(), r.speed()))
        .collect();
    if !missed.is_empty() {
        let _ = writeln!(md, "\nLandable runs not landed: {}", missed.join(", "));
    }
    md
}

/// Share of a scatter panel's range added above the samples for the legend.
const LEGEND_ROOM: f64 = 0.22;

/// `scatter.svg`: initial positions and velocities coloured by outcome.
fn scatter(runs: &[RunResult], file: &Path, title: &str) -> Result<(), Failure> {
    let fail = |e: &dyn std::fmt::Display| Failure::Failed(format!("cannot draw `{}`: {e}", file.display()));
    let root = SVGBackend::new(file, (1200, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (left, right) = root.split_horizontally(600);
    let classes = [
        ("landed (0.5 m, 0.5 m/s)", RGBColor(44, 160, 44)),
        ("landable, not landed", RGBColor(214, 39, 40)),
        ("not landable", RGBColor(160, 160, 160)),
    ];
    let class = |r: &RunResult| {
        if r.landed(0.5, 0.5) {
            0
        } else if r.landable {
            1
        } else {
            2
        }
    };
    let vmax = runs
        .iter()
        .map(|r| r.start.vx.abs().max(r.start.vz.abs()))
        .fold(1.0, f64::max);
    type Get = fn(&State2) -> (f64, f64);
    let areas = [&left, &right];
    let panels: [(&str, &str, (f64, f64), Get); 2] = [
        ("x0 [m]", "z0 [m]", (0.0, BOX), |s| (s.x, s.z)),
        ("vx0 [m/s]", "vz0 [m/s]", (-vmax, vmax), |s| (s.vx, s.vz)),
    ];
    for (k, (area, (xl, yl, (lo, hi), get))) in areas.into_iter().zip(panels).enumerate() {
        let mut chart = ChartBuilder::on(area)
            .caption(if k == 0 { title } else { "initial velocity" }, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            // headroom above the samples for the legend, so it hides none
            .build_cartesian_2d(lo..hi, lo..hi + LEGEND_ROOM * (hi - lo))
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(xl)
            .y_desc(yl)
            .draw()
            .map_err(|e| fail(&e))?;
        for (ci, (label, color)) in classes.iter().enumerate() {
            let color = *color;
            chart
                .draw_series(
                    runs.iter()
                        .filter(|r| class(r) == ci)
                        .map(|r| Circle::new(get(&r.start), 3, color.filled())),
                )
                .map_err(|e| fail(&e))?
                .label(*label)
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(&e))?;
    }
    root.present().map_err(|e| fail(&e))
}

/// Writes a campaign's outputs; `variant` says how it differs from the
/// thesis's configuration (empty when it does not).
fn write_outputs(
    dir: &Path,
    name: &str,
    variant: &str,
    thesis: &str,
    runs: &[RunResult],
    wall: Option<f64>,
) -> Result<(), Failure> {
    let io = |p: &Path, e: std::io::Error| Failure::Failed(format!("cannot write `{}`: {e}", p.display()));
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut csv = format!("{HEADER}\n");
    for r in runs {
        csv.push_str(&csv_line(r));
        csv.push('\n');
    }
    let p = dir.join("runs.csv");
    std::fs::write(&p, csv).map_err(|e| io(&p, e))?;
    let md = summary(name, variant, thesis, runs, wall);
    let p = dir.join("summary.md");
    std::fs::write(&p, &md).map_err(|e| io(&p, e))?;
    let landable = runs.iter().filter(|r| r.landable).count();
    let (flown, _, _) = flown_burn(runs);
    let json = json!({
        "campaign": name,
        "variant": variant,
        "runs": runs.len(),
        "landed_0_5": runs.iter().filter(|r| r.landed(0.5, 0.5)).count(),
        "landed_2": runs.iter().filter(|r| r.landed(2.0, 2.0)).count(),
        "landable": landable,
        "landed_0_5_of_landable": runs.iter().filter(|r| r.landable && r.landed(0.5, 0.5)).count(),
        "wall_s": wall,
        "flown_burned_kg": flown.burned,
        "flown_unthrusted_kg": flown.unthrusted,
        "thesis": thesis,
    });
    let p = dir.join("summary.json");
    std::fs::write(&p, serde_json::to_string_pretty(&json).unwrap_or_default()).map_err(|e| io(&p, e))?;
    scatter(
        runs,
        &dir.join("scatter.svg"),
        &format!("{}: initial position", name.to_uppercase()),
    )?;
    print!("{md}");
    println!(
        "\nwrote {}/{{runs.csv,summary.md,summary.json,scatter.svg}}",
        dir.display()
    );
    crate::sim::png::beside_svgs(dir);
    Ok(())
}

fn merge(args: &Args) -> Result<(), Failure> {
    let mut runs = Vec::new();
    let mut name = String::new();
    for d in &args.dirs {
        let p = d.join("runs.csv");
        let text = std::fs::read_to_string(&p).map_err(|e| {
            Failure::Failed(format!(
                "cannot read `{}`: {e} (a shard's output directory?)",
                p.display()
            ))
        })?;
        runs.extend(text.lines().skip(1).filter_map(parse_line));
        if let Some(n) = d.file_name().and_then(|n| n.to_str()) {
            name = n.split('-').next().unwrap_or(n).to_string();
        }
    }
    if runs.is_empty() {
        return Err(Failure::Failed("no runs in the given directories".into()));
    }
    runs.sort_by_key(|r| r.i);
    runs.dedup_by_key(|r| r.i);
    let thesis = campaign(&name).map_or("", |c| c.thesis);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::cross::workspace_root().join("target/mc/merged"));
    write_outputs(&out, &name, "", thesis, &runs, None)
}

/// The runs of a campaign still to fly, shared by its worker threads.
struct Queue<'a> {
    c: &'a Campaign,
    guidance: &'a Guidance,
    seed: u64,
    todo: &'a [usize],
    next: &'a AtomicUsize,
    results: &'a Mutex<Vec<RunResult>>,
    clock: Instant,
}

impl Queue<'_> {
    /// One worker: flies runs with `planner` until none are left, with a
    /// progress line.
    fn work<P: Planner>(&self, judge: &mut GeneratedOwned, planner: &mut P) {
        loop {
            let k = self.next.fetch_add(1, Ordering::Relaxed);
            let Some(&i) = self.todo.get(k) else { break };
            let r = fly_one(self.c, self.guidance, self.seed, i, judge, planner);
            let mut all = self.results.lock().unwrap_or_else(|e| e.into_inner());
            all.push(r);
            let done = all.len();
            let landed = all.iter().filter(|r| r.landed(0.5, 0.5)).count();
            let el = self.clock.elapsed().as_secs_f64();
            let eta = el / done as f64 * (self.todo.len() - done) as f64;
            eprint!(
                "\r{}: {done}/{} runs, {landed} landed, {el:.0} s elapsed, ~{eta:.0} s to go   ",
                self.c.name,
                self.todo.len()
            );
        }
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    if args.test == "merge" {
        return merge(args);
    }
    let Some(mut c) = campaign(&args.test) else {
        return Err(Failure::Failed(format!("no campaign `{}`", args.test)));
    };
    let policy = match args.horizon {
        super::HorizonChoice::Ttg => Horizon::TimeToGo,
        super::HorizonChoice::Tpuf => Horizon::Tpuf(0.2),
        super::HorizonChoice::Receding => Horizon::Receding,
    };
    super::check_min_throttle(args.min_throttle)?;
    super::check_period(args.period)?;
    super::check_ignition(args.ignition, policy)?;
    if let Some(f) = args.min_throttle {
        c.vehicle.min_throttle = f;
    }
    let variant = super::variant_suffix(args.min_throttle, args.ignition, args.period);
    let guidance = Guidance {
        policy,
        period: args.period,
        ignition: args.ignition.into(),
        ..Guidance::DEFAULT
    };
    let total = args.runs.unwrap_or(c.runs);
    let (shard, shards) = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let todo: Vec<usize> = (0..total)
        .filter(|i| i % shards == shard && (args.only.is_empty() || args.only.contains(i)))
        .collect();
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 64);
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let clock = Instant::now();
    let seed = args.seed;
    let clarabel = match args.solver {
        SolverChoice::Clarabel => Some(Clarabel::load(&crate::cross::workspace_root())?),
        _ => None,
    };
    let queue = Queue {
        c: &c,
        guidance: &guidance,
        seed,
        todo: &todo,
        next: &next,
        results: &results,
        clock,
    };
    std::thread::scope(|s| {
        for _ in 0..threads {
            let _ = std::thread::Builder::new().stack_size(256 << 20).spawn_scoped(s, || {
                let mut judge = GeneratedOwned::new();
                match (args.solver, &clarabel) {
                    (SolverChoice::Clarabel, Some(cl)) => queue.work(&mut judge, &mut cl.clone()),
                    (SolverChoice::GeneratedF32, _) => queue.work(&mut judge, &mut GeneratedF32Owned::new()),
                    _ => queue.work(&mut judge, &mut GeneratedOwned::new()),
                }
            });
        }
    });
    eprintln!();
    let mut runs = results.into_inner().unwrap_or_else(|e| e.into_inner());
    runs.sort_by_key(|r| r.i);
    let wall = clock.elapsed().as_secs_f64();
    let dir = args.out.clone().unwrap_or_else(|| {
        let suffix = args
            .shard
            .as_ref()
            .map_or(String::new(), |_| format!("-shard{shard}of{shards}"));
        let solver = match args.solver {
            SolverChoice::Generated => String::new(),
            other => format!("-{}", other.name()),
        };
        crate::cross::workspace_root().join(format!("target/mc/{}{variant}{solver}{suffix}", c.name))
    });
    let mut described = if variant.is_empty() {
        String::new()
    } else {
        format!(
            "Not the thesis's configuration: throttle floor {} % of the maximum thrust, ignition {}, guidance period {} s (landable: judged with free ignition when there is a floor).",
            100.0 * c.vehicle.min_throttle,
            guidance.ignition.name(),
            args.period
        )
    };
    if args.solver != SolverChoice::Generated {
        let flown = format!(
            "Flown with the `{}` back end (landable judged with the f64 generated solver).",
            args.solver.name()
        );
        described = if described.is_empty() {
            flown
        } else {
            format!("{described} {flown}")
        };
    }
    write_outputs(&dir, c.name, &described, c.thesis, &runs, Some(wall))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seeded_run_is_reproducible_to_the_bit() {
        let c = campaign("mc1").unwrap_or_else(|| unreachable!());
        let (a, b) = std::thread::Builder::new()
            .stack_size(256 << 20)
            .spawn(move || {
                let (mut judge, mut p) = (GeneratedOwned::new(), GeneratedOwned::new());
                let a = fly_one(&c, &Guidance::DEFAULT, 7, 3, &mut judge, &mut p);
                let b = fly_one(&c, &Guidance::DEFAULT, 7, 3, &mut judge, &mut GeneratedOwned::new());
                (a, b)
            })
            .and_then(|h| h.join().map_err(|_| std::io::Error::other("panicked")))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.start, b.start);
        assert_eq!(a.last, b.last);
        assert_eq!(
            (a.t.to_bits(), a.solves, a.landable),
            (b.t.to_bits(), b.solves, b.landable)
        );
        // the CSV row carries the run exactly
        let back = parse_line(&csv_line(&a)).unwrap_or_else(|| unreachable!());
        assert_eq!((back.i, back.start, back.last, back.end), (a.i, a.start, a.last, a.end));
        assert_eq!(back.burn, a.burn);
        assert!(a.burn.burned > 0.0 && a.burn.unthrusted >= 0.0, "{:?}", a.burn);
    }

    #[test]
    fn runs_differ_and_stay_in_the_box() {
        let c = campaign("mc2").unwrap_or_else(|| unreachable!());
        let s: Vec<State2> = (0..100).map(|i| initial(&c, 1, i)).collect();
        assert!(
            s.iter()
                .all(|s| (0.0..=BOX).contains(&s.x) && (100.0..=BOX).contains(&s.z))
        );
        assert!(s.iter().all(|s| s.vx.abs() <= 500.0 && s.vz.abs() <= 500.0));
        assert!(s.windows(2).all(|w| w[0] != w[1]));
        assert_eq!(initial(&c, 1, 5), s[5]);
        assert_ne!(initial(&c, 2, 5), s[5]);
    }

    #[test]
    fn shards_parse_and_bad_ones_say_how() {
        assert!(matches!(parse_shard("3/16"), Ok((3, 16))));
        for bad in ["16/16", "a/2", "1", "1/0"] {
            match parse_shard(bad) {
                Err(Failure::Input(d)) => assert!(format!("{d}").contains("I/N"), "{bad}"),
                _ => panic!("`{bad}` accepted"),
            }
        }
    }
}
