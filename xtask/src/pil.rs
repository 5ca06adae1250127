//! `cargo xtask pil SPEC [--case b|c|d|e] [--corrupt P] [--seed S] [--hang-at N]`: processor
//! in the loop, phase 2 — the closed loop with the guidance on the emulated
//! controller.
//!
//! The controller image (`firmware/qemu-controller`, built as `cargo xtask
//! firmware` builds it) runs `firmware::controller::Server` — the MPC with
//! the generated landing and launch solvers — on `qemu-system-arm -machine mps2-an500
//! -cpu cortex-m7 -icount shift=0`. The plant runs here and talks to it over
//! QEMU's serial port (a binary-clean stdio chardev) with the board link:
//! `firmware::flight::fly_with` flies the case with a
//! `firmware::remote::RemoteGuide` as its guidance: a landing (cases B, C)
//! or a whole flight, launch, coast and landing (D, E). Then the same case
//! is flown host-only (`firmware::flight::fly`, the generated solvers on
//! this machine) and the two touchdowns are compared bit for bit. The
//! controller's final heartbeat carries its stack high-water mark, held
//! against the f64 Teensy images' reservation
//! ([`CONTROLLER_STACK`](crate::firmware::CONTROLLER_STACK); the f32 Teensy
//! image is held to its own static bound by `cargo xtask firmware`) and against
//! the emulated image's static bound ([`crate::stack_bound`]), which no
//! flight can pass.
//!
//! Times are instruction counts (SysTick × 40 under `-icount shift=0`). The
//! figure at 600 MHz (the Teensy 4.1's clock) assumes one instruction per
//! cycle and is labelled an estimate: a real Cortex-M7 dual-issues some
//! pairs and stalls on others. Phase 1 (solves replayed one by one over a
//! text protocol) is superseded: a bit-identical closed loop implies every
//! solve was bit-identical, and the answers carry each step's solve timings.

use std::io::{Read, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use codegen::diag::Diagnostic;
use firmware::cases::{self, Guidance};
use firmware::flight::{self, Guide, Leg, NoLog, Outcome};
use firmware::guidance::{Decision, Estimate, Mpc, Phase, Plan, Search, Stats};
use firmware::link::{self, Answer, LinkStats, Message};
use firmware::remote::{Exchanges, Faulty, RemoteError, RemoteGuide, Timing, Transport, TransportError};

use crate::Failure;
use crate::cross;
use crate::firmware::{self as images, F32_SPEC, PIL_SPECS};

/// `SPEC` of `cargo xtask pil`: a module name of [`PIL_SPECS`], or the path
/// of its spec file.
fn pil_spec(arg: &str) -> Result<String, String> {
    let stem = std::path::Path::new(arg)
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let name = if arg.ends_with(".toml") { stem.as_str() } else { arg };
    if PIL_SPECS.contains(&name) {
        Ok(name.to_owned())
    } else {
        Err(format!(
            "the controller image flies {} (name or spec file, e.g. `spec/landing_n150.toml`)",
            PIL_SPECS.join(", ")
        ))
    }
}

/// Arguments of `cargo xtask pil`.
#[derive(clap::Args)]
pub struct Args {
    /// The solver the image runs: a generated spec, by module name or spec
    /// file (`landing_n150` or `spec/landing_n150.toml`, the guidance's
    /// landing solver; `landing_f32_n150`, the same in f32, for cases b and
    /// c).
    #[arg(value_parser = pil_spec)]
    spec: String,
    /// The thesis's case to fly: b (landing, Falcon 9, Earth), c (landing,
    /// Falcon 9, Mars), or a whole flight, launch, coast and landing, with
    /// both generated solvers on the controller: d (Falcon 9, Earth) or e
    /// (Dummy Rocket, Mars).
    #[arg(long, default_value = "b", value_parser = ["b", "c", "d", "e"])]
    case: String,
    /// Flip one bit in this fraction of the frames of each direction
    /// (seeded, deterministic), e.g. 0.01; the landing must still be within
    /// 0.5 m and 0.5 m/s.
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    corrupt: f64,
    /// Seed of the bit flips.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Hang the controller once, inside its N-th solver iteration since
    /// boot (a test of its watchdog, `firmware/qemu-controller/src/watchdog.rs`):
    /// unfed for two watchdog periods, the emulated board resets and boots
    /// again, the plant flies its last plan meanwhile and resends the
    /// state, and the rebooted controller resumes the phase from it (the
    /// state names its mission and the arrival time of the plan flown);
    /// the landing must still be within 0.5 m and 0.5 m/s.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    hang_at: Option<u32>,
    /// Fly the case this many times against the one controller, as if the
    /// simulation board restarted after each touchdown: every flight after
    /// the first starts a fresh plant (sequence numbers from 0, no phase)
    /// while the emulated controller runs on, and must be bit-identical to
    /// the host-only flight too (with faults injected: land within 0.5 m,
    /// 0.5 m/s). The instruction counts and link figures are the first
    /// flight's.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10))]
    flights: u32,
    /// Fail when the worst estimated solve time (CPI 1, 600 MHz) exceeds
    /// this, ms. Without it the worst case is only compared with the
    /// issue's target, 20 ms.
    #[arg(long, value_name = "MS")]
    budget_ms: Option<f64>,
    /// Give up when one guidance step gets no answer for this long, s.
    #[arg(long, value_name = "S", default_value_t = 600)]
    timeout: u64,
    /// One more argument for qemu-system-arm, after the others (repeat it
    /// for more), e.g. `--qemu-arg=-d --qemu-arg=in_asm,exec,nochain
    /// --qemu-arg=-D --qemu-arg=FILE` to trace what the solver executes.
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    qemu_arg: Vec<String>,
    /// Also profile the controller: its SysTick interrupt samples the
    /// program counter every 9973 ticks (398 920 instructions) onto a second
    /// serial port, and the samples are attributed to the image's functions
    /// (printed, and written to `target/pil/<case>-profile.csv`). The
    /// sampling adds about 0.01 % to the instruction counts; the flight is
    /// the same.
    #[arg(long)]
    profile: bool,
    /// Also write the figures (touchdowns, bit-identity, instruction counts,
    /// estimates, the real-time budget, link counters) to this JSON file.
    #[arg(long, value_name = "FILE")]
    json: Option<std::path::PathBuf>,
}

/// The emulator.
const QEMU: &str = "qemu-system-arm";
/// Debian's package of it.
const QEMU_PACKAGE: &str = "qemu-system-arm";
/// The Teensy 4.1's core clock, Hz.
const CLOCK_HZ: f64 = 600.0e6;
/// The target for the worst landing_n150 solve, ms (CPI 1, 600 MHz).
const TARGET_MS: f64 = 20.0;
/// The landing target: distance, m, and speed, m/s.
const LANDED: (f64, f64) = (0.5, 0.5);

/// Installs `qemu-system-arm` with apt-get when it is missing; returns its
/// version line.
pub fn ensure_qemu() -> Result<String, Failure> {
    let version = || {
        Command::new(QEMU)
            .arg("--version")
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| {
                String::from_utf8_lossy(&o.stdout)
                    .lines()
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_owned()
            })
    };
    if let Some(v) = version() {
        return Ok(v);
    }
    cross::apt_install(&[QEMU_PACKAGE], &format!("the emulator ({QEMU})"))?;
    version().ok_or_else(|| {
        Failure::Failed(format!(
            "{QEMU} is still not on PATH after installing {QEMU_PACKAGE}: check `dpkg -L {QEMU_PACKAGE}`"
        ))
    })
}

