//! `cargo xtask`: the project's one entry point (matklad's cargo-xtask).
//!
//! Exit status: 0 on success, 1 when a command ran but its result is a
//! failure (a problem that did not solve, a failing check), 2 on bad input
//! (a spec, parameter or argument mistake, with a message saying what to
//! change).

mod solve;
mod test;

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
    /// Build a spec's conic problem for given parameters and solve it.
    ///
    /// Parameter values start from the spec's defaults, then `--params`
    /// files, then `--param` arguments, in that order. Prints status,
    /// iterations, objective, solve time and the spec's outputs.
    Solve(solve::Args),
    /// Run every check CI runs: rustfmt, clippy (warnings are errors) and
    /// all tests.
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
    let result = match cli.command {
        Command::Solve(args) => solve::run(&args),
        Command::Test(args) => test::run(&args),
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
