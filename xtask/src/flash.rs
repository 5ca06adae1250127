//! `cargo xtask flash controller|flight|controller-f32|simulator [--dry-run]`: builds a Teensy
//! 4.1 image (as `cargo xtask firmware` does) and loads its Intel HEX with
//! PJRC's `teensy_loader_cli --mcu=imxrt1062 -w -v` (Debian package
//! `teensy-loader-cli`).
//!
//! Without `--dry-run` it flashes only when a Teensy is on the USB bus (the
//! loader would otherwise wait for one forever); otherwise, and without the
//! loader, it says what it would run and how to get the loader.

use std::path::Path;
use std::process::Command;

use crate::Failure;
use crate::cross;
use crate::firmware;

/// Arguments of `cargo xtask flash`.
#[derive(clap::Args)]
pub struct Args {
    /// The board to flash.
    #[arg(value_enum)]
    board: Board,
    /// Build the image and print the loader command without running it.
    #[arg(long)]
    dry_run: bool,
}

/// A Teensy 4.1 board of the test bench (thesis §4.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Board {
    /// The controller: MPC guidance over the generated landing solver.
    Controller,
    /// The controller for whole flights: launch and landing, both
    /// generated solvers sharing one region of RAM (`teensy-flight`).
    Flight,
    /// The landing controller over the f32 landing solver
    /// (`teensy-controller-f32`, within 384 KiB of RAM).
    ControllerF32,
    /// The simulation board: the plant in real time.
    Simulator,
}

/// PJRC's command-line loader.
const LOADER: &str = "teensy_loader_cli";
/// USB vendor:product of a Teensy: PJRC's HalfKay bootloader and the
/// Teensyduino serial, RawHID and other interfaces share vendor 0x16c0.
const PJRC_VENDOR: &str = "16c0";

/// The loader's arguments for `hex`.
fn loader_args(hex: &Path) -> Vec<String> {
    vec![
        "--mcu=imxrt1062".into(),
        "-w".into(),
        "-v".into(),
        hex.display().to_string(),
    ]
}

/// Whether the loader is on the PATH.
fn loader_present() -> bool {
    Command::new(LOADER).arg("--list-mcus").output().is_ok()
}

/// Whether a PJRC device is on the USB bus (from sysfs; false where there
/// is no sysfs).
fn teensy_attached() -> bool {
    let Ok(entries) = std::fs::read_dir("/sys/bus/usb/devices") else {
        return false;
    };
    entries.flatten().any(|e| {
        std::fs::read_to_string(e.path().join("idVendor")).is_ok_and(|v| v.trim().eq_ignore_ascii_case(PJRC_VENDOR))
    })
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    let tc = cross::ensure_toolchain()?;
    let image = match args.board {
        Board::Controller => firmware::build_teensy_controller(tc)?,
        Board::Flight => firmware::build_teensy_flight(tc)?,
        Board::ControllerF32 => firmware::build_teensy_controller_f32(tc)?,
        Board::Simulator => firmware::build_teensy_simulator(tc)?,
    };
    for line in image.describe() {
        println!("{line}");
    }
    let cmdline = format!("{LOADER} {}", loader_args(&image.hex).join(" "));
    let install = "install it with `apt-get install teensy-loader-cli` (Debian) or build it from \
                   https://github.com/PaulStoffregen/teensy_loader_cli";
    if args.dry_run {
        println!("dry run: would run `{cmdline}`");
        if !loader_present() {
            println!("{LOADER} is not installed: {install}");
        }
        return Ok(());
    }
    if !loader_present() {
        return Err(Failure::Failed(format!(
            "{LOADER} is not installed: {install}; then run `{cmdline}` (or this command again)"
        )));
    }
    if !teensy_attached() {
        return Err(Failure::Failed(format!(
            "no Teensy on the USB bus (no device of vendor {PJRC_VENDOR}): connect the board, then run \
             `{cmdline}` and press its program button when the loader waits"
        )));
    }
    println!("running `{cmdline}` (press the board's program button if it waits)");
    let status = Command::new(LOADER)
        .args(loader_args(&image.hex))
        .status()
        .map_err(|e| Failure::Failed(format!("cannot start {LOADER}: {e}")))?;
    if status.success() {
        Ok(())
    } else {
        Err(Failure::Failed(format!("`{cmdline}` failed ({status})")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_loader_gets_the_mcu_wait_verbose_and_the_hex() {
        let args = loader_args(Path::new("target/cross/firmware/teensy-controller.hex"));
        assert_eq!(
            args,
            [
                "--mcu=imxrt1062",
                "-w",
                "-v",
                "target/cross/firmware/teensy-controller.hex"
            ]
        );
    }
}