/// The emulator running the controller image, its UART0 on a binary-clean
/// stdio chardev (no `-nographic`: its mux would eat `0x01`, the escape).
struct Emulator {
    child: Child,
    input: ChildStdin,
    bytes: Receiver<Vec<u8>>,
    pending: Vec<u8>,
    start: Instant,
    closed: Option<String>,
}

impl Emulator {
    /// Starts QEMU on `elf` with `extra` arguments; with `samples`, the
    /// image profiles itself onto UART1, which QEMU writes to that file.
    fn start(
        elf: &std::path::Path,
        extra: &[String],
        samples: Option<&std::path::Path>,
        hang_at: Option<u32>,
    ) -> Result<Self, Failure> {
        let mut cmd = Command::new(QEMU);
        let mut semihosting = String::from("enable=on,target=native");
        cmd.args(["-machine", "mps2-an500", "-cpu", "cortex-m7", "-display", "none"])
            .args(["-monitor", "none", "-chardev", "stdio,id=link,signal=off"])
            .args(["-serial", "chardev:link"]);
        if let Some(path) = samples {
            cmd.arg("-serial").arg(format!("file:{}", path.display()));
            semihosting.push_str(",arg=");
            semihosting.push_str(&crate::profile::semihosting_arg());
        }
        if let Some(n) = hang_at {
            semihosting.push_str(&format!(",arg=hang={n}"));
        }
        cmd.args(["-icount", "shift=0", "-semihosting-config"])
            .arg(semihosting)
            .arg("-kernel")
            .arg(elf)
            .args(extra)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        let mut child = cmd
            .spawn()
            .map_err(|e| Failure::Failed(format!("cannot start {QEMU}: {e}")))?;
        let (Some(input), Some(mut output)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            return Err(Failure::Failed(format!("{QEMU} started without its pipes")));
        };
        let (tx, bytes) = mpsc::channel();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            loop {
                match output.read(&mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => {
                        if tx.send(buf[..n].to_vec()).is_err() {
                            break;
                        }
                    }
                }
            }
        });
        Ok(Self {
            child,
            input,
            bytes,
            pending: Vec::new(),
            start: Instant::now(),
            closed: None,
        })
    }

    /// Waits for QEMU to exit (the image ends it through semihosting), or
    /// stops it.
    fn finish(&mut self) -> Option<std::process::ExitStatus> {
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        None
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Transport for Emulator {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.input
            .write_all(bytes)
            .and_then(|()| self.input.flush())
            .map_err(|e| {
                self.closed = Some(format!("cannot write to {QEMU}'s serial port: {e}"));
                TransportError("cannot write to the emulator's serial port")
            })
    }

    fn recv(&mut self, buf: &mut [u8], timeout_us: u64) -> Result<usize, TransportError> {
        if self.pending.is_empty() {
            match self.bytes.recv_timeout(Duration::from_micros(timeout_us)) {
                Ok(b) => self.pending = b,
                Err(RecvTimeoutError::Timeout) => return Ok(0),
                Err(RecvTimeoutError::Disconnected) => {
                    self.closed = Some(format!(
                        "{QEMU} closed its serial port (it exited: {:?})",
                        self.child.try_wait().ok().flatten()
                    ));
                    return Err(TransportError("the emulator closed its serial port"));
                }
            }
        }
        let n = self.pending.len().min(buf.len());
        buf[..n].copy_from_slice(&self.pending[..n]);
        self.pending.drain(..n);
        Ok(n)
    }

    fn now_us(&mut self) -> u64 {
        self.start.elapsed().as_micros() as u64
    }
}

