//! Cross-compilation for the Teensy 4.1's Cortex-M7: `thumbv7em-none-eabihf`
//! with `-C target-cpu=cortex-m7` (hardware f64), release builds only.
//!
//! Two toolchains can do it (DESIGN.md, "Toolchain facts"); xtask picks:
//! - rustup's, when `rustup target list --installed` lists the target: the
//!   ordinary `cargo build --target`, with the prebuilt `core`;
//! - otherwise Debian's Rust (`rustc-web cargo-web rust-web-src`) and `lld`:
//!   `/usr/bin/cargo` with `RUSTC_BOOTSTRAP=1 -Zbuild-std=core`, linked by
//!   `ld.lld`. [`ensure_toolchain`] installs the packages with apt-get when
//!   they are missing (a fresh CI machine has none of them).
//!
//! Everything builds into `target/cross`, so the host build is never
//! invalidated. The size probe (`firmware/probe`, a binary outside the
//! workspace) links one generated solver module; [`measure`] reads its ELF.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

use object::{Object, ObjectSection, ObjectSymbol, SectionFlags, SectionKind};

use crate::Failure;

/// The target triple.
pub const TARGET: &str = "thumbv7em-none-eabihf";
/// The `-C target-cpu`.
pub const CPU: &str = "cortex-m7";
/// Debian packages of the cross toolchain (`ld.lld` and the ELF tools too).
const DEBIAN_PACKAGES: [&str; 5] = [
    "rustc-web",
    "cargo-web",
    "rust-web-src",
    "lld",
    "binutils-arm-none-eabi",
];
const DEBIAN_CARGO: &str = "/usr/bin/cargo";
const DEBIAN_RUSTC: &str = "/usr/bin/rustc";
const DEBIAN_CORE_SRC: &str = "/usr/lib/rustlib/src/rust/library/core/Cargo.toml";
/// The workspace's `rust-version`.
const MIN_RUST: (u32, u32) = (1, 89);
pub(crate) const OBJDUMP: &str = "arm-none-eabi-objdump";
/// The probe's spec that links no solver: the baseline.
pub const BASELINE: &str = "none";

/// Which toolchain cross-compiles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Toolchain {
    /// rustup's cargo, the target's `core` installed by rustup.
    Rustup,
    /// Debian's `/usr/bin/cargo`, `core` built from `rust-web-src`.
    Debian,
}

impl Toolchain {
    /// Short name, for JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rustup => "rustup",
            Self::Debian => "debian",
        }
    }

    /// One line saying how it builds.
    pub fn describe(self) -> String {
        match self {
            Self::Rustup => format!("rustup cargo, {TARGET} installed"),
            Self::Debian => format!("Debian {DEBIAN_CARGO} + {DEBIAN_RUSTC}, -Zbuild-std=core, ld.lld"),
        }
    }
}

/// The workspace root (xtask lives one level below it).
pub fn workspace_root() -> PathBuf {
    let xtask = Path::new(env!("CARGO_MANIFEST_DIR"));
    xtask.parent().unwrap_or(xtask).to_path_buf()
}

/// `target/cross`: every cross build goes there.
pub fn cross_dir() -> PathBuf {
    workspace_root().join("target").join("cross")
}

/// Picks the toolchain, installing Debian's packages when neither is there.
pub fn ensure_toolchain() -> Result<Toolchain, Failure> {
    if rustup_has_target() {
        eprintln!("    cross toolchain: {}", Toolchain::Rustup.describe());
        return Ok(Toolchain::Rustup);
    }
    let missing: Vec<&str> = DEBIAN_PACKAGES.into_iter().filter(|p| !dpkg_installed(p)).collect();
    if !missing.is_empty() {
        apt_install(&missing, &format!("the {TARGET} build")).map_err(|_| toolchain_install_failed(&missing))?;
    }
    let version = match check_debian() {
        Ok(v) => v,
        // Installed but too old (an install from a stale package index takes
        // bookworm's 1.85 rather than bookworm-security's newer rustc-web):
        // upgrade from a fresh index once, then check again.
        Err(Failure::Failed(first)) if dpkg_installed(DEBIAN_PACKAGES[0]) => {
            eprintln!("    {first}; upgrading");
            apt_install(&DEBIAN_PACKAGES, &format!("the {TARGET} build"))
                .map_err(|_| toolchain_install_failed(&DEBIAN_PACKAGES))?;
            check_debian()?
        }
        Err(e) => return Err(e),
    };
    eprintln!("    cross toolchain: {} ({version})", Toolchain::Debian.describe());
    Ok(Toolchain::Debian)
}

