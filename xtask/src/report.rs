//! `cargo xtask report SPEC`: what one spec's generated solver costs.
//!
//! - Host: release compile time of the generated-solver crate (after
//!   `cargo clean -p generated-solver --release`; the crate holds every
//!   generated module, not only SPEC's).
//! - Cortex-M7 (thumbv7em-none-eabihf, `-C target-cpu=cortex-m7`):
//!   `.text/.rodata/.data/.bss` of the size probe (`firmware/probe`) linking
//!   SPEC's module, at opt-level 3 and "s", against the baseline probe
//!   (`PROBE_SPEC=none`) so the solver's share is the difference; the
//!   target's `size_of` of its `Solver` and `Params`; and the panic link
//!   check.
//! - For landing_n150, the solver the guidance flies, and landing_f32_n150,
//!   its f32 twin: the board images (`cargo xtask firmware`; the f32 one
//!   has the emulated controller's only), their flash and RAM against the
//!   controller's budget, and the real-time budget: case B in closed loop
//!   on the emulated Cortex-M7 (`cargo xtask pil SPEC`), the estimated
//!   solve and guidance-step times against the 20 ms target and the
//!   guidance period.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use codegen::diag::Diagnostic;
use serde_json::json;

use crate::Failure;
use crate::cross::{self, BASELINE, Opt, ProbeElf, Sizes};