/// One guidance step of the controller, as its answer reported it.
struct StepRecord {
    t: f64,
    answer: Answer,
}

/// The name of a decision code of the controller's answers.
fn decision_name(code: u8) -> &'static str {
    use firmware::controller::decision_code as d;
    match code {
        d::HOLDING => "holding",
        d::REPLANNED => "replanned",
        d::KEPT_LAST_PLAN => "kept plan",
        d::NO_PLAN => "no plan",
        d::RETIMED => "retimed",
        d::BEGUN => "began",
        d::REFUSED => "refused",
        _ => "?",
    }
}

/// The name of a solver status code (`-` for a step without a solve).
fn status_name(code: u8) -> String {
    firmware::controller::status_from_code(code).map_or_else(|| "-".to_owned(), |s| format!("{s:?}"))
}

/// Writes every guidance step to `target/pil/<stem>-steps.csv` (the stem is
/// the case, with the spec when it is not landing_n150: `b-landing_f32_n150`);
/// returns the path, relative to the workspace.
fn write_steps(stem: &str, steps: &[StepRecord]) -> Result<String, Failure> {
    let dir = cross::workspace_root().join("target").join("pil");
    let path = dir.join(format!("{stem}-steps.csv"));
    let mut text =
        String::from("step,t,decision,status,iterations,solves,instructions,estimate_ms,solve_min,solve_max\n");
    for (k, s) in steps.iter().enumerate() {
        let a = &s.answer;
        text.push_str(&format!(
            "{k},{},{},{},{},{},{},{},{},{}\n",
            s.t,
            decision_name(a.decision),
            status_name(a.status),
            a.iterations,
            a.solves,
            a.cycles,
            ms(a.cycles),
            a.solve_min,
            a.solve_max
        ));
    }
    std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(&path, text))
        .map_err(|e| Failure::Failed(format!("cannot write {}: {e}", path.display())))?;
    let root = cross::workspace_root();
    Ok(path.strip_prefix(&root).unwrap_or(&path).display().to_string())
}

/// A guide that keeps every answer of the remote one, and prints each
/// step whose exchange was not clean (resent, late or repeated frames, a
/// resync, a step given up, a controller restart).
struct Recorded<T> {
    inner: RemoteGuide<T>,
    steps: Vec<StepRecord>,
    seen: u32,
    /// The counters after the last step: resent, given up, late,
    /// duplicates, resyncs, controller restarts.
    counters: [u32; 6],
    /// The first step answered after the controller restarted (an index
    /// into `steps`).
    restarted_at: Option<usize>,
}

impl<T: Transport> Recorded<T> {
    fn counters(&self) -> [u32; 6] {
        let (ex, rs) = (self.inner.exchanges(), self.inner.rx_stats());
        [ex.resends, ex.given_up, rs.late, rs.duplicates, rs.resyncs, ex.restarts]
    }

    fn note(&mut self, t: f64) {
        let n = self.inner.exchanges().steps;
        if n != self.seen {
            self.seen = n;
            let now = self.counters();
            if now != self.counters {
                let d: Vec<u32> = now.iter().zip(self.counters).map(|(a, b)| a - b).collect();
                eprintln!(
                    "    step {} (t = {t:.2} s): {} resent, {} given up; {} late and {} repeated frames dropped, {} resyncs; \
                     {} controller restarts",
                    self.steps.len(),
                    d[0],
                    d[1],
                    d[2],
                    d[3],
                    d[4],
                    d[5]
                );
                if d[5] > 0 && self.restarted_at.is_none() {
                    self.restarted_at = Some(self.steps.len());
                }
                self.counters = now;
            }
            if let Some(a) = self.inner.last_answer() {
                self.steps.push(StepRecord { t, answer: *a });
            }
        }
    }
}