fn rustup_has_target() -> bool {
    Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).lines().any(|l| l.trim() == TARGET))
}

/// Whether the Debian package `package` is installed (`dpkg-query`).
pub fn dpkg_installed(package: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${db:Status-Abbrev}", package])
        .output()
        .is_ok_and(|o| o.status.success() && o.stdout.starts_with(b"ii"))
}

/// Installs Debian `packages` with apt-get (after `apt-get update`, so a
/// stale index does not pick old versions); `purpose` says what for, in the
/// progress line. The error names the command to run by hand.
pub fn apt_install(packages: &[&str], purpose: &str) -> Result<(), Failure> {
    let list = packages.join(" ");
    eprintln!("    installing Debian packages for {purpose}: {list}");
    let apt = |args: &[&str]| {
        Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success())
    };
    let mut install = vec!["install", "-y"];
    install.extend_from_slice(packages);
    // A fresh index first: without it apt takes bookworm's rustc-web 1.85,
    // too old for the workspace, instead of bookworm-security's.
    if !apt(&["update"]) {
        eprintln!("    apt-get update failed: installing from the package index as it is");
    }
    if apt(&install) {
        return Ok(());
    }
    Err(Failure::Failed(format!(
        "cannot install {purpose}: `apt-get install -y {list}` failed (it needs root and the Debian archive)"
    )))
}

fn toolchain_install_failed(packages: &[&str]) -> Failure {
    Failure::Failed(format!(
        "cannot install the {TARGET} toolchain: `apt-get install -y {}` failed (as root, with the Debian \
         archive reachable, it installs them); or use rustup: `rustup target add {TARGET}`",
        packages.join(" ")
    ))
}

/// Checks that Debian's toolchain is complete and new enough; returns rustc's version line.
fn check_debian() -> Result<String, Failure> {
    let mut problems = Vec::new();
    for path in [DEBIAN_CARGO, DEBIAN_RUSTC, DEBIAN_CORE_SRC] {
        if !Path::new(path).is_file() {
            problems.push(format!("{path} is missing"));
        }
    }
    if !Command::new("ld.lld")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        problems.push("ld.lld is not on PATH".to_owned());
    }
    let version = Command::new(DEBIAN_RUSTC)
        .arg("--version")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_default();
    let number = version.split_whitespace().nth(1).unwrap_or("");
    let mut parts = number.split('.').map(|p| p.parse::<u32>().ok());
    match (parts.next().flatten(), parts.next().flatten()) {
        (Some(major), Some(minor)) if (major, minor) >= MIN_RUST => {}
        _ if Path::new(DEBIAN_RUSTC).is_file() => problems.push(format!(
            "{DEBIAN_RUSTC} is `{version}`, the workspace needs Rust {}.{} (Debian's rustc-web)",
            MIN_RUST.0, MIN_RUST.1
        )),
        _ => {}
    }
    if problems.is_empty() {
        Ok(version)
    } else {
        Err(Failure::Failed(format!(
            "the Debian cross toolchain is incomplete: {}; install it with `apt-get install -y {}`, or use \
             rustup: `rustup target add {TARGET}`",
            problems.join(", "),
            DEBIAN_PACKAGES.join(" ")
        )))
    }
}

