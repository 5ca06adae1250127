//! `cargo xtask firmware`: the board images, built for the Cortex-M7
//! (release, fat LTO, `-C target-cpu=cortex-m7`), written as ELF and Intel
//! HEX to `target/cross/firmware/`, with their flash and RAM use.
//!
//! Images: `qemu-controller` (`firmware/qemu-controller`), the emulated
//! controller for QEMU's `mps2-an500` that `cargo xtask pil` runs, and its
//! f32 twin `qemu-controller-f32` (the same crate's second binary, the
//! landing solver of `spec/landing_f32_n150.toml`), and
//! `teensy-controller` (`firmware/teensy-controller`), the Teensy 4.1
//! controller board for landings, `teensy-flight` (the same crate's
//! second binary), the controller for whole flights with the landing and
//! launch solvers in one shared region, and `teensy-controller-f32` (its
//! third), the landing controller over the f32 solver, all three measured
//! against issue 5's budget (≤ 512 KiB flash, ≤ 384 KiB RAM, no heap), and
//! `teensy-simulator` (`firmware/teensy-simulator`), the simulation board.
//! Each image's stack gets a static bound from its ELF
//! ([`stack_bound`]), printed with its deepest chain of calls.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::Failure;
use crate::cross::{self, Sizes, Toolchain};
use crate::stack_bound;

/// Arguments of `cargo xtask firmware`.
#[derive(clap::Args)]
pub struct Args {}

/// The crate directory of the QEMU controller, under `firmware/`.
const QEMU_CONTROLLER: &str = "qemu-controller";
/// The f32 binary of [`QEMU_CONTROLLER`]: the landing solver of
/// `spec/landing_f32_n150.toml` (landings only).
const QEMU_CONTROLLER_F32: &str = "qemu-controller-f32";
/// The specs whose solver a controller image can fly: the guidance's
/// landing solver (`qemu-controller`) and its f32 twin
/// (`qemu-controller-f32`, landings only).
pub(crate) const PIL_SPECS: [&str; 2] = ["landing_n150", F32_SPEC];
/// The f32 landing spec.
pub(crate) const F32_SPEC: &str = "landing_f32_n150";

const OBJCOPY: &str = "arm-none-eabi-objcopy";
/// RAM the QEMU controller's link script gives `.data`, `.bss` and the
/// stack (mps2-an500's SSRAM2/3; `firmware/qemu-controller/memory.x`).
const QEMU_RAM: u64 = 4 << 20;
/// The crate directory of the Teensy 4.1 controller, under `firmware/`.
const TEENSY_CONTROLLER: &str = "teensy-controller";
/// The whole-flight binary of [`TEENSY_CONTROLLER`].
const TEENSY_FLIGHT: &str = "teensy-flight";
/// The f32 landing binary of [`TEENSY_CONTROLLER`].
const TEENSY_CONTROLLER_F32: &str = "teensy-controller-f32";
/// The crate directory of the Teensy 4.1 simulation board, under `firmware/`.
const TEENSY_SIMULATOR: &str = "teensy-simulator";
/// The stack the Teensy controller images reserve, bytes
/// (`firmware/teensy-controller/build.rs`): [`build_teensy_controller`]
/// and [`build_teensy_flight`] check the images against it, `cargo xtask
/// pil` the emulated controller's measured peak.
pub const CONTROLLER_STACK: u64 = 64 << 10;
/// The stack `teensy-controller-f32` reserves, bytes
/// (`firmware/teensy-controller/build.rs`): [`build_teensy_controller_f32`]
/// checks the image's static bound against it. Not `cargo xtask pil`'s
/// measure: the emulated f32 controller's frames are its own (38 420 bytes
/// at its peak, 13 KB of them building the server of every case at boot,
/// which this image does not), so `pil` holds it to [`CONTROLLER_STACK`].
pub const CONTROLLER_F32_STACK: u64 = 45_032;
/// Issue 5's budget for the controller image: flash and RAM, bytes.
const BUDGET_FLASH: u64 = 512 << 10;
/// See [`BUDGET_FLASH`].
const BUDGET_RAM: u64 = 384 << 10;