impl<T: Transport> Guide for Recorded<T> {
    fn begin(&mut self, phase: Phase, leg: &Leg, t: f64, est: &Estimate) -> Option<Search> {
        let s = self.inner.begin(phase, leg, t, est);
        self.note(t);
        s
    }

    fn update(&mut self, t: f64, est: &Estimate) -> Decision {
        let d = self.inner.update(t, est);
        self.note(t);
        d
    }

    fn replanning(&self) -> bool {
        self.inner.replanning()
    }

    fn hold(&mut self) {
        self.inner.hold();
    }

    fn plan(&self) -> Option<&Plan> {
        self.inner.plan()
    }

    fn accel(&self, t: f64) -> [f64; 2] {
        self.inner.accel(t)
    }

    fn stats(&self) -> Stats {
        self.inner.stats()
    }
}

fn ms(instructions: u64) -> f64 {
    instructions as f64 / CLOCK_HZ * 1e3
}

fn median(v: &mut [u64]) -> u64 {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}

/// The touchdown figures compared: t, x, z, vx, vz, m.
fn figures(o: &Outcome) -> [f64; 6] {
    let s = o.last.state;
    [o.last.t, s.x, s.z, s.vx, s.vz, s.m]
}

/// The plant side's link counters, in words.
fn plant_link(ex: &Exchanges, rs: &LinkStats) -> String {
    format!(
        "{} steps sent, {} resent, {} answers incomplete, {} stale answers ignored, {} given up; received {} frames \
         accepted, {} rejected ({} CRC), {} missing, {} duplicates, {} late, {} resyncs; {} controller restarts",
        ex.steps,
        ex.resends,
        ex.incomplete,
        ex.stale,
        ex.given_up,
        rs.accepted,
        rs.rejected(),
        rs.checksum,
        rs.missing,
        rs.duplicates,
        rs.late,
        rs.resyncs,
        ex.restarts
    )
}

/// The error that ended a flight's link: a broken transport or a refused
/// state (a step given up, `NoAnswer`, is flown on the last plan and
/// counted instead).
fn lost(error: Option<RemoteError>) -> Option<RemoteError> {
    error.filter(|e| !matches!(e, RemoteError::NoAnswer { .. }))
}

fn bit_identical(a: &Outcome, b: &Outcome) -> bool {
    a.end == b.end
        && figures(a)
            .iter()
            .zip(figures(b))
            .all(|(x, y)| x.to_bits() == y.to_bits())
        && a.stats == b.stats
}

/// Prints the two touchdowns side by side.
fn print_touchdowns(labels: [&str; 2], a: &Outcome, b: &Outcome) {
    println!("{:>10} {:>24} {:>24}  bits", "", labels[0], labels[1]);
    let names = ["t (s)", "x (m)", "z (m)", "vx (m/s)", "vz (m/s)", "m (kg)"];
    for ((name, x), y) in names.iter().zip(figures(a)).zip(figures(b)) {
        let same = if x.to_bits() == y.to_bits() { "=" } else { "DIFFER" };
        println!("{name:>10} {x:>24.15e} {y:>24.15e}  {same}");
    }
    let (da, sa) = a.miss();
    let (db, sb) = b.miss();
    println!("{:>10} {da:>24.6} {db:>24.6}", "distance");
    println!("{:>10} {sa:>24.6} {sb:>24.6}", "speed");
    println!(
        "{:>10} {:>24} {:>24}",
        "end",
        format!("{:?}", a.end),
        format!("{:?}", b.end)
    );
    println!(
        "{:>10} {:>24} {:>24}",
        "solves",
        format!("{} ({} failed)", a.stats.solves, a.stats.failures),
        format!("{} ({} failed)", b.stats.solves, b.stats.failures)
    );
}