/// Removes what the outer (rustup) cargo leaks into xtask's environment:
/// its `CARGO*` variables, `RUSTC*`/`RUSTDOC*`/`RUSTFLAGS` and, for Debian's
/// cargo, `RUSTUP_*`. Registry, network and terminal settings stay.
pub fn scrub_env(cmd: &mut Command, tc: Toolchain) {
    const KEEP: [&str; 6] = [
        "CARGO_HOME",
        "CARGO_NET_",
        "CARGO_HTTP_",
        "CARGO_REGISTRIES_",
        "CARGO_REGISTRY_",
        "CARGO_TERM_",
    ];
    for (key, _) in std::env::vars_os() {
        let Some(k) = key.to_str() else { continue };
        let leaks = k == "CARGO"
            || (k.starts_with("CARGO_") && !KEEP.iter().any(|p| k.starts_with(p)))
            || k.starts_with("RUSTC")
            || k.starts_with("RUSTDOC")
            || k == "RUSTFLAGS"
            || (tc == Toolchain::Debian && k.starts_with("RUSTUP_"));
        if leaks {
            cmd.env_remove(&key);
        }
    }
}

/// `cargo build` for the target with `profile`, run from the workspace root
/// into `target/cross`; the caller adds the package.
pub fn cargo_build(tc: Toolchain, profile: &str) -> Command {
    cargo_for_target(tc, "build", profile)
}

/// `cargo <subcommand>` (`build`, `check`) for the target: see [`cargo_build`].
fn cargo_for_target(tc: Toolchain, subcommand: &str, profile: &str) -> Command {
    let program = match tc {
        Toolchain::Rustup => std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()),
        Toolchain::Debian => DEBIAN_CARGO.into(),
    };
    let mut cmd = Command::new(program);
    scrub_env(&mut cmd, tc);
    cmd.current_dir(workspace_root())
        .args([
            subcommand,
            "--quiet",
            "--target",
            TARGET,
            "--profile",
            profile,
            "--target-dir",
        ])
        .arg(cross_dir());
    let mut rustflags = format!("-C target-cpu={CPU}");
    if tc == Toolchain::Debian {
        cmd.env("RUSTC_BOOTSTRAP", "1")
            .env("RUSTC", DEBIAN_RUSTC)
            .env("CARGO_TARGET_THUMBV7EM_NONE_EABIHF_LINKER", "ld.lld")
            .args(["-Zbuild-std=core", "-Zbuild-std-features=compiler-builtins-mem"]);
        rustflags.push_str(" -C linker-flavor=ld.lld");
    }
    cmd.env("CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS", rustflags);
    cmd
}

/// Runs `cmd` with its output captured.
pub fn output(what: &str, cmd: &mut Command) -> Result<Output, Failure> {
    cmd.output()
        .map_err(|e| Failure::Failed(format!("{what}: cannot start `{}`: {e}", cmd.get_program().display())))
}

/// The failure of the command `what` that produced `out`, with its output.
pub fn failed(what: &str, out: &Output) -> Failure {
    Failure::Failed(format!(
        "{what} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    ))
}

/// Whether `cargo xtask gen` has produced the module `name` of generated-solver.
pub fn module_generated(name: &str) -> bool {
    let lib = workspace_root().join("generated-solver").join("src").join("lib.rs");
    let Ok(text) = std::fs::read_to_string(lib) else {
        return false;
    };
    let decl = format!("mod {name};");
    let inline = format!("mod {name} {{");
    text.lines()
        .map(str::trim)
        .any(|l| !l.starts_with("//") && (l.contains(&decl) || l.contains(&inline)))
}

/// Optimisation level of a probe build (a profile of `firmware/probe`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Opt {
    /// `opt-level = 3` (profile `release`).
    O3,
    /// `opt-level = "s"` (profile `release-s`).
    Os,
}

impl Opt {
    fn profile(self) -> &'static str {
        match self {
            Self::O3 => "release",
            Self::Os => "release-s",
        }
    }

    /// `O3` or `Os`.
    pub fn label(self) -> &'static str {
        match self {
            Self::O3 => "O3",
            Self::Os => "Os",
        }
    }
}

