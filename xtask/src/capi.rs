//! `cargo xtask capi`: the generated solvers from C. Builds the static
//! library `libsocp_capi.a` (`generated-solver/capi/`), compiles
//! `generated-solver/capi/c/check.c` against the generated headers with the
//! host's C compiler (`-std=c11 -Wall -Wextra -Werror -pedantic`), runs it,
//! and compares every line it prints (statuses, iteration counts, objective
//! and solution bits, accessors, struct sizes) with the same figures taken
//! through the Rust API in this process: they must agree to the bit. Then
//! the same C file, freestanding, on the emulated Cortex-M7: the library
//! built for thumbv7em-none-eabihf, check.c and its runtime `m7.c`
//! compiled by clang, linked by ld.lld (`m7.ld`), run on QEMU's mps2-an500
//! under `-icount shift=0`; its lines must be the host's, bit for bit, and
//! its solves' SysTick ticks give their instruction counts. And the same
//! solves from Python (`generated-solver/python/check.py`, ctypes over the
//! library's shared build `libsocp_capi.so` and the generated modules).

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};

use generated_solver::capi::{CInfo, CSettings, status_code};
use generated_solver::ipm::{Info, Settings};
use generated_solver::{landing_f32_n150, landing_n150, tiny_n3};

use serde_json::json;

use crate::Failure;
use crate::cross::{Toolchain, apt_install, dpkg_installed, output, scrub_env, workspace_root};