/// Arguments of `cargo xtask report`.
#[derive(clap::Args)]
pub struct Args {
    /// The spec file, e.g. `spec/tiny_n3.toml`; its solver must have been
    /// generated (`cargo xtask gen SPEC`).
    spec: PathBuf,
    /// Also write the figures to this JSON file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// One optimisation level: the baseline probe and the spec's.
struct Row {
    opt: Opt,
    baseline: ProbeElf,
    spec: ProbeElf,
    /// The spec's probe ELF.
    elf: PathBuf,
    /// The linker's messages when the spec's probe overflows the Teensy 4.1.
    does_not_fit: Option<String>,
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(cross::workspace_root());
    cmd
}

fn run_cargo(what: &str, args: &[&str]) -> Result<(), Failure> {
    let out = cross::output(what, cargo().args(args))?;
    if out.status.success() {
        return Ok(());
    }
    Err(Failure::Failed(format!(
        "{what} failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    )))
}

/// Seconds of `cargo build --release -p generated-solver` after cleaning only
/// that package (its dependencies are built first, untimed).
fn host_compile_seconds() -> Result<f64, Failure> {
    let build = ["build", "--release", "--quiet", "-p", "generated-solver"];
    run_cargo("cargo build --release -p generated-solver", &build)?;
    run_cargo(
        "cargo clean -p generated-solver --release",
        &["clean", "--release", "--quiet", "-p", "generated-solver"],
    )?;
    let start = Instant::now();
    run_cargo("cargo build --release -p generated-solver", &build)?;
    Ok(start.elapsed().as_secs_f64())
}

fn probe(tc: cross::Toolchain, spec: &str, opt: Opt) -> Result<(ProbeElf, cross::Probe), Failure> {
    eprintln!("    probe PROBE_SPEC={spec} ({})", opt.label());
    let probe = cross::build_probe(tc, spec, opt)?;
    Ok((cross::measure(&probe.elf)?, probe))
}

fn diff(a: u64, b: u64) -> i64 {
    i64::try_from(a).unwrap_or(i64::MAX) - i64::try_from(b).unwrap_or(i64::MAX)
}

fn sizes_json(s: &Sizes) -> serde_json::Value {
    json!({
        "text": s.text, "rodata": s.rodata, "data": s.data, "bss": s.bss,
        "flash": s.flash(), "ram": s.ram(),
    })
}

fn share_json(s: &Sizes, b: &Sizes) -> serde_json::Value {
    let [text, rodata, data, bss, flash, ram] = share(s, b);
    json!({ "text": text, "rodata": rodata, "data": data, "bss": bss, "flash": flash, "ram": ram })
}

fn print_row(label: &str, cells: [i64; 6]) {
    let [text, rodata, data, bss, flash, ram] = cells;
    println!("  {label:<24} {text:>9} {rodata:>9} {data:>9} {bss:>9} {flash:>9} {ram:>9}");
}

fn cells(s: &Sizes) -> [u64; 6] {
    [s.text, s.rodata, s.data, s.bss, s.flash(), s.ram()]
}

/// What the spec's probe adds to the baseline's, cell by cell.
fn share(s: &Sizes, b: &Sizes) -> [i64; 6] {
    let (s, b) = (cells(s), cells(b));
    std::array::from_fn(|i| diff(s[i], b[i]))
}

/// The board images that fly the solver of spec `name` (`cargo xtask
/// firmware`), built and measured with its report: the f64 landing solver's
/// emulated controller and Teensy images, the f32 one's emulated and Teensy
/// images; none for the other specs.
fn board_images(tc: cross::Toolchain, name: &str) -> Result<Vec<crate::firmware::Image>, Failure> {
    if matches!(name, "landing_n150" | "landing_f32_n150") {
        eprintln!("    board images (cargo xtask firmware)");
    }
    Ok(match name {
        "landing_n150" => vec![
            crate::firmware::build_qemu_controller(tc)?,
            crate::firmware::build_teensy_controller(tc)?,
            crate::firmware::build_teensy_flight(tc)?,
        ],
        "landing_f32_n150" => vec![
            crate::firmware::build_qemu_controller_f32(tc)?,
            crate::firmware::build_teensy_controller_f32(tc)?,
        ],
        _ => Vec::new(),
    })
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    let template = codegen::spec::load(&args.spec)?;
    let name = template.name.clone();
    let spec_path = args.spec.display().to_string();
    if !cross::module_generated(&name) {
        return Err(Failure::Input(
            Diagnostic::new(format!(
                "the solver for `{spec_path}` has not been generated yet: generated-solver has no module `{name}`"
            ))
            .with_help(format!("run `cargo xtask gen {spec_path}` first")),
        ));
    }

    eprintln!("==> report for {spec_path} (module {name})");
    let (generated, gen_s) = crate::generate::generate(&args.spec)?;
    let generation = Generation {
        seconds: gen_s,
        lines: generated.lines(),
        kkt_dim: generated.kkt.dim(),
        nnz_l: generated.kkt.symbolic.nnz_l(),
        flops: generated.kkt.symbolic.flops(),
        strategy: codegen::emit::strategy_name(generated.strategy),
    };
    let tc = cross::ensure_toolchain()?;
    eprintln!("    host: cargo build --release -p generated-solver (after cargo clean -p)");
    let compile_s = host_compile_seconds()?;
    let mut rows = Vec::new();
    for opt in [Opt::O3, Opt::Os] {
        let (baseline, _) = probe(tc, BASELINE, opt)?;
        let (spec, p) = probe(tc, &name, opt)?;
        rows.push(Row {
            opt,
            baseline,
            spec,
            elf: p.elf,
            does_not_fit: p.does_not_fit,
        });
    }
    let panics = cross::panic_report(tc, &name, &rows[0].elf)?;
    let images = board_images(tc, &name)?;
    // the specs `cargo xtask pil` flies on the emulated controller
    let budget = if crate::firmware::PIL_SPECS.contains(&name.as_str()) {
        Some(real_time_budget(&name)?)
    } else {
        None
    };

    println!();
    println!("report: {spec_path} (module generated_solver::{name})");
    println!();
    println!(
        "generation: {:.2} s, {} lines (KKT dimension {}, nnz(L) {}, {} flops per factorisation, `{}` unrolling)",
        generation.seconds,
        generation.lines,
        generation.kkt_dim,
        generation.nnz_l,
        generation.flops,
        generation.strategy
    );
    println!("host: release compile of generated-solver: {compile_s:.1} s (whole crate: every generated module)");
    println!();
    println!(
        "{} -C target-cpu={}: probe ELF sizes in bytes",
        cross::TARGET,
        cross::CPU
    );
    println!(
        "  ({}; firmware/probe, lto, codegen-units=1, panic=abort)",
        tc.describe()
    );
    println!(
        "  {:<24} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "build", ".text", ".rodata", ".data", ".bss", "flash", "ram"
    );
    for row in &rows {
        let opt = row.opt.label();
        let b = row.baseline.sizes;
        print_row(&format!("{opt} baseline (none)"), cells(&b).map(|v| diff(v, 0)));
        let s = row.spec.sizes;
        let mark = if row.does_not_fit.is_some() { " *" } else { "" };
        print_row(&format!("{opt} {name}{mark}"), cells(&s).map(|v| diff(v, 0)));
        print_row(&format!("{opt} solver share"), share(&s, &b));
    }
    println!("  flash = .text + .rodata + .data; ram = .data + .bss (static; stack not counted)");
    for row in &rows {
        if let Some(msg) = &row.does_not_fit {
            println!(
                "  * {}: does not fit the Teensy 4.1 (7936 KiB flash, 512 KiB DTCM; measured with unbounded regions):",
                row.opt.label()
            );
            for line in msg.lines() {
                println!("      {line}");
            }
        }
    }
    let p = &rows[0].spec;
    println!(
        "  static solver: size_of::<{name}::Solver>() = {} bytes, size_of::<{name}::Params>() = {} bytes ({})",
        p.solver_size_of,
        p.params_size_of,
        cross::TARGET
    );
    for line in panics.lines(&name) {
        println!("  {line}");
    }
    if !images.is_empty() {
        println!();
        println!("board images with {name} (cargo xtask firmware):");
        for line in images.iter().flat_map(crate::firmware::Image::describe) {
            println!("  {line}");
        }
    }
    if let Some(b) = &budget {
        let e = &b["estimate_ms_cpi1_600mhz"];
        let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
        println!();
        println!("real-time budget, case B flown in closed loop on the emulated Cortex-M7 (cargo xtask pil {name}):");
        println!(
            "  estimate (instruction count, CPI 1, 600 MHz): solve median {:.1} ms, worst {:.1} ms (target {:.0} ms: {})",
            f(&e["solve_median"]),
            f(&e["solve_max"]),
            f(&b["target_ms"]),
            if f(&e["solve_max"]) <= f(&b["target_ms"]) {
                "met"
            } else {
                "MISSED"
            }
        );
        println!(
            "  guidance step median {:.1} ms, worst {:.1} ms of the {:.0} ms guidance period ({:.0} %); \
             the arrival-time search {:.1} ms; touchdown bit-identical to the host: {}",
            f(&e["step_median"]),
            f(&e["step_max"]),
            f(&b["guidance_period_s"]) * 1e3,
            f(&b["step_share_of_period"]) * 100.0,
            f(&e["search"]),
            b["bit_identical"].as_bool().unwrap_or(false)
        );
        let (peak, reserved) = (b["stack_peak_bytes"].as_u64(), b["stack_reserved_bytes"].as_u64());
        if let (Some(peak), Some(reserved)) = (peak, reserved) {
            println!(
                "  controller stack: peak {peak} bytes ({:.1} KiB) of the {} KiB the Teensy images reserve",
                peak as f64 / 1024.0,
                reserved >> 10
            );
        }
    }

    if let Some(path) = &args.json {
        write_json(
            path,
            &spec_path,
            &name,
            tc,
            compile_s,
            &generation,
            &rows,
            &panics,
            &images,
            budget.as_ref(),
        )?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// The real-time budget of the solver of spec `name` in the guidance:
/// `cargo xtask pil NAME --json` (case B in closed loop on the emulated
/// Cortex-M7), its figures as JSON.
fn real_time_budget(name: &str) -> Result<serde_json::Value, Failure> {
    eprintln!("    real-time budget: cargo xtask pil {name} (case B on QEMU, about a minute)");
    let exe = std::env::current_exe().map_err(|e| Failure::Failed(format!("cannot find this xtask binary: {e}")))?;
    let path = cross::workspace_root()
        .join("target")
        .join(format!("pil-report-{name}.json"));
    let out = Command::new(exe)
        .args(["pil", name, "--json"])
        .arg(&path)
        .output()
        .map_err(|e| Failure::Failed(format!("cannot run cargo xtask pil: {e}")))?;
    if !out.status.success() {
        return Err(Failure::Failed(format!(
            "cargo xtask pil {name} failed ({}):\n{}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    let text =
        std::fs::read_to_string(&path).map_err(|e| Failure::Failed(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| Failure::Failed(format!("cannot parse {}: {e}", path.display())))
}

/// Figures of the generation itself.
struct Generation {
    seconds: f64,
    lines: usize,
    kkt_dim: usize,
    nnz_l: usize,
    flops: usize,
    strategy: &'static str,
}

#[allow(clippy::too_many_arguments)]
fn write_json(
    path: &Path,
    spec_path: &str,
    name: &str,
    tc: cross::Toolchain,
    compile_s: f64,
    generation: &Generation,
    rows: &[Row],
    panics: &cross::PanicReport,
    images: &[crate::firmware::Image],
    budget: Option<&serde_json::Value>,
) -> Result<(), Failure> {
    let mut probes = serde_json::Map::new();
    for row in rows {
        let b = &row.baseline.sizes;
        let p = &row.spec;
        let value = json!({
            "baseline": sizes_json(b),
            "spec": sizes_json(&p.sizes),
            "solver_share": share_json(&p.sizes, b),
            "solver_size_of": p.solver_size_of,
            "params_size_of": p.params_size_of,
            "fits_teensy41": row.does_not_fit.is_none(),
            "does_not_fit": row.does_not_fit,
        });
        probes.insert(row.opt.label().to_owned(), value);
    }
    let panic_json = json!({
        "free": panics.free,
        "summary": panics.summary(),
        "call_sites": panics.call_sites(),
        "sites": panics.sites,
        "symbols": panics.symbols,
    });
    let images: Vec<_> = images
        .iter()
        .map(|i| {
            json!({
                "name": i.name,
                "flash": i.sizes.flash(),
                "ram": i.ram(),
                "stack": i.stack,
                "stack_counted_in_ram": i.stack_reserved,
                "solvers_size_of": i.solvers,
            })
        })
        .collect();
    let doc = json!({
        "images": images,
        "real_time_budget": budget,
        "spec": spec_path,
        "module": name,
        "generation": {
            "seconds": generation.seconds,
            "lines": generation.lines,
            "kkt_dim": generation.kkt_dim,
            "nnz_l": generation.nnz_l,
            "flops": generation.flops,
            "strategy": generation.strategy,
        },
        "host": {
            "release_compile_s": compile_s,
            "what": "cargo build --release -p generated-solver after cargo clean -p generated-solver --release (whole crate)",
        },
        "target": cross::TARGET,
        "cpu": cross::CPU,
        "toolchain": tc.name(),
        "probe": probes,
        "panic_paths": panic_json,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Failed(format!("JSON: {e}")))?;
    std::fs::write(path, text + "\n").map_err(|e| Failure::Failed(format!("cannot write {}: {e}", path.display())))
}