/// A linked probe.
pub struct Probe {
    /// The ELF, copied out of cargo's directory (`target/cross/probe/`).
    pub elf: PathBuf,
    /// `None` when it links with the Teensy 4.1's memory regions; otherwise
    /// the linker's overflow messages (the ELF is then linked with unbounded
    /// regions, to be measured all the same).
    pub does_not_fit: Option<String>,
}

/// Memory regions of a probe link (`firmware/probe/memory-*.x`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Memory {
    /// The Teensy 4.1's: 7936 KiB flash, 512 KiB RAM (DTCM).
    Teensy41,
    /// Regions nothing overflows.
    Unbounded,
}

fn probe_command(tc: Toolchain, spec: &str, opt: Opt, memory: Memory) -> Command {
    let mut cmd = cargo_build(tc, opt.profile());
    cmd.arg("--manifest-path")
        .arg(workspace_root().join("firmware").join("probe").join("Cargo.toml"))
        .env("PROBE_SPEC", spec)
        .env(
            "PROBE_MEMORY",
            match memory {
                Memory::Teensy41 => "teensy41",
                Memory::Unbounded => "unbounded",
            },
        );
    cmd
}

/// The linker's own error lines (`ld.lld: error: …`, `rust-lld: error: …`).
fn linker_errors(stderr: &str) -> String {
    let lines: Vec<&str> = stderr
        .lines()
        .map(str::trim)
        .filter(|l| l.contains("lld: error:"))
        .collect();
    lines.join("\n")
}

/// Builds the size probe linking the module `spec` (or [`BASELINE`]) with
/// the Teensy 4.1's memory regions or, when it overflows them, with
/// unbounded ones.
pub fn build_probe(tc: Toolchain, spec: &str, opt: Opt) -> Result<Probe, Failure> {
    let what = format!("probe build (PROBE_SPEC={spec}, {})", opt.label());
    let mut out = output(&what, &mut probe_command(tc, spec, opt, Memory::Teensy41))?;
    let mut does_not_fit = None;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        if !stderr.contains("will not fit in region") {
            return Err(failed(&what, &out));
        }
        does_not_fit = Some(linker_errors(&stderr));
        out = output(&what, &mut probe_command(tc, spec, opt, Memory::Unbounded))?;
        if !out.status.success() {
            return Err(failed(&format!("{what}, unbounded memory"), &out));
        }
    }
    let built = cross_dir().join(TARGET).join(opt.profile()).join("solver-probe");
    let dir = cross_dir().join("probe");
    let elf = dir.join(format!("{spec}-{}.elf", opt.label()));
    std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::copy(&built, &elf))
        .map_err(|e| Failure::Failed(format!("cannot copy {} to {}: {e}", built.display(), elf.display())))?;
    Ok(Probe { elf, does_not_fit })
}

/// Links the probe for `spec` (unbounded memory: this is about code, not
/// size) with the panic handler that calls an undefined symbol: `Ok(true)`
/// when the link succeeds, i.e. no panic path survives optimisation,
/// `Ok(false)` when the linker reports that symbol.
pub fn panic_free(tc: Toolchain, spec: &str) -> Result<bool, Failure> {
    let what = format!("panic link check (PROBE_SPEC={spec})");
    let mut cmd = probe_command(tc, spec, Opt::O3, Memory::Unbounded);
    cmd.args(["--features", "panic-check"]);
    let out = output(&what, &mut cmd)?;
    if out.status.success() {
        return Ok(true);
    }
    if String::from_utf8_lossy(&out.stderr).contains("solver_panic_path_present") {
        return Ok(false);
    }
    Err(failed(&what, &out))
}

/// Allocated bytes of a probe ELF, by kind of section.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Sizes {
    /// Code.
    pub text: u64,
    /// Constants.
    pub rodata: u64,
    /// Initialised statics (in RAM, and their initial values in flash).
    pub data: u64,
    /// Zeroed statics.
    pub bss: u64,
}