/// A built image.
pub struct Image {
    /// Its name (the crate's).
    pub name: &'static str,
    /// The ELF (what QEMU's `-kernel` loads).
    pub elf: PathBuf,
    /// The Intel HEX of the same image.
    pub hex: PathBuf,
    /// Section sizes.
    pub sizes: Sizes,
    /// `size_of` the landing and the launch solver on the target.
    pub solvers: [u32; 2],
    /// The spec of the landing solver (`landing_n150`, or the f32 image's
    /// `landing_f32_n150`).
    pub landing: &'static str,
    /// Whether the two solvers share one region (the larger one's size).
    pub shared: bool,
    /// Bytes of RAM the image leaves to (or reserves for) the stack.
    pub stack: u64,
    /// Whether [`stack`](Self::stack) is a reserved section counted in the
    /// RAM use (a real board), rather than what the RAM leaves over.
    pub stack_reserved: bool,
    /// Whether the image is measured against the controller's budget.
    pub budgeted: bool,
    /// The static bound on its stack ([`stack_bound`]), or why there is
    /// none (recursion).
    pub bound: Result<stack_bound::Bound, String>,
}

impl Image {
    /// The size lines `cargo xtask firmware` prints.
    pub fn describe(&self) -> Vec<String> {
        let s = self.sizes;
        let root = cross::workspace_root();
        let rel = |p: &Path| p.strip_prefix(&root).unwrap_or(p).display().to_string();
        let solvers = match self.solvers {
            [0, 0] => "no solver".to_owned(),
            [landing, 0] => format!("solver {} {landing}", self.landing),
            [landing, launch] if self.shared => {
                format!(
                    "solvers {} {landing} and launch_n150 {launch} in one shared region of {}",
                    self.landing,
                    landing.max(launch)
                )
            }
            [landing, launch] => format!("solvers {} {landing} + launch_n150 {launch}", self.landing),
        };
        let mut lines = vec![format!(
            "image {}: flash {} bytes (.text {}, .rodata {}, .data {}); static RAM {} bytes (.data {}, .bss {}; \
             {solvers}); stack {} bytes{}",
            self.name,
            s.flash(),
            s.text,
            s.rodata,
            s.data,
            self.ram(),
            s.data,
            s.bss,
            self.stack,
            if self.stack_reserved {
                " (counted in the RAM)"
            } else {
                " left"
            },
        )];
        if self.budgeted {
            let verdict = |ok: bool| if ok { "met" } else { "MISSED" };
            lines.push(format!(
                "  budget: flash {:.1} KiB of 512 KiB ({}), RAM {:.1} KiB of 384 KiB ({}), no heap",
                s.flash() as f64 / 1024.0,
                verdict(s.flash() <= BUDGET_FLASH),
                self.ram() as f64 / 1024.0,
                verdict(self.ram() <= BUDGET_RAM),
            ));
        }
        let reserved = self.stack_reserved.then_some(self.stack);
        match &self.bound {
            Ok(b) => {
                lines.push(format!("  {}", b.describe(reserved)));
                lines.push(format!("    {}", b.chain_line()));
            }
            Err(why) => lines.push(format!(
                "  stack bound (static, from the ELF's call graph): none, {why}"
            )),
        }
        lines.push(format!("  ELF {}", rel(&self.elf)));
        lines.push(format!("  HEX {}", rel(&self.hex)));
        lines
    }

    /// RAM used: `.data + .bss`, and the stack when it is reserved.
    pub fn ram(&self) -> u64 {
        self.sizes.ram() + if self.stack_reserved { self.stack } else { 0 }
    }
}

/// Builds the QEMU controller image (`firmware/qemu-controller`) with
/// toolchain `tc`, and writes its ELF and HEX to `target/cross/firmware/`.
pub fn build_qemu_controller(tc: Toolchain) -> Result<Image, Failure> {
    let mut image = build_image(tc, QEMU_CONTROLLER)?;
    image.stack = QEMU_RAM.saturating_sub(image.sizes.ram());
    Ok(image)
}

/// Builds the QEMU controller's f32 image (`qemu-controller-f32`, the
/// second binary of `firmware/qemu-controller`: landings with the solver
/// of `spec/landing_f32_n150.toml`).
pub fn build_qemu_controller_f32(tc: Toolchain) -> Result<Image, Failure> {
    cargo_build(tc, QEMU_CONTROLLER)?;
    let mut image = package(QEMU_CONTROLLER_F32)?;
    image.stack = QEMU_RAM.saturating_sub(image.sizes.ram());
    image.landing = F32_SPEC;
    Ok(image)
}