/// Build the C interface's library, compile a C program against the
/// generated headers, run it on the host and on the emulated Cortex-M7, run
/// the same from Python, and check every solve against the Rust API's.
///
/// The C program (`generated-solver/capi/c/check.c`) solves tiny_n3,
/// landing_n150 and landing_f32_n150 through `<spec>_solve`, reads the
/// solution back through the accessors and prints the bits; it also checks
/// the misuse paths (NULL pointers, a stage out of range, NaN and
/// out-of-range parameters, an iteration limit from C's settings).
/// `generated-solver/python/check.py` does the same through the generated
/// Python modules. This command prints the same lines from the Rust API
/// and fails unless all agree.
#[derive(clap::Args)]
pub struct Args {
    /// The host's C compiler (default: `$CC`, else `cc`).
    #[arg(long)]
    cc: Option<String>,
    /// Only the host: skip the Cortex-M7 run (which needs the cross
    /// toolchain, clang and QEMU, installed with apt-get when missing).
    #[arg(long)]
    host_only: bool,
    /// Also write the figures (the lines compared, sizes, instruction
    /// counts) to this JSON file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// The C compiler of the Cortex-M7 build, and its Debian package.
const CLANG: &str = "clang-14";
/// Instructions per SysTick tick under `-icount shift=0` (`m7.c`).
const INSTRUCTIONS_PER_TICK: u64 = 40;
/// The Teensy 4.1's core clock, for the time estimate.
const CLOCK_HZ: f64 = 600.0e6;

/// FNV-1a of the little-endian bytes of `values` (as `check.c` hashes them).
fn fnv<const K: usize>(values: impl IntoIterator<Item = [u8; K]>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for bytes in values {
        for b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn hx(v: f64) -> String {
    format!("{:016x}", v.to_bits())
}

fn info_line<T: generated_solver::ipm::Float>(spec: &str, what: &str, i: &Info<T>) -> String {
    let c = CInfo::from_info(i);
    format!(
        "{spec} {what} status={} it={} cost={} res={}",
        status_code(i.status),
        c.iterations,
        hx(c.cost_primal),
        hx(c.res_primal)
    )
}

/// What `check.c` must print, from the Rust API.
fn expected() -> Vec<String> {
    let mut lines = vec![format!(
        "sizes settings={} info={} tiny_n3_params={} landing_n150_params={} landing_f32_n150_params={}",
        size_of::<CSettings>(),
        size_of::<CInfo>(),
        size_of::<tiny_n3::Params>(),
        size_of::<landing_n150::Params>(),
        size_of::<landing_f32_n150::Params>()
    )];

    let mut s = Box::new(tiny_n3::Solver::new());
    let p = tiny_n3::Params::DEFAULT;
    let i = s.solve(&p, &tiny_n3::SETTINGS);
    lines.push(info_line("tiny_n3", "defaults", &i));
    let b = |v: &[f64]| fnv(v.iter().map(|x| x.to_le_bytes()));
    lines.push(format!(
        "tiny_n3 vectors x={:016x} s={:016x} z={:016x}",
        b(s.primal()),
        b(s.slacks()),
        b(s.duals())
    ));
    let u = s.u(2).unwrap_or([f64::NAN; 2]);
    lines.push(format!(
        "tiny_n3 accessors u={},{} speed3={} effort={}",
        hx(u[0]),
        hx(u[1]),
        hx(s.speed(3).unwrap_or(f64::NAN)),
        hx(s.effort())
    ));
    // the progress callback: calls counted, the last iteration kept
    static CALLS: AtomicU32 = AtomicU32::new(0);
    static LAST: AtomicU32 = AtomicU32::new(0);
    fn count(i: &Info<f64>) {
        CALLS.fetch_add(1, Ordering::Relaxed);
        LAST.store(i.iterations, Ordering::Relaxed);
    }
    let logged = Settings {
        on_iteration: Some(count),
        ..tiny_n3::SETTINGS
    };
    let i = s.solve(&p, &logged);
    lines.push(format!(
        "tiny_n3 progress calls={} last={} it={}",
        CALLS.load(Ordering::Relaxed),
        LAST.load(Ordering::Relaxed),
        i.iterations
    ));
    let limited = Settings {
        max_iter: 3,
        ..tiny_n3::SETTINGS
    };
    lines.push(info_line("tiny_n3", "max_iter3", &s.solve(&p, &limited)));

    let mut s = Box::new(landing_n150::Solver::new());
    let mut p = landing_n150::Params::DEFAULT;
    p.r0[0] += 250.0;
    lines.push(info_line(
        "landing_n150",
        "divert",
        &s.solve(&p, &landing_n150::SETTINGS),
    ));
    lines.push(format!("landing_n150 vectors x={:016x}", b(s.primal())));
    let u = s.u(0).unwrap_or([f64::NAN; 2]);
    let rf = s.final_position();
    lines.push(format!(
        "landing_n150 accessors u0={},{} propellant={} thrust0={} rf={},{}",
        hx(u[0]),
        hx(u[1]),
        hx(s.propellant()),
        hx(s.thrust(0).unwrap_or(f64::NAN)),
        hx(rf[0]),
        hx(rf[1])
    ));

    let mut s = Box::new(landing_f32_n150::Solver::new());
    let i = s.solve(&landing_f32_n150::Params::DEFAULT, &landing_f32_n150::SETTINGS);
    lines.push(info_line("landing_f32_n150", "defaults", &i));
    lines.push(format!(
        "landing_f32_n150 vectors x={:016x} propellant={:08x}",
        fnv(s.primal().iter().map(|x| x.to_le_bytes())),
        s.propellant().to_bits()
    ));
    lines
}

/// The path of the host static library, after building it.
fn build_library() -> Result<PathBuf, Failure> {
    let root = workspace_root();
    let target_dir = root.join("target").join("capi");
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    scrub_env(&mut cmd, Toolchain::Rustup);
    cmd.current_dir(&root)
        .args(["build", "--quiet", "--release", "--manifest-path"])
        .arg(root.join("generated-solver").join("capi").join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir);
    let out = output("cargo build (generated-solver/capi)", &mut cmd)?;
    if !out.status.success() {
        return Err(crate::cross::failed("cargo build (generated-solver/capi)", &out));
    }
    Ok(target_dir.join("release").join("libsocp_capi.a"))
}

/// The lines of `printed` that differ from `want` (which has no `m7 `
/// lines: those are measurements, left out), as a report.
fn compare(want: &[String], printed: &str, side: &str) -> Vec<String> {
    let got: Vec<&str> = printed.lines().filter(|l| !l.starts_with("m7 ")).collect();
    let mut differ = Vec::new();
    for k in 0..want.len().max(got.len()) {
        let (w, g) = (want.get(k).map(String::as_str), got.get(k).copied());
        if w != g {
            differ.push(format!(
                "  line {}:\n    {side}: {}\n    Rust: {}",
                k + 1,
                g.unwrap_or("(none)"),
                w.unwrap_or("(none)")
            ));
        }
    }
    differ
}

/// Runs `cmd`, failing with its output unless it succeeds.
fn must(what: &str, cmd: &mut Command) -> Result<std::process::Output, Failure> {
    let out = output(what, cmd)?;
    if !out.status.success() {
        return Err(crate::cross::failed(what, &out));
    }
    Ok(out)
}

/// Every header of `generated-solver/include/` in one translation unit,
/// compiled (syntax only) as C99 by `cc` and as C++17 by `c++`: no two
/// specs' names collide, and C++ callers get the `extern "C"` block. The
/// number of headers.
fn headers_compile(cc: &str) -> Result<usize, Failure> {
    let root = workspace_root();
    let include = root.join("generated-solver").join("include");
    let mut names: Vec<String> = std::fs::read_dir(&include)
        .map_err(|e| Failure::Failed(format!("{}: {e}", include.display())))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".h"))
        .collect();
    names.sort();
    let unit: String = names.iter().map(|n| format!("#include \"{n}\"\n")).collect();
    let dir = root.join("target").join("capi");
    std::fs::create_dir_all(&dir).map_err(|e| Failure::Failed(format!("{}: {e}", dir.display())))?;
    for (compiler, std, file) in [(cc, "-std=c99", "headers.c"), ("c++", "-std=c++17", "headers.cpp")] {
        let path = dir.join(file);
        std::fs::write(&path, &unit).map_err(|e| Failure::Failed(format!("{}: {e}", path.display())))?;
        let mut cmd = Command::new(compiler);
        cmd.args([std, "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only", "-I"])
            .arg(&include)
            .arg(&path);
        must(&format!("{compiler} {std} (every header in one unit)"), &mut cmd)?;
    }
    Ok(names.len())
}

/// What `generated-solver/python/check.py` printed, run on the shared
/// library `so`.
fn run_python(so: &std::path::Path) -> Result<String, Failure> {
    let dir = workspace_root().join("generated-solver").join("python");
    let mut py = Command::new("python3");
    py.current_dir(&dir)
        .arg("check.py")
        .env("SOCP_CAPI_LIB", so)
        .env("PYTHONDONTWRITEBYTECODE", "1");
    let out = output("python3 (the Python check)", &mut py).map_err(|e| match e {
        Failure::Failed(m) => Failure::Failed(format!(
            "{m}\nthe Python check needs python3: `apt-get install python3`"
        )),
        other => other,
    })?;
    let printed = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        return Err(Failure::Failed(format!(
            "the Python check failed ({}):\n{printed}{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    Ok(printed)
}

/// The C check on the emulated Cortex-M7: what it printed, and the ELF.
fn run_m7() -> Result<(String, PathBuf), Failure> {
    let root = workspace_root();
    let tc = crate::cross::ensure_toolchain()?;
    let missing: Vec<&str> = [CLANG, "lld"].into_iter().filter(|p| !dpkg_installed(p)).collect();
    if !missing.is_empty() {
        apt_install(&missing, "the C check on the Cortex-M7")?;
    }
    let qemu = crate::pil::ensure_qemu()?;
    let mut build = crate::cross::cargo_build(tc, "release");
    build
        .arg("--manifest-path")
        .arg(root.join("generated-solver").join("capi").join("Cargo.toml"));
    must(
        "cargo build (generated-solver/capi for thumbv7em-none-eabihf)",
        &mut build,
    )?;
    let lib = crate::cross::cross_dir()
        .join(crate::cross::TARGET)
        .join("release")
        .join("libsocp_capi.a");
    let c = root.join("generated-solver").join("capi").join("c");
    let out_dir = root.join("target").join("capi").join("m7");
    std::fs::create_dir_all(&out_dir).map_err(|e| Failure::Failed(format!("{}: {e}", out_dir.display())))?;
    let mut objects = Vec::new();
    for name in ["check", "m7"] {
        let obj = out_dir.join(format!("{name}.o"));
        let mut cc = Command::new(CLANG);
        cc.args([
            "--target=thumbv7em-none-eabihf",
            "-mcpu=cortex-m7",
            "-mfpu=fpv5-d16",
            "-mfloat-abi=hard",
            "-ffreestanding",
            "-std=c11",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-ffunction-sections",
            "-fdata-sections",
            "-DSOCP_CHECK_BARE_METAL",
            "-I",
        ])
        .arg(root.join("generated-solver").join("include"))
        .arg("-c")
        .arg(c.join(format!("{name}.c")))
        .arg("-o")
        .arg(&obj);
        must(&format!("{CLANG} {name}.c (thumbv7em)"), &mut cc)?;
        objects.push(obj);
    }
    let elf = out_dir.join("check.elf");
    let mut link = Command::new("ld.lld");
    link.arg("-T")
        .arg(c.join("m7.ld"))
        .arg("--gc-sections")
        .args(&objects)
        .arg(&lib)
        .arg("-o")
        .arg(&elf);
    must("ld.lld (the C check for the Cortex-M7)", &mut link)?;
    eprintln!("    {qemu}");
    let mut q = Command::new("timeout");
    q.args(["600", "qemu-system-arm", "-machine", "mps2-an500", "-cpu", "cortex-m7"])
        .args(["-display", "none", "-monitor", "none", "-serial", "none"])
        .args([
            "-icount",
            "shift=0",
            "-semihosting-config",
            "enable=on,target=native",
            "-kernel",
        ])
        .arg(&elf);
    let run = output("qemu-system-arm (the C check)", &mut q)?;
    // QEMU writes the semihosting console (SYS_WRITE0) to its stderr
    let printed = String::from_utf8_lossy(&run.stderr).into_owned();
    if !run.status.success() {
        return Err(Failure::Failed(format!(
            "the C check on the Cortex-M7 failed ({}; 1: a check failed, 3: a fault, 124: timed out):\n{printed}{}",
            run.status,
            String::from_utf8_lossy(&run.stdout)
        )));
    }
    Ok((printed, elf))
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    let root = workspace_root();
    let start = std::time::Instant::now();
    let lib = build_library()?;
    let built = start.elapsed().as_secs_f64();
    let cc = args
        .cc
        .clone()
        .or_else(|| std::env::var("CC").ok())
        .unwrap_or_else(|| "cc".into());
    let exe = root.join("target").join("capi").join("check");
    let source = root.join("generated-solver").join("capi").join("c").join("check.c");
    let mut compile = Command::new(&cc);
    compile
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-I"])
        .arg(root.join("generated-solver").join("include"))
        .arg(&source)
        .arg(&lib)
        // unused specs' code and solvers stay out (rustc puts each function
        // and static in its own section)
        .args(["-lm", "-Wl,--gc-sections", "-o"])
        .arg(&exe);
    let out = output(&format!("{cc} (the C check)"), &mut compile).map_err(|e| match e {
        Failure::Failed(m) => Failure::Failed(format!(
            "{m}\nthe C check needs a C compiler: `apt-get install gcc`, or pass `--cc PATH`"
        )),
        other => other,
    })?;
    if !out.status.success() {
        return Err(crate::cross::failed(
            &format!("{cc} generated-solver/capi/c/check.c"),
            &out,
        ));
    }
    let headers = headers_compile(&cc)?;
    let run = output("the C check", &mut Command::new(&exe))?;
    let printed = String::from_utf8_lossy(&run.stdout).into_owned();
    if !run.status.success() {
        return Err(Failure::Failed(format!(
            "the C check failed ({}):\n{printed}{}",
            run.status,
            String::from_utf8_lossy(&run.stderr)
        )));
    }
    let want = expected();
    for l in printed.lines() {
        println!("  {l}");
    }
    let differ = compare(&want, &printed, "C");
    if !differ.is_empty() {
        return Err(Failure::Failed(format!(
            "the C interface and the Rust API disagree:\n{}",
            differ.join("\n")
        )));
    }
    let size = std::fs::metadata(&lib).map(|m| m.len()).unwrap_or(0);
    let host = crate::cross::sections(&exe)?;
    println!("C headers: all {headers} of generated-solver/include/ in one unit compile as C99 ({cc}) and C++17 (c++)");
    println!(
        "C interface, host: {} lines from C ({cc}, {}) agree bit for bit with the Rust API; {} ({:.1} MB, built in {built:.1} s); {}: {:.1} KB code and constants, {:.1} KB static RAM (three specs)",
        want.len(),
        source.strip_prefix(&root).unwrap_or(&source).display(),
        lib.strip_prefix(&root).unwrap_or(&lib).display(),
        size as f64 / 1e6,
        exe.strip_prefix(&root).unwrap_or(&exe).display(),
        host.flash() as f64 / 1e3,
        host.ram() as f64 / 1e3
    );
    let python = run_python(&lib.with_extension("so"))?;
    let differ = compare(&want, &python, "Python");
    if !differ.is_empty() {
        return Err(Failure::Failed(format!(
            "the Python interface and the Rust API disagree:\n{}",
            differ.join("\n")
        )));
    }
    println!(
        "Python interface (ctypes, generated-solver/python/check.py): the same {} lines, bit for bit",
        want.len()
    );
    let mut report = json!({
        "lines": want,
        "headers": headers,
        "host": {
            "library_bytes": size,
            "program_flash": host.flash(),
            "program_ram": host.ram(),
            "c": "agree",
            "python": "agree",
        },
    });
    let write_json = |report: &serde_json::Value| -> Result<(), Failure> {
        if let Some(path) = &args.json {
            let text = serde_json::to_string_pretty(report).unwrap_or_default();
            std::fs::write(path, text).map_err(|e| Failure::Failed(format!("{}: {e}", path.display())))?;
        }
        Ok(())
    };
    if args.host_only {
        return write_json(&report);
    }
    let (printed, elf) = run_m7()?;
    let differ = compare(&want, &printed, "C on the M7");
    if !differ.is_empty() {
        return Err(Failure::Failed(format!(
            "the C interface on the Cortex-M7 and the Rust API disagree:\n{}",
            differ.join("\n")
        )));
    }
    let sizes = crate::cross::sections(&elf)?;
    println!(
        "C interface, Cortex-M7 (clang, ld.lld, QEMU mps2-an500): the same {} lines, bit for bit; {}: {:.1} KB flash, {:.1} KB static RAM (three specs)",
        want.len(),
        elf.strip_prefix(&root).unwrap_or(&elf).display(),
        sizes.flash() as f64 / 1e3,
        sizes.ram() as f64 / 1e3
    );
    let mut solves = serde_json::Map::new();
    for l in printed.lines().filter_map(|l| l.strip_prefix("m7 ")) {
        let mut it = l.split(" ticks=");
        let (Some(what), Some(ticks)) = (it.next(), it.next().and_then(|t| t.trim().parse::<u64>().ok())) else {
            continue;
        };
        let n = ticks * INSTRUCTIONS_PER_TICK;
        let ms = n as f64 / CLOCK_HZ * 1e3;
        println!(
            "  {what} from C: {:.2} M instructions, {ms:.1} ms at 600 MHz (an estimate, CPI 1)",
            n as f64 / 1e6
        );
        solves.insert(what.to_owned(), json!({ "instructions": n, "ms_at_600mhz_cpi1": ms }));
    }
    report["cortex_m7"] = json!({
        "c": "agree",
        "program_flash": sizes.flash(),
        "program_ram": sizes.ram(),
        "solves": solves,
    });
    write_json(&report)
}