impl Sizes {
    /// Flash: `.text + .rodata + .data`.
    pub fn flash(&self) -> u64 {
        self.text + self.rodata + self.data
    }

    /// Static RAM: `.data + .bss` (the stack is not counted).
    pub fn ram(&self) -> u64 {
        self.data + self.bss
    }
}

/// What [`measure`] reads from a probe ELF.
#[derive(Clone, Copy, Debug)]
pub struct ProbeElf {
    /// Section sizes.
    pub sizes: Sizes,
    /// `size_of` of the spec's `Solver` on the target.
    pub solver_size_of: u32,
    /// `size_of` of the spec's `Params` on the target.
    pub params_size_of: u32,
}

/// Allocated bytes of an ELF by kind of section.
pub fn sections(elf: &Path) -> Result<Sizes, Failure> {
    let bytes = read_elf(elf)?;
    let file = parse_elf(elf, &bytes)?;
    Ok(section_sizes(&file))
}

fn read_elf(elf: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(elf).map_err(|e| Failure::Failed(format!("cannot read {}: {e}", elf.display())))
}

fn parse_elf<'a>(elf: &Path, bytes: &'a [u8]) -> Result<object::File<'a>, Failure> {
    object::File::parse(bytes).map_err(|e| Failure::Failed(format!("cannot read {}: {e}", elf.display())))
}

fn section_sizes(file: &object::File<'_>) -> Sizes {
    let mut sizes = Sizes::default();
    for section in file.sections() {
        let alloc = match section.flags() {
            SectionFlags::Elf { sh_flags } => sh_flags & u64::from(object::elf::SHF_ALLOC) != 0,
            _ => false,
        };
        if !alloc {
            continue;
        }
        let slot = match section.kind() {
            SectionKind::Text => &mut sizes.text,
            SectionKind::Data | SectionKind::Tls => &mut sizes.data,
            SectionKind::UninitializedData | SectionKind::UninitializedTls => &mut sizes.bss,
            _ => &mut sizes.rodata,
        };
        *slot += section.size();
    }
    sizes
}

/// The size of the allocated section `name` of an ELF (0 if it has none).
pub fn section_size(elf: &Path, name: &str) -> Result<u64, Failure> {
    let bytes = read_elf(elf)?;
    let file = parse_elf(elf, &bytes)?;
    Ok(file.section_by_name(name).map_or(0, |s| s.size()))
}

/// The first `n` little-endian `u32` words of the static `symbol` of an ELF.
pub fn symbol_words(elf: &Path, symbol: &str, n: usize) -> Result<Vec<u32>, Failure> {
    let bytes = read_elf(elf)?;
    let file = parse_elf(elf, &bytes)?;
    words_of(elf, &file, symbol, n)
}

fn words_of(elf: &Path, file: &object::File<'_>, symbol: &str, n: usize) -> Result<Vec<u32>, Failure> {
    let bad = |e: String| Failure::Failed(format!("cannot read {}: {e}", elf.display()));
    let sym = file
        .symbols()
        .find(|s| s.name() == Ok(symbol))
        .ok_or_else(|| bad(format!("no {symbol} symbol")))?;
    let words = sym
        .section_index()
        .and_then(|i| file.section_by_index(i).ok())
        .and_then(|s| s.data_range(sym.address(), 4 * n as u64).ok().flatten())
        .ok_or_else(|| bad(format!("{symbol} has no data")))?;
    Ok(words
        .chunks_exact(4)
        .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
        .collect())
}

/// Reads section sizes and the probe's `PROBE_SIZES` from an ELF.
pub fn measure(elf: &Path) -> Result<ProbeElf, Failure> {
    let bytes = read_elf(elf)?;
    let file = parse_elf(elf, &bytes)?;
    let words = words_of(elf, &file, "PROBE_SIZES", 2)?;
    Ok(ProbeElf {
        sizes: section_sizes(&file),
        solver_size_of: words.first().copied().unwrap_or(0),
        params_size_of: words.get(1).copied().unwrap_or(0),
    })
}