/// Builds the Teensy 4.1 controller image (`firmware/teensy-controller`).
pub fn build_teensy_controller(tc: Toolchain) -> Result<Image, Failure> {
    teensy_controller_binary(tc, TEENSY_CONTROLLER, CONTROLLER_STACK, "CONTROLLER_STACK")
}

/// Builds the Teensy 4.1 f32 landing controller image
/// (`teensy-controller-f32`, the third binary of
/// `firmware/teensy-controller`: landings with the solver of
/// `spec/landing_f32_n150.toml`).
pub fn build_teensy_controller_f32(tc: Toolchain) -> Result<Image, Failure> {
    let mut image = teensy_controller_binary(tc, TEENSY_CONTROLLER_F32, CONTROLLER_F32_STACK, "CONTROLLER_F32_STACK")?;
    image.landing = F32_SPEC;
    Ok(image)
}

/// Builds the Teensy 4.1 whole-flight controller image (`teensy-flight`,
/// the second binary of `firmware/teensy-controller`).
pub fn build_teensy_flight(tc: Toolchain) -> Result<Image, Failure> {
    let mut image = teensy_controller_binary(tc, TEENSY_FLIGHT, CONTROLLER_STACK, "CONTROLLER_STACK")?;
    image.shared = true;
    Ok(image)
}

/// The binary `bin` of `firmware/teensy-controller`, built and packaged,
/// its stack reserved from the ELF and checked against `reserved` (xtask's
/// constant `constant`, [`controller_stack`]), measured against issue 5's
/// budget.
fn teensy_controller_binary(tc: Toolchain, bin: &'static str, reserved: u64, constant: &str) -> Result<Image, Failure> {
    cargo_build(tc, TEENSY_CONTROLLER)?;
    let mut image = package(bin)?;
    reserve_stack(&mut image)?;
    controller_stack(&image, reserved, constant)?;
    image.budgeted = true;
    Ok(image)
}

/// Builds the Teensy 4.1 simulation board's image (`firmware/teensy-simulator`).
pub fn build_teensy_simulator(tc: Toolchain) -> Result<Image, Failure> {
    let mut image = build_image(tc, TEENSY_SIMULATOR)?;
    reserve_stack(&mut image)?;
    Ok(image)
}

/// A Teensy image's stack is its own section (`.stack`, uninitialised, so
/// in the `.bss` sum): counted apart, and in the RAM once.
fn reserve_stack(image: &mut Image) -> Result<(), Failure> {
    let stack = cross::section_size(&image.elf, ".stack")?;
    image.sizes.bss = image.sizes.bss.saturating_sub(stack);
    image.stack = stack;
    image.stack_reserved = true;
    Ok(())
}

/// A Teensy controller image reserves `reserved` bytes of stack (xtask's
/// constant `constant`, [`CONTROLLER_STACK`] or [`CONTROLLER_F32_STACK`]),
/// and its static stack bound must fit in it ([`bound_fits`]).
fn controller_stack(image: &Image, reserved: u64, constant: &str) -> Result<(), Failure> {
    if image.stack != reserved {
        return Err(Failure::Failed(format!(
            "{} reserves {} bytes of stack, but xtask's {constant} (xtask/src/firmware.rs) says {reserved}: \
             change the two together (firmware/teensy-controller/build.rs)",
            image.name, image.stack
        )));
    }
    bound_fits(image.name, image.stack, &image.bound).map_err(Failure::Failed)
}

/// A controller that flies on a board nobody watches must not be able to
/// outgrow its stack: an image whose static bound ([`stack_bound`]) is
/// over its reservation is an error, naming the deepest chain. An image
/// without a bound (recursion, an unreadable listing) passes with the
/// reason printed beside its sizes; the emulated controller's peak is
/// checked by `cargo xtask pil` instead.
fn bound_fits(name: &str, reserved: u64, bound: &Result<stack_bound::Bound, String>) -> Result<(), String> {
    match bound {
        Ok(b) if b.bytes > reserved => Err(format!(
            "{name}: its stack can grow to {} bytes (the static bound from its call graph), over the {reserved} it \
             reserves; {}; cut the frames on that chain or raise the reservation (firmware/teensy-controller/build.rs \
             and its constant in xtask/src/firmware.rs, together)",
            b.bytes,
            b.chain_line()
        )),
        _ => Ok(()),
    }
}

/// Builds the image of the board crate `firmware/<name>` and writes its
/// ELF and HEX to `target/cross/firmware/`.
fn build_image(tc: Toolchain, name: &'static str) -> Result<Image, Failure> {
    cargo_build(tc, name)?;
    package(name)
}

