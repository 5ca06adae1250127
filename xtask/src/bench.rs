//! `cargo xtask bench`: the generated solver and clarabel, alternately, in
//! one process, on the same draws, at the same tolerance (1e-8).

use std::path::PathBuf;
use std::time::Instant;

use codegen::draws::draw;
use codegen::oracle::{self, OracleSettings};
use generated_solver::ipm::Settings;
use serde_json::json;

use crate::Failure;
use crate::verify::solver_for;

/// Arguments of `cargo xtask bench`.
#[derive(clap::Args)]
pub struct Args {
    /// The spec file, e.g. `spec/landing_n150.toml`.
    spec: PathBuf,
    /// Parameter draws (the defaults are draw 0's neighbourhood; see `verify`).
    #[arg(long, default_value_t = 10)]
    draws: usize,
    /// Solves of each draw by each solver.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// Seed of the draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also write the figures to this JSON file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    #[command(flatten)]
    correctors: crate::verify::Correctors,
}

/// Median and the 10th and 90th percentiles of `v` (sorted in place).
fn spread(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| {
        v.get(((v.len().saturating_sub(1)) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    (at(0.5), at(0.1), at(0.9))
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    let t = codegen::spec::load(&args.spec)?;
    let correctors = args.correctors.for_spec(&t)?;
    let mut solver = solver_for(&t.name)?;
    let settings = Settings::<f64> {
        max_centrality_correctors: correctors,
        ..Settings::default()
    };
    let cl = OracleSettings::default();
    let (mut tg, mut tc) = (Vec::new(), Vec::new());
    let (mut ig, mut ic) = (Vec::new(), Vec::new());
    let mut statuses = Vec::new();
    for i in 0..args.draws {
        let values = draw(&t.params, args.seed, i);
        let prob = t.instantiate(&values)?;
        let slices: Vec<&[f64]> = values.values.iter().map(Vec::as_slice).collect();
        for _ in 0..args.repeats {
            let start = Instant::now();
            let info = solver.solve_dyn(&slices, &settings);
            tg.push(start.elapsed().as_secs_f64());
            let r = oracle::solve(&prob, &cl);
            tc.push(r.solve_time);
            ig.push(f64::from(info.iterations));
            ic.push(f64::from(r.iterations));
            statuses.push((format!("{:?}", info.status), format!("{:?}", r.status)));
        }
    }
    // time per iteration of each solve, paired before the sorts below
    let per_it = |t: &[f64], it: &[f64]| -> Vec<f64> { t.iter().zip(it).map(|(t, i)| t / i.max(1.0)).collect() };
    let (mut pg, mut pc) = (per_it(&tg, &ig), per_it(&tc, &ic));
    let (pgm, _, _) = spread(&mut pg);
    let (pcm, _, _) = spread(&mut pc);
    let (gm, g10, g90) = spread(&mut tg);
    let (cm, c10, c90) = spread(&mut tc);
    let (igm, _, ig90) = spread(&mut ig);
    let (icm, _, ic90) = spread(&mut ic);
    let n = tg.len();
    // the f64 defaults become an f32 solver's own (`Settings::from_f64`)
    let tolerance = match t.options.scalar {
        codegen::template::Scalar::F64 => "tolerance 1e-8",
        codegen::template::Scalar::F32 => "tolerance 1e-8 (the f32 solver at its own default, 1e-6)",
    };
    println!(
        "{}: {} draws x {} solves each, {tolerance}, one process, alternating; generated with {} centrality corrector(s) per iteration",
        t.name, args.draws, args.repeats, correctors
    );
    println!("  solver      median      p10 .. p90            iterations (median, p90)");
    println!(
        "  generated   {:8.3} ms  {:.3} .. {:.3} ms    {igm:.0}, {ig90:.0}",
        gm * 1e3,
        g10 * 1e3,
        g90 * 1e3
    );
    println!(
        "  clarabel    {:8.3} ms  {:.3} .. {:.3} ms    {icm:.0}, {ic90:.0}   (clarabel's own solve timer)",
        cm * 1e3,
        c10 * 1e3,
        c90 * 1e3
    );
    let same = statuses
        .iter()
        .filter(|(a, b)| codegen::verify::class(a) == codegen::verify::class(b))
        .count();
    println!(
        "  per iteration (median over the solves): generated {:.1} µs, clarabel {:.1} µs",
        pgm * 1e6,
        pcm * 1e6
    );
    println!("  statuses agree on {same}/{n} solves");
    let speedup = cm / gm;
    if let Some(path) = &args.json {
        let doc = json!({
            "spec": t.name,
            "solves": n,
            "centrality_correctors": correctors,
            "generated_ms": {"median": gm * 1e3, "p10": g10 * 1e3, "p90": g90 * 1e3},
            "clarabel_ms": {"median": cm * 1e3, "p10": c10 * 1e3, "p90": c90 * 1e3},
            "iterations": {"generated_median": igm, "clarabel_median": icm},
            "per_iteration_us": {"generated_median": pgm * 1e6, "clarabel_median": pcm * 1e6},
            "speedup": speedup,
        });
        std::fs::write(path, serde_json::to_string_pretty(&doc).unwrap_or_default())
            .map_err(|e| Failure::Failed(format!("{}: {e}", path.display())))?;
    }
    println!("speedup vs clarabel: {speedup:.1}x");
    Ok(())
}
