//! `cargo xtask`: the project's one entry point (matklad's cargo-xtask).
//!
//! Exit status: 0 on success, 1 when a command ran but its result is a
//! failure (a problem that did not solve, a failing check), 2 on bad input
//! (a spec, parameter or argument mistake, with a message saying what to
//! change).

#[cfg(feature = "solvers")]
mod bench;
#[cfg(feature = "solvers")]
mod capi;
mod cross;
mod firmware;
mod flash;
mod generate;
#[cfg(feature = "solvers")]
mod pil;
#[cfg(feature = "solvers")]
mod profile;
mod report;
#[cfg(feature = "solvers")]
mod sim;
mod solve;
mod stack_bound;
mod test;
#[cfg(feature = "solvers")]
mod verify;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Rocket-guidance SOCP generator: specs in, solvers and results out.
#[derive(Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate the no_std solver module of each spec into
    /// `generated-solver/src/<name>/` (all of `spec/*.toml` by default).
    ///
    /// Prints the KKT size, nnz(L), flops per factorisation, the unroll
    /// strategy, the generated lines and the generation time. With
    /// `--check`, writes nothing and fails when a committed module is stale.
    Gen(generate::Args),
    /// Time the generated solver against clarabel: alternately, in one
    /// process, on the same draws, at the same tolerance (1e-8).
    ///
    /// Prints the median and the 10th–90th percentile of each solver's solve
    /// time and iterations, the median time per iteration (which compares
    /// specs of different N apart from their iteration counts), and as its
    /// last line `speedup vs clarabel: X.Xx`.
    #[cfg(feature = "solvers")]
    Bench(bench::Args),
    /// Check a generated solver against clarabel on seeded parameter draws.
    ///
    /// Draws around the spec's defaults (mild, strong, badly scaled and
    /// near-default perturbations, so feasible and infeasible problems
    /// both occur), solves each with the generated solver and with
    /// clarabel, and ends with `agreement: K/N statuses, max objective rel
    /// diff X, max residual R`. Exit status 1 if any status disagrees.
    #[cfg(feature = "solvers")]
    Verify(verify::Args),
    /// Build a spec's conic problem for given parameters and solve it.
    ///
    /// Parameter values start from the spec's defaults, then `--params`
    /// files, then `--param` arguments, in that order. Prints status,
    /// iterations, objective, solve time and the spec's outputs.
    Solve(solve::Args),
    /// What a spec's generated solver costs: host compile time, and on the
    /// Cortex-M7 the flash and RAM of a probe binary linking it (against a
    /// baseline without a solver) and whether any panic path survives.
    ///
    /// For landing_n150, the guidance's solver, also the board images
    /// against the controller's budget and the real-time budget from a
    /// processor-in-the-loop flight of case B (`cargo xtask pil`).
    Report(report::Args),
    /// Fly one of the thesis's cases in closed loop: the plant (point mass,
    /// drag and lift) guided by MPC over the generated solver or clarabel.
    ///
    /// Writes `trajectory.csv`, `solves.csv`, `summary.json`, `summary.md`
    /// (beside the thesis's published final states) and the plots
    /// `path.svg` (path with thrust vectors) and `states.svg` to `--out`.
    #[cfg(feature = "solvers")]
    Sim(sim::Args),
    /// Monte Carlo landings (thesis tables 5.12–5.15): MC1 (Falcon 9,
    /// Earth) and MC2 (Dummy Rocket, Mars), parallel over cores, seeded,
    /// shardable (`--shard I/N`, then `mc merge DIR…`).
    ///
    /// Each run is also classified landable or not by the open-loop
    /// free-final-time optimum from its initial state. Writes `runs.csv`,
    /// `summary.md`, `summary.json` and `scatter.svg` (initial conditions
    /// coloured by outcome).
    #[cfg(feature = "solvers")]
    Mc(sim::mc::Args),
    /// Build the board images for the Cortex-M7 (release, LTO,
    /// `-C target-cpu=cortex-m7`): ELF and Intel HEX in
    /// `target/cross/firmware/`, with each image's flash and RAM use.
    ///
    /// Images: `qemu-controller`, the emulated controller for QEMU's
    /// mps2-an500 that `cargo xtask pil` runs; `teensy-controller`, the
    /// Teensy 4.1 controller board, against its budget (512 KiB flash,
    /// 384 KiB RAM); `teensy-flight`, the same board for whole flights;
    /// `teensy-simulator`, the simulation board.
    ///
    /// Each image's stack also gets a static bound: every function's frame
    /// from its prologue, the deepest chain of calls from the reset
    /// handler (an indirect call reaching any function whose address the
    /// image holds) and the deepest exception handler on top, printed with
    /// that chain; "none" when recursion leaves no bound.
    Firmware(firmware::Args),
    /// Build a Teensy 4.1 image and load it with `teensy_loader_cli
    /// --mcu=imxrt1062 -w -v`.
    ///
    /// With `--dry-run`, or without the loader or a board on the USB bus,
    /// it prints the command it would run and how to install the loader
    /// (`apt-get install teensy-loader-cli`).
    Flash(flash::Args),
    /// Processor in the loop: the case flown to touchdown with its
    /// guidance on the emulated Cortex-M7 (QEMU mps2-an500, `-icount
    /// shift=0`) and the plant here, over the board link on QEMU's serial
    /// port; installs qemu-system-arm when missing.
    ///
    /// Then flies the same case host-only and prints both touchdowns side
    /// by side, whether they agree bit for bit, the instructions of every
    /// solve and guidance step with the time they mean at 600 MHz (an
    /// estimate, CPI 1), the real-time budget against the guidance period,
    /// both ends' link counters and the controller's stack high-water mark
    /// (its stack painted at boot, the peak in its heartbeats). `--corrupt
    /// P` flips bits in a fraction P of the frames each way. Exit status 1
    /// when the fault-free landing is not bit-identical (with `--corrupt`:
    /// when it does not land within 0.5 m, 0.5 m/s), the worst solve is
    /// over `--budget-ms`, or the stack peak is over the 64 KiB the Teensy
    /// controller images reserve or over the image's static bound (`cargo
    /// xtask firmware` prints it: a peak above it means the bound's reading
    /// of the ELF is wrong).
    #[cfg(feature = "solvers")]
    Pil(pil::Args),
    /// The solvers from C and Python: build `libsocp_capi.a` and `.so`
    /// (every spec's `extern "C"` functions, declared by
    /// `generated-solver/include/<spec>.h`), compile a C program against the
    /// headers and run it on the host and on the emulated Cortex-M7, run the
    /// same solves from Python (`generated-solver/python/`, ctypes), and
    /// check every line against the Rust API's, bit for bit. Exit status 1
    /// when any line differs or a misuse check fails.
    #[cfg(feature = "solvers")]
    Capi(capi::Args),
    /// Run every check CI runs: rustfmt, clippy (warnings are errors), the
    /// generated code's freshness, the C interface from C, the Cortex-M7
    /// cross build, every board image, processor-in-the-loop flights on
    /// QEMU and all tests.
    Test(test::Args),
}