/// Builds the board crate `firmware/<name>` (all its binaries).
fn cargo_build(tc: Toolchain, name: &str) -> Result<(), Failure> {
    let what = format!("build of firmware/{name} for {}", cross::TARGET);
    let manifest = cross::workspace_root().join("firmware").join(name).join("Cargo.toml");
    let mut cmd = cross::cargo_build(tc, "release");
    cmd.arg("--manifest-path").arg(&manifest);
    let out = cross::output(&what, &mut cmd)?;
    if !out.status.success() {
        return Err(cross::failed(&what, &out));
    }
    Ok(())
}

/// Writes the built binary `name`'s ELF and HEX to `target/cross/firmware/`
/// and reads its sizes.
fn package(name: &'static str) -> Result<Image, Failure> {
    let built = cross::cross_dir().join(cross::TARGET).join("release").join(name);
    let dir = cross::cross_dir().join("firmware");
    let elf = dir.join(format!("{name}.elf"));
    let hex = dir.join(format!("{name}.hex"));
    std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::copy(&built, &elf))
        .map_err(|e| Failure::Failed(format!("cannot copy {} to {}: {e}", built.display(), elf.display())))?;
    ensure_objcopy()?;
    let what = format!("{OBJCOPY} -O ihex {}", elf.display());
    let out = cross::output(&what, Command::new(OBJCOPY).args(["-O", "ihex"]).arg(&elf).arg(&hex))?;
    if !out.status.success() {
        return Err(cross::failed(&what, &out));
    }
    let sizes = cross::sections(&elf)?;
    // The controllers say how big their solvers are; the simulation board
    // has none (and no such symbol).
    let words = cross::symbol_words(&elf, "CONTROLLER_SIZES", 2).unwrap_or_default();
    let solvers = [words.first().copied().unwrap_or(0), words.get(1).copied().unwrap_or(0)];
    let bound = stack_bound::bound(&elf)?;
    Ok(Image {
        name,
        elf,
        hex,
        sizes,
        solvers,
        landing: "landing_n150",
        shared: false,
        stack: 0,
        stack_reserved: false,
        budgeted: false,
        bound,
    })
}

/// Installs binutils-arm-none-eabi when `arm-none-eabi-objcopy` is missing
/// (the rustup path of [`cross::ensure_toolchain`] does not install it).
fn ensure_objcopy() -> Result<(), Failure> {
    if Command::new(OBJCOPY)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        return Ok(());
    }
    cross::apt_install(&["binutils-arm-none-eabi"], &format!("{OBJCOPY} (Intel HEX images)"))
}

/// Runs the command.
pub fn run(_args: &Args) -> Result<(), Failure> {
    eprintln!("==> firmware images for {} ({})", cross::TARGET, cross::CPU);
    let start = Instant::now();
    let tc = cross::ensure_toolchain()?;
    let images = [
        build_qemu_controller(tc)?,
        build_qemu_controller_f32(tc)?,
        build_teensy_controller(tc)?,
        build_teensy_flight(tc)?,
        build_teensy_controller_f32(tc)?,
        build_teensy_simulator(tc)?,
    ];
    for image in images {
        for line in image.describe() {
            println!("{line}");
        }
    }
    eprintln!("    built in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bound(bytes: u64) -> Result<stack_bound::Bound, String> {
        Ok(stack_bound::Bound {
            bytes,
            chain: vec![("main".into(), 16), ("solve".into(), bytes - 16)],
            handler: None,
            indirect: false,
        })
    }

    #[test]
    fn a_bound_within_the_reservation_passes() {
        assert_eq!(bound_fits("teensy-controller", 65_536, &bound(65_536)), Ok(()));
    }

    #[test]
    fn a_bound_over_the_reservation_names_the_image_and_its_chain() {
        let err = bound_fits("teensy-flight", 65_536, &bound(65_537)).unwrap_err();
        assert!(
            err.starts_with("teensy-flight: its stack can grow to 65537 bytes"),
            "{err}"
        );
        assert!(err.contains("over the 65536 it reserves"), "{err}");
        assert!(err.contains("solve"), "{err}");
    }

    #[test]
    fn an_image_without_a_bound_passes() {
        assert_eq!(bound_fits("teensy-controller", 1, &Err("recursion".into())), Ok(()));
    }
}