fn landed(o: &Outcome) -> bool {
    let (d, s) = o.miss();
    o.end == flight::End::Touchdown && d <= LANDED.0 && s <= LANDED.1
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    if let Some(b) = args.budget_ms.filter(|b| b.is_nan() || *b <= 0.0) {
        return Err(Failure::Input(
            Diagnostic::new(format!("--budget-ms {b} is not positive"))
                .with_help("the issue's target is 20 ms per landing_n150 solve"),
        ));
    }
    if !(0.0..=1.0).contains(&args.corrupt) {
        return Err(Failure::Input(
            Diagnostic::new(format!("--corrupt {} is not a fraction in [0, 1]", args.corrupt))
                .with_help("e.g. --corrupt 0.01 flips a bit in 1 % of the frames each way"),
        ));
    }
    let start = Instant::now();
    let Some(case) = cases::find(&args.case) else {
        return Err(Failure::Failed(format!("no case `{}`", args.case)));
    };
    // The image's missions (firmware/qemu-controller).
    let Some(mission) = firmware::controller::mission_of(&args.case) else {
        return Err(Failure::Failed(format!(
            "the controller image has no mission for case `{}`",
            args.case
        )));
    };
    let guidance = Guidance::DEFAULT;
    let scenario = case.scenario(&guidance, true);
    // the f32 image has no launch solver
    let f32 = args.spec == F32_SPEC;
    if f32 && scenario.launch.is_some() {
        return Err(crate::sim::f32_has_no_launch(
            &args.case,
            "fly case b or c with landing_f32_n150, or case d or e with landing_n150",
        ));
    }
    // what the files of this run in target/pil/ start with
    let stem = if f32 {
        format!("{}-{F32_SPEC}", args.case)
    } else {
        args.case.clone()
    };
    let Some(leg) = scenario.landing else {
        return Err(Failure::Failed(format!("case {} has no landing", args.case)));
    };

    eprintln!("==> controller image");
    let tc = cross::ensure_toolchain()?;
    let image = if f32 {
        images::build_qemu_controller_f32(tc)?
    } else {
        images::build_qemu_controller(tc)?
    };
    for line in image.describe() {
        eprintln!("    {line}");
    }
    let qemu = ensure_qemu()?;
    eprintln!("    emulator: {qemu}");

    eprintln!(
        "==> case {}: plant here, guidance on mps2-an500 under {QEMU} -icount shift=0{}",
        args.case,
        if args.corrupt > 0.0 {
            format!(
                ", {} of the frames corrupted each way (seed {})",
                args.corrupt, args.seed
            )
        } else {
            String::new()
        } + &args.hang_at.map_or(String::new(), |n| format!(
            ", the controller hung once in its solver iteration {n}"
        ))
    );
    let samples = args.profile.then(|| crate::profile::samples_path(&stem));
    if let Some(path) = &samples {
        let made = path.parent().map_or(Ok(()), std::fs::create_dir_all);
        made.map_err(|e| Failure::Failed(format!("cannot create the directory of {}: {e}", path.display())))?;
    }
    let mut emu = Emulator::start(&image.elf, &args.qemu_arg, samples.as_deref(), args.hang_at)?;
    // The boot heartbeat says the image runs.
    let boot = Instant::now();
    let mut rx = link::Receiver::new(u64::MAX);
    let mut buf = [0u8; 512];
    loop {
        let n = emu.recv(&mut buf, 100_000).map_err(|e| {
            Failure::Failed(format!(
                "the controller image did not boot: {} ({})",
                emu.closed.clone().unwrap_or_default(),
                e.0
            ))
        })?;
        let (_, got) = rx.feed(&buf[..n], 0);
        if matches!(got.map(|a| a.message), Some(Message::Heartbeat(_))) {
            break;
        }
        if boot.elapsed() > Duration::from_secs(args.timeout) {
            return Err(Failure::Failed(format!(
                "no boot heartbeat from the controller image within {} s",
                args.timeout
            )));
        }
    }
    eprintln!("    booted in {:.2} s", boot.elapsed().as_secs_f64());

    let timing = Timing {
        give_up_us: args.timeout * 1_000_000,
        ..Timing::DEFAULT
    };
    let transport = Faulty::new(emu, args.corrupt, args.seed);
    let mut guide = Recorded {
        inner: RemoteGuide::new(transport, mission, timing),
        steps: Vec::new(),
        seen: 0,
        counters: [0; 6],
        restarted_at: None,
    };
    let pil_start = Instant::now();
    let pil = flight::fly_with(&scenario, &mut guide, &mut NoLog);
    let pil_wall = pil_start.elapsed().as_secs_f64();
    let error = guide.inner.error();
    let (ex, rs) = (*guide.inner.exchanges(), *guide.inner.rx_stats());
    // The simulation board restarts after each touchdown: a fresh plant
    // guide (the RemoteGuide itself, unrecorded) over the same link, the
    // controller running on.
    let mut again = Vec::new();
    for k in 2..=args.flights {
        if lost(guide.inner.error()).is_some() {
            break;
        }
        guide.inner = guide.inner.restart();
        let wall = Instant::now();
        let o = flight::fly_with(&scenario, &mut guide.inner, &mut NoLog);
        let g = &guide.inner;
        eprintln!(
            "    flight {k} (a fresh plant, the same controller): {:.1} s",
            wall.elapsed().as_secs_f64()
        );
        again.push((k, o, *g.exchanges(), *g.rx_stats(), g.error()));
    }
    let uptime = guide.inner.transport_mut().now_us();
    let farewell = guide.inner.finish(uptime);
    let up = guide.inner.transport().up;
    let down = guide.inner.transport().down;
    let exit = guide.inner.transport_mut().inner.finish();
    // the landing checks below judge a flight with steps given up
    if let Some(e) = lost(error) {
        let detail = guide.inner.transport().inner.closed.clone().unwrap_or_default();
        return Err(Failure::Failed(format!(
            "the PIL flight lost its controller: {e} {detail} (link: {}) (raise --timeout, or run the image by hand: \
             see firmware/qemu-controller/.cargo/config.toml)",
            plant_link(&ex, &rs)
        )));
    }
    for (k, _, ex, rs, e) in &again {
        if let Some(e) = lost(*e) {
            return Err(Failure::Failed(format!(
                "flight {k} (after the simulation board's restart) lost its controller: {e} (link: {})",
                plant_link(ex, rs)
            )));
        }
    }

    eprintln!("==> the same case host-only");
    let host_start = Instant::now();
    // as the controller: the MPC made for the flight's first powered leg
    let first = scenario.launch.unwrap_or(leg);
    let mut mpc = Mpc::new(first.config, first.mission);
    let host = if f32 {
        flight::fly(
            &scenario,
            &mut mpc,
            &mut crate::sim::GeneratedF32Owned::new(),
            &mut NoLog,
        )
    } else {
        flight::fly(&scenario, &mut mpc, &mut crate::sim::GeneratedOwned::new(), &mut NoLog)
    };
    let host_wall = host_start.elapsed().as_secs_f64();

    let same = bit_identical(&pil, &host);
    println!(
        "touchdown, case {} (plant with drag and lift, guidance time-to-go):",
        args.case
    );
    print_touchdowns(["PIL (QEMU controller)", "host only"], &pil, &host);
    println!(
        "bit-identical (end, t, x, z, vx, vz, m as f64 bits, and the solver counters): {}",
        if same { "yes" } else { "NO" }
    );

    // Instruction counts.
    let steps = &guide.steps;
    let solves: u32 = steps.iter().map(|s| s.answer.solves).sum();
    let min = steps
        .iter()
        .filter(|s| s.answer.solves > 0)
        .map(|s| s.answer.solve_min)
        .min()
        .unwrap_or(0);
    let max = steps.iter().map(|s| s.answer.solve_max).max().unwrap_or(0);
    let total: u64 = steps.iter().map(|s| s.answer.solve_total).sum();
    let mut single: Vec<u64> = steps
        .iter()
        .filter(|s| s.answer.solves == 1)
        .map(|s| s.answer.solve_total)
        .collect();
    let n_single = single.len();
    let med_single = median(&mut single);
    let mean = if solves > 0 { total / u64::from(solves) } else { 0 };
    // The steps that began a phase ran its arrival-time search; the rest
    // are the guidance steps the real-time budget is about.
    let (searches, guided): (Vec<&StepRecord>, Vec<&StepRecord>) = steps
        .iter()
        .partition(|s| s.answer.decision == firmware::controller::decision_code::BEGUN);
    let mut guidance_steps: Vec<u64> = guided.iter().map(|s| s.answer.cycles).collect();
    let begin_step = searches.iter().map(|s| s.answer.cycles).max().unwrap_or(0);
    let step_max = guidance_steps.iter().copied().max().unwrap_or(0);
    let step_med = median(&mut guidance_steps);
    let described: Vec<String> = searches
        .iter()
        .map(|s| {
            format!(
                "at t = {:.2} s: {} solves, {} instructions, estimate {:.1} ms",
                s.t,
                s.answer.solves,
                s.answer.cycles,
                ms(s.answer.cycles)
            )
        })
        .collect();
    println!(
        "controller: {} guidance steps after the phases began, {solves} solves (the search{} {})",
        guided.len(),
        if searches.len() == 1 { "" } else { "es" },
        described.join("; ")
    );
    println!(
        "instructions per solve (SysTick × 40, -icount shift=0): min {min}, median {med_single} (the {n_single} steps of one solve), \
         mean {mean}, max {max}"
    );
    let target = args.budget_ms.unwrap_or(TARGET_MS);
    println!(
        "estimate, CPI 1, 600 MHz: per solve min {:.3} ms, median {:.3} ms, worst {:.3} ms ({} ms target {}); \
         per guidance step median {:.3} ms, worst {:.3} ms",
        ms(min),
        ms(med_single),
        ms(max),
        target,
        if ms(max) <= target { "met" } else { "MISSED" },
        ms(step_med),
        ms(step_max)
    );
    // Every guidance step: printed, and written to target/pil/ as CSV.
    let steps_csv = write_steps(&stem, steps)?;
    println!("per guidance step (instructions, SysTick × 40; estimate at 600 MHz, CPI 1; all of them in {steps_csv}):");
    println!(
        "  {:>4} {:>8} {:>10} {:>16} {:>5} {:>6} {:>13} {:>10}",
        "step", "t (s)", "decision", "status", "iters", "solves", "instructions", "est. ms"
    );
    for (k, s) in steps.iter().enumerate() {
        let a = &s.answer;
        println!(
            "  {k:>4} {:>8.2} {:>10} {:>16} {:>5} {:>6} {:>13} {:>10.3}",
            s.t,
            decision_name(a.decision),
            status_name(a.status),
            a.iterations,
            a.solves,
            a.cycles,
            ms(a.cycles)
        );
    }
    // The real-time budget: a guidance step must be answered within the
    // guidance period (the plant flies the last plan meanwhile).
    let period = leg.config.period;
    let share = ms(step_max) / (period * 1e3);
    println!(
        "real-time budget (estimate, CPI 1, 600 MHz): worst guidance step {:.1} ms of the {:.0} ms guidance period ({:.0} %: {}); the longest arrival-time search (a phase's start) {:.1} ms",
        ms(step_max),
        period * 1e3,
        share * 100.0,
        if share <= 1.0 { "fits" } else { "DOES NOT FIT" },
        ms(begin_step)
    );
    println!("link, plant side: {}", plant_link(&ex, &rs));
    match &farewell {
        Ok(h) => println!(
            "link, controller side (its final heartbeat): {} frames accepted, {} rejected, {} missing, {} timeouts; \
             QEMU exit {:?}",
            h.rx_ok,
            h.rx_rejected,
            h.rx_missing,
            h.rx_timeouts,
            exit.and_then(|s| s.code())
        ),
        Err(e) => println!("link, controller side: no final heartbeat ({e:?})"),
    }
    // painted at boot, its high-water mark in every heartbeat (0: none)
    let stack = farewell
        .as_ref()
        .ok()
        .map(|h| u64::from(h.stack_peak))
        .filter(|&b| b > 0);
    let reserved = crate::firmware::CONTROLLER_STACK;
    let bound = image.bound.as_ref().ok().map(|b| b.bytes);
    match stack {
        Some(bytes) => println!(
            "stack, controller side (its final heartbeat): peak {bytes} bytes ({:.1} KiB; painted at boot) \
             of the {} KiB the Teensy images reserve (firmware/teensy-controller/build.rs); the image's \
             static bound {}",
            bytes as f64 / 1024.0,
            reserved >> 10,
            bound.map_or_else(|| "none".to_owned(), |b| format!("{b} bytes"))
        ),
        None => println!("stack, controller side: no high-water mark (no final heartbeat, or one without it)"),
    }
    if args.corrupt > 0.0 {
        println!(
            "faults injected (seed {}): plant → controller {} of {} frames, controller → plant {} of {} frames",
            args.seed, up.corrupted, up.frames, down.corrupted, down.frames
        );
    }
    if let Some(path) = &samples {
        crate::profile::report(&image.elf, path, &stem)?;
    }
    println!(
        "wall time: PIL flight {pil_wall:.1} s, host-only flight {host_wall:.2} s, whole run {:.1} s",
        start.elapsed().as_secs_f64()
    );
    if let Some(n) = args.hang_at {
        let restarts = ex.restarts;
        let boots = farewell.as_ref().ok().map_or(0, |h| h.boots);
        println!(
            "watchdog: the controller hung in its solver iteration {n}; its heartbeats said it restarted {restarts} time{} \
             (its boot count changed, or its uptime and accepted frames went back; {boots} boots since power-on by its \
             final heartbeat); the plant's receiver dropped {} old frames (late or repeated numbers) and resynced {} times",
            if restarts == 1 { "" } else { "s" },
            rs.late + rs.duplicates,
            rs.resyncs
        );
        if let Some((k, s)) = guide.restarted_at.and_then(|k| steps.get(k).map(|s| (k, s))) {
            let how = if s.answer.flags & Answer::FLAG_SEARCH != 0 {
                "began the phase again (an arrival-time search)"
            } else {
                "resumed the phase at the plant's arrival time (no search)"
            };
            println!(
                "  the first step after the restart {how}: step {k} at t = {:.2} s, {}, {} solves, {} instructions, \
                 estimate {:.1} ms",
                s.t,
                decision_name(s.answer.decision),
                s.answer.solves,
                s.answer.cycles,
                ms(s.answer.cycles)
            );
        }
        if restarts == 0 {
            return Err(Failure::Failed(format!(
                "--hang-at {n}: the controller never restarted (no heartbeat said so): did the flight reach {n} \
                 solver iterations, and does the image feed and start its watchdog?"
            )));
        }
    }
    if args.corrupt > 0.0 || args.hang_at.is_some() {
        let (d, s) = pil.miss();
        println!(
            "with faults: {} ({d:.3} m, {s:.3} m/s; target ≤ {} m, ≤ {} m/s); {} the fault-free (host-only) flight",
            if landed(&pil) { "landed" } else { "NOT landed" },
            LANDED.0,
            LANDED.1,
            if same { "bit-identical to" } else { "differs from" }
        );
        if !landed(&pil) {
            return Err(Failure::Failed(format!(
                "with faults injected (corrupt {}, hang at {:?}) the PIL flight did not land within {} m and {} m/s",
                args.corrupt, args.hang_at, LANDED.0, LANDED.1
            )));
        }
    } else if !same {
        return Err(Failure::Failed(
            "the PIL landing is not bit-identical to the host-only one: both are IEEE-754 f64 without FMA \
             contraction and the same libm, so look for a target-specific code path (asm, `mul_add`, a libm \
             arch override) or a field the link does not carry"
                .into(),
        ));
    }
    // the flights after a restart of the simulation board
    let faults = args.corrupt > 0.0 || args.hang_at.is_some();
    for (k, o, ex, rs, _) in &again {
        let same = bit_identical(o, &host);
        let (d, v) = o.miss();
        println!(
            "flight {k} (the simulation board restarted: a fresh plant, the same controller): touchdown {d:.6} m from \
             the pad at {v:.6} m/s, {}bit-identical to the host-only flight; link, plant side: {}",
            if same { "" } else { "NOT " },
            plant_link(ex, rs)
        );
        if !same {
            print_touchdowns([&format!("PIL flight {k}"), "host only"], o, &host);
            println!("solver counters: flight {k} {:?}, host only {:?}", o.stats, host.stats);
        }
        if faults && !landed(o) {
            return Err(Failure::Failed(format!(
                "flight {k} (after the simulation board's restart) did not land within {} m and {} m/s",
                LANDED.0, LANDED.1
            )));
        }
        if !faults && !same {
            return Err(Failure::Failed(format!(
                "flight {k} (after the simulation board's restart) is not bit-identical to the host-only flight: \
                 the controller carried something over from the flight before"
            )));
        }
    }
    if let Some(path) = &args.json {
        let touchdown = |o: &Outcome| {
            let [t, x, z, vx, vz, m] = figures(o);
            let (d, v) = o.miss();
            serde_json::json!({
                "end": format!("{:?}", o.end), "t": t, "x": x, "z": z, "vx": vx, "vz": vz, "m": m,
                "distance": d, "speed": v, "solves": o.stats.solves, "failures": o.stats.failures,
            })
        };
        let doc = serde_json::json!({
            "spec": args.spec,
            "case": args.case,
            "corrupt": args.corrupt,
            "seed": args.seed,
            "hang_at": args.hang_at,
            "controller_restarts": ex.restarts,
            "resyncs": rs.resyncs,
            "pil": touchdown(&pil),
            "host": touchdown(&host),
            "bit_identical": same,
            "instructions_per_solve": { "min": min, "median_single": med_single, "mean": mean, "max": max, "solves": solves },
            "estimate_ms_cpi1_600mhz": {
                "solve_min": ms(min), "solve_median": ms(med_single), "solve_max": ms(max),
                "step_median": ms(step_med), "step_max": ms(step_max), "search": ms(begin_step),
            },
            "target_ms": target,
            "guidance_period_s": period,
            "step_share_of_period": share,
            "link": {
                "steps": ex.steps, "resends": ex.resends, "incomplete": ex.incomplete, "given_up": ex.given_up,
                "plant_accepted": rs.accepted, "plant_rejected": rs.rejected(),
                "controller": farewell.as_ref().ok().map(|h| serde_json::json!({
                    "accepted": h.rx_ok, "rejected": h.rx_rejected, "missing": h.rx_missing, "timeouts": h.rx_timeouts,
                })),
            },
            "stack_peak_bytes": stack,
            "stack_bound_bytes": bound,
            "stack_reserved_bytes": reserved,
            "wall_s": { "pil": pil_wall, "host": host_wall },
            "flights_after_restart": again.iter().map(|(k, o, ex, _, _)| serde_json::json!({
                "flight": k, "touchdown": touchdown(o), "bit_identical": bit_identical(o, &host),
                "steps": ex.steps, "resends": ex.resends, "given_up": ex.given_up,
            })).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&doc).unwrap_or_default();
        std::fs::write(path, text + "\n")
            .map_err(|e| Failure::Failed(format!("cannot write {}: {e}", path.display())))?;
        eprintln!("wrote {}", path.display());
    }
    match stack {
        Some(bytes) if bytes > reserved => {
            return Err(Failure::Failed(format!(
                "the controller's stack reached {bytes} bytes, more than the {reserved} the Teensy images reserve: \
                 raise the reservation (firmware/teensy-controller/build.rs and CONTROLLER_STACK in \
                 xtask/src/firmware.rs) or shrink the guidance's stack frames"
            )));
        }
        // the bound covers every chain of calls, so a flight cannot pass it
        Some(bytes) if bound.is_some_and(|b| bytes > b) => {
            return Err(Failure::Failed(format!(
                "the controller's stack reached {bytes} bytes, more than the static bound of its image ({} \
                 bytes, xtask/src/stack_bound.rs): the bound's reading of the ELF misses a frame or a call",
                bound.unwrap_or(0)
            )));
        }
        Some(_) => {}
        None => {
            return Err(Failure::Failed(
                "the controller's final heartbeat carried no stack high-water mark".into(),
            ));
        }
    }
    if let Some(budget) = args.budget_ms.filter(|b| ms(max) > *b) {
        return Err(Failure::Failed(format!(
            "worst estimated solve {:.3} ms is over the {budget} ms budget",
            ms(max)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_by_name_or_file() {
        assert_eq!(pil_spec("landing_n150").as_deref(), Ok("landing_n150"));
        assert_eq!(pil_spec("spec/landing_n150.toml").as_deref(), Ok("landing_n150"));
        assert_eq!(
            pil_spec("spec/landing_f32_n150.toml").as_deref(),
            Ok("landing_f32_n150")
        );
        let e = pil_spec("spec/tiny_n3.toml").err().unwrap_or_default();
        assert!(e.contains("landing_n150"), "{e}");
        assert!(pil_spec("landing_n150.txt").is_err());
    }
}