/// Calls from one function to one panic-related function, in a probe ELF.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PanicSite {
    /// The calling function (demangled, hash removed).
    pub caller: String,
    /// The panic-related callee.
    pub callee: String,
    /// How many call instructions.
    pub count: usize,
}

/// The panic paths of a probe: link check and, when present, where they are.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PanicReport {
    /// The panic-check link succeeded.
    pub free: bool,
    /// Panic-related functions in the normal probe's ELF.
    pub symbols: Vec<String>,
    /// Calls into them from other functions.
    pub sites: Vec<PanicSite>,
    /// Why `sites` could not be listed, if it could not.
    pub note: Option<String>,
}

impl PanicReport {
    /// Number of call sites into panic-related functions.
    pub fn call_sites(&self) -> usize {
        self.sites.iter().map(|s| s.count).sum()
    }

    /// `none (link check)` or `present (N call sites to core::panicking…)`.
    pub fn summary(&self) -> String {
        if self.free {
            "none (link check)".to_owned()
        } else {
            format!("present ({} call sites to core::panicking…)", self.call_sites())
        }
    }

    /// The summary for the probe of `spec`, then one line per call site.
    pub fn lines(&self, spec: &str) -> Vec<String> {
        let mut out = vec![format!("panic paths ({spec}): {}", self.summary())];
        if self.free {
            return out;
        }
        if let Some(note) = &self.note {
            out.push(format!("  ({note})"));
        }
        for s in &self.sites {
            out.push(format!("  {:>4} × {} → {}", s.count, s.caller, s.callee));
        }
        if self.sites.is_empty() {
            out.extend(self.symbols.iter().map(|s| format!("  symbol {s}")));
        }
        out
    }
}

/// Whether a (demangled) function name belongs to the panic machinery.
fn is_panic_symbol(name: &str) -> bool {
    name.contains("panic")
        || name.contains("rust_begin_unwind")
        || (name.starts_with("core::") && name.contains("_fail"))
}

/// Drops a legacy-mangling hash (`::h0123456789abcdef`) from a demangled name.
fn strip_hash(name: &str) -> &str {
    match name.rfind("::h") {
        Some(i) if name.len() - i == 19 && name[i + 3..].bytes().all(|b| b.is_ascii_hexdigit()) => &name[..i],
        _ => name,
    }
}

/// Runs the panic link check for `spec` and, when panic paths remain, lists
/// the panic-related calls of its normal probe `elf`.
pub fn panic_report(tc: Toolchain, spec: &str, elf: &Path) -> Result<PanicReport, Failure> {
    let free = panic_free(tc, spec)?;
    let mut report = PanicReport {
        free,
        symbols: Vec::new(),
        sites: Vec::new(),
        note: None,
    };
    if free {
        return Ok(report);
    }
    let disassembly = Command::new(OBJDUMP)
        .args(["-d", "-C", "--no-show-raw-insn"])
        .arg(elf)
        .output();
    let text = match disassembly {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        _ => {
            report.note = Some(format!(
                "{OBJDUMP} unavailable (apt-get install binutils-arm-none-eabi): no call sites"
            ));
            report.symbols = panic_symbols_raw(elf)?;
            return Ok(report);
        }
    };
    let mut caller = String::new();
    for line in text.lines() {
        if let Some(name) = line.strip_suffix(">:").and_then(|l| l.split_once(" <")).map(|(_, n)| n) {
            caller = strip_hash(name).to_owned();
            if is_panic_symbol(&caller) && !report.symbols.contains(&caller) {
                report.symbols.push(caller.clone());
            }
            continue;
        }
        let Some((_, insn)) = line.split_once(":\t") else {
            continue;
        };
        let mnemonic = insn.split_whitespace().next().unwrap_or("");
        if !mnemonic.starts_with('b') || is_panic_symbol(&caller) {
            continue;
        }
        let Some(target) = insn.split_once(" <").and_then(|(_, t)| t.strip_suffix('>')) else {
            continue;
        };
        let callee = strip_hash(target.split('+').next().unwrap_or(target));
        if !is_panic_symbol(callee) {
            continue;
        }
        match report
            .sites
            .iter_mut()
            .find(|s| s.caller == caller && s.callee == callee)
        {
            Some(s) => s.count += 1,
            None => report.sites.push(PanicSite {
                caller: caller.clone(),
                callee: callee.to_owned(),
                count: 1,
            }),
        }
    }
    Ok(report)
}