/// How a command failed.
pub enum Failure {
    /// A user mistake: printed as given, exit status 2.
    Input(codegen::diag::Diagnostic),
    /// The command ran and its outcome is a failure: exit status 1.
    Failed(String),
}

impl From<codegen::diag::Diagnostic> for Failure {
    fn from(d: codegen::diag::Diagnostic) -> Self {
        Self::Input(d)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Generated solvers are fixed-size structs (several MB for N = 1000)
    // built on the stack before they are boxed: run on a thread with room.
    let worker = std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(move || dispatch(cli));
    match worker.map(|w| w.join()) {
        Ok(Ok(code)) => code,
        _ => ExitCode::from(101),
    }
}

fn dispatch(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Gen(args) => generate::run(&args),
        #[cfg(feature = "solvers")]
        Command::Bench(args) => bench::run(&args),
        #[cfg(feature = "solvers")]
        Command::Verify(args) => verify::run(&args),
        Command::Solve(args) => solve::run(&args),
        #[cfg(feature = "solvers")]
        Command::Sim(args) => sim::run(&args),
        #[cfg(feature = "solvers")]
        Command::Mc(args) => sim::mc::run(&args),
        Command::Report(args) => report::run(&args),
        Command::Test(args) => test::run(&args),
        Command::Firmware(args) => firmware::run(&args),
        Command::Flash(args) => flash::run(&args),
        #[cfg(feature = "solvers")]
        Command::Pil(args) => pil::run(&args),
        #[cfg(feature = "solvers")]
        Command::Capi(args) => capi::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(d)) => {
            eprint!("{d}");
            ExitCode::from(2)
        }
        Err(Failure::Failed(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
    }
}
