//! `cargo xtask test`: everything CI checks, in the order that fails fastest.

use std::process::Command;

use crate::Failure;

/// Arguments of `cargo xtask test`.
#[derive(clap::Args)]
pub struct Args {
    /// Skip rustfmt and clippy; run only the tests.
    #[arg(long)]
    no_lint: bool,
    /// Skip the thumbv7em-none-eabihf (Cortex-M7) cross build, the board
    /// images and the processor-in-the-loop run.
    #[arg(long)]
    no_cross: bool,
}

/// This xtask again, for a subcommand run as a step.
fn xtask(args: &[&str]) -> Result<Command, Failure> {
    let exe = std::env::current_exe().map_err(|e| Failure::Failed(format!("cannot find this xtask binary: {e}")))?;
    let mut cmd = Command::new(exe);
    cmd.args(args);
    Ok(cmd)
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn step(name: &str, mut cmd: Command) -> Result<(), Failure> {
    eprintln!("==> {name}");
    let start = std::time::Instant::now();
    let status = cmd
        .status()
        .map_err(|e| Failure::Failed(format!("{name}: cannot start: {e}")))?;
    if !status.success() {
        return Err(Failure::Failed(format!("{name} failed ({status})")));
    }
    eprintln!("    {name}: ok in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

/// Installs a rustup component when its cargo subcommand is missing.
fn ensure_component(subcommand: &str, component: &str) -> Result<(), Failure> {
    let present = cargo()
        .args([subcommand, "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if present {
        return Ok(());
    }
    eprintln!("==> installing {component} (cargo {subcommand} is missing)");
    let status = Command::new("rustup")
        .args(["component", "add", component])
        .status()
        .map_err(|e| Failure::Failed(format!("cargo {subcommand} is missing and rustup cannot run: {e}")))?;
    if !status.success() {
        return Err(Failure::Failed(format!(
            "cargo {subcommand} is missing; `rustup component add {component}` failed"
        )));
    }
    Ok(())
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    if !args.no_lint {
        ensure_component("fmt", "rustfmt")?;
        ensure_component("clippy", "clippy")?;
        let mut fmt = cargo();
        fmt.args(["fmt", "--all", "--check"]);
        step("rustfmt --check", fmt)?;
        let mut clippy = cargo();
        clippy.args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--quiet",
            "--",
            "-D",
            "warnings",
        ]);
        step("clippy -D warnings", clippy)?;
        // the bootstrap build, without the generated solvers: what
        // `cargo run -p xtask --no-default-features -- gen` compiles when a
        // runtime change has broken the committed modules
        let mut bootstrap = cargo();
        bootstrap.args([
            "clippy",
            "--package",
            "xtask",
            "--no-default-features",
            "--quiet",
            "--",
            "-D",
            "warnings",
        ]);
        step("clippy -p xtask --no-default-features (bootstrap)", bootstrap)?;
    }
    eprintln!("==> cargo xtask gen --check");
    crate::generate::run(&crate::generate::Args::check_all())?;
    // the C interface: libsocp_capi.a, a C program against the generated
    // headers, its solves against the Rust API's, on the host, from Python
    // and (unless --no-cross) freestanding on the emulated Cortex-M7 (about
    // 2 min on a fresh clone: two release builds of the library)
    let capi = if args.no_cross {
        xtask(&["capi", "--host-only"])?
    } else {
        xtask(&["capi"])?
    };
    step(
        "cargo xtask capi (the solvers from C and Python, host and Cortex-M7)",
        capi,
    )?;
    if !args.no_cross {
        crate::cross::check()?;
        step("cargo xtask firmware (every board image)", xtask(&["firmware"])?)?;
        // Case B's whole landing with the guidance on the emulated
        // Cortex-M7 and the plant here, over the board link, checked bit for
        // bit against the host-only landing (about 35 s), and once more
        // against the same controller as if the simulation board had
        // restarted after the touchdown (about 40 s), then again with a
        // bit flipped in 1 % of the frames each way, which must still land
        // within 0.5 m and 0.5 m/s (about 40 s; tests/remote.rs covers the
        // same path in-process, and a controller reset mid-flight), profiled
        // on the way (the profile fails the step if no sample arrives); then
        // with the controller hung once mid-solve, which its watchdog must
        // reset and the flight survive (about 35 s: the hung core is
        // emulated at full speed and parks asleep until the reset), and in
        // a whole flight's launch (case E, about 50 s), where the rebooted
        // controller resumes the launch and then flies the landing.
        step(
            "cargo xtask pil landing_n150 --flights 2 (closed loop, QEMU; then a restarted plant flies again)",
            xtask(&["pil", "landing_n150", "--flights", "2"])?,
        )?;
        step(
            "cargo xtask pil landing_n150 --corrupt 0.01 --profile (1 % of the frames hit)",
            xtask(&["pil", "landing_n150", "--corrupt", "0.01", "--seed", "1", "--profile"])?,
        )?;
        step(
            "cargo xtask pil landing_n150 --hang-at 1500 (the watchdog resets the controller mid-flight)",
            xtask(&["pil", "landing_n150", "--hang-at", "1500"])?,
        )?;
        step(
            "cargo xtask pil landing_n150 --case e --hang-at 1200 (the same in a whole flight's launch)",
            xtask(&["pil", "landing_n150", "--case", "e", "--hang-at", "1200"])?,
        )?;
    }
    let mut test = cargo();
    test.args(["test", "--workspace", "--quiet"]);
    step("cargo test --workspace", test)?;
    eprintln!("all checks passed");
    Ok(())
}