/// Panic-related symbol names (mangled) from the ELF's symbol table.
fn panic_symbols_raw(elf: &Path) -> Result<Vec<String>, Failure> {
    let bad = |e: String| Failure::Failed(format!("cannot read {}: {e}", elf.display()));
    let bytes = std::fs::read(elf).map_err(|e| bad(e.to_string()))?;
    let file = object::File::parse(&*bytes).map_err(|e| bad(e.to_string()))?;
    Ok(file
        .symbols()
        .filter_map(|s| s.name().ok())
        .filter(|n| n.contains("panic") || n.contains("_fail"))
        .map(str::to_owned)
        .collect())
}

fn print_sizes(label: &str, p: &ProbeElf) {
    let s = p.sizes;
    eprintln!(
        "    {label}: .text {} .rodata {} .data {} .bss {} bytes (flash {}, static RAM {}; size_of Solver {})",
        s.text,
        s.rodata,
        s.data,
        s.bss,
        s.flash(),
        s.ram(),
        p.solver_size_of
    );
}

/// The `cargo xtask test` step: builds and links the probe (baseline, and
/// `tiny_n3` once generated: machine code for the runtime and one module)
/// with its panic link check. The probe's build compiles the whole
/// generated-solver crate for the target, every module, landing_n1000
/// included, and `cargo xtask firmware` the firmware crate; a `cargo
/// check` of the two before them cost 80–120 s more in CI and found
/// nothing those builds do not. Panic paths are printed, not (yet) a
/// failure.
pub fn check() -> Result<(), Failure> {
    let name = format!("build generated-solver for {TARGET} ({CPU})");
    eprintln!("==> {name}");
    let start = Instant::now();
    let tc = ensure_toolchain()?;
    let spec = if module_generated("tiny_n3") {
        "tiny_n3"
    } else {
        BASELINE
    };
    let mut specs = vec![BASELINE];
    if spec != BASELINE {
        specs.push(spec);
    } else {
        eprintln!("    (tiny_n3 not generated yet: probing the baseline only)");
    }
    let mut elf = PathBuf::new();
    for s in specs {
        let probe = build_probe(tc, s, Opt::O3)?;
        print_sizes(&format!("probe {s} (O3)"), &measure(&probe.elf)?);
        if let Some(msg) = &probe.does_not_fit {
            eprintln!(
                "    probe {s} does not fit the Teensy 4.1:\n      {}",
                msg.replace('\n', "\n      ")
            );
        }
        elf = probe.elf;
    }
    let panics = panic_report(tc, spec, &elf)?;
    for line in panics.lines(spec) {
        eprintln!("    {line}");
    }
    eprintln!("    {name}: ok in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_are_stripped() {
        assert_eq!(
            strip_hash("core::panicking::panic::h0123456789abcdef"),
            "core::panicking::panic"
        );
        assert_eq!(strip_hash("probe_main"), "probe_main");
        assert_eq!(strip_hash("a::hello"), "a::hello");
    }

    #[test]
    fn panic_symbols() {
        assert!(is_panic_symbol("core::panicking::panic_bounds_check"));
        assert!(is_panic_symbol("core::slice::index::slice_end_index_len_fail"));
        assert!(is_panic_symbol("core::option::unwrap_failed"));
        assert!(!is_panic_symbol("generated_solver::tiny_n3::Solver::solve"));
        assert!(!is_panic_symbol("__aeabi_memclr8"));
    }
}
