//! `cargo xtask pil SPEC [--case b] [--solves K]`: processor in the loop,
//! phase 1 — the guidance's solves on the emulated Cortex-M7.
//!
//! The host flies the case (as `cargo xtask sim` does) and records every
//! problem its guidance hands the generated solvers; `K` of them, evenly
//! spread over the flight, go over QEMU's serial port to the controller
//! image (`firmware/qemu-controller`, built by `cargo xtask firmware`) on
//! `qemu-system-arm -machine mps2-an500 -cpu cortex-m7 -icount shift=0`. The
//! image solves each with the same `firmware::guidance::Generated` planner
//! and returns status, iterations, SysTick ticks (× 40 = instructions under
//! `-icount shift=0`) and a hash of its plan, which is compared with the
//! host's own solve of the same problem, bit for bit.
//!
//! Times are instruction counts. The figure at 600 MHz (the Teensy 4.1's
//! clock) assumes one instruction per cycle and is labelled an estimate:
//! a real Cortex-M7 dual-issues some pairs and stalls on others.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use codegen::diag::Diagnostic;
use firmware::guidance::{Phase, Plan, Planner, Problem};
use firmware::pil::{phase_code, plan_hash, problem_to_words};

use crate::Failure;
use crate::cross;
use crate::firmware as images;

/// Arguments of `cargo xtask pil`.
#[derive(clap::Args)]
pub struct Args {
    /// The solver the image runs: the module name of a generated spec
    /// (`landing_n150`, the guidance's landing solver).
    #[arg(value_parser = ["landing_n150"])]
    spec: String,
    /// The thesis's case whose host flight supplies the problems: b
    /// (landing, Falcon 9, Earth) or c (landing, Falcon 9, Mars).
    #[arg(long, default_value = "b", value_parser = ["b", "c"])]
    case: String,
    /// How many of the flight's solves to run on the emulated controller,
    /// evenly spread from the first to the last (0: all of them).
    #[arg(long, value_name = "K", default_value_t = 12)]
    solves: usize,
    /// Fail when the worst estimated solve time (CPI 1, 600 MHz) exceeds
    /// this, ms. Without it the worst case is only compared with the
    /// issue's target, 20 ms.
    #[arg(long, value_name = "MS")]
    budget_ms: Option<f64>,
    /// Give up when one reply of the emulator takes longer than this, s.
    #[arg(long, value_name = "S", default_value_t = 600)]
    timeout: u64,
    /// One more argument for qemu-system-arm, after the others (repeat it
    /// for more), e.g. `--qemu-arg=-d --qemu-arg=in_asm,exec,nochain
    /// --qemu-arg=-D --qemu-arg=FILE` to trace what the solver executes.
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    qemu_arg: Vec<String>,
}

/// The emulator.
const QEMU: &str = "qemu-system-arm";
/// Debian's package of it.
const QEMU_PACKAGE: &str = "qemu-system-arm";
/// Instructions per SysTick tick under `-icount shift=0` (1 ns per
/// instruction, SysTick on mps2-an500's 25 MHz core clock).
const INSTRUCTIONS_PER_TICK: u64 = 40;
/// The Teensy 4.1's core clock, Hz.
const CLOCK_HZ: f64 = 600.0e6;
/// The target for the worst landing_n150 solve, ms (CPI 1, 600 MHz).
const TARGET_MS: f64 = 20.0;
/// Iterations of the calibration loops (2 instructions each).
const CALIB: [u32; 2] = [1_000_000, 2_000_000];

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

/// The emulator running an image, its serial port on stdin/stdout.
struct Emulator {
    child: Child,
    input: ChildStdin,
    lines: Receiver<String>,
    timeout: Duration,
}

impl Emulator {
    fn start(elf: &std::path::Path, extra: &[String], timeout: Duration) -> Result<Self, Failure> {
        let mut cmd = Command::new(QEMU);
        cmd.args([
            "-machine",
            "mps2-an500",
            "-cpu",
            "cortex-m7",
            "-nographic",
            "-monitor",
            "none",
        ])
        .args(["-serial", "stdio", "-icount", "shift=0"])
        .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
        .arg(elf)
        .args(extra)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
        let mut child = cmd
            .spawn()
            .map_err(|e| Failure::Failed(format!("cannot start {QEMU}: {e}")))?;
        let (Some(input), Some(output)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            return Err(Failure::Failed(format!("{QEMU} started without its pipes")));
        };
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(output).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Ok(Self {
            child,
            input,
            lines,
            timeout,
        })
    }

    fn send(&mut self, line: &str) -> Result<(), Failure> {
        self.input
            .write_all(line.as_bytes())
            .and_then(|()| self.input.write_all(b"\n"))
            .and_then(|()| self.input.flush())
            .map_err(|e| Failure::Failed(format!("cannot write to {QEMU}'s serial port: {e}")))
    }

    /// The next reply line starting with `word` (other lines are printed).
    fn expect(&mut self, word: &str) -> Result<Vec<String>, Failure> {
        loop {
            let line = match self.lines.recv_timeout(self.timeout) {
                Ok(l) => l,
                Err(RecvTimeoutError::Timeout) => {
                    return Err(Failure::Failed(format!(
                        "no `{word}` line from the emulated controller within {} s (raise --timeout, or run \
                         the image by hand: see firmware/qemu-controller/.cargo/config.toml)",
                        self.timeout.as_secs()
                    )));
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(Failure::Failed(format!(
                        "{QEMU} closed its serial port before the `{word}` line (it exited: {:?})",
                        self.child.try_wait().ok().flatten()
                    )));
                }
            };
            let fields: Vec<String> = line.split_whitespace().map(str::to_owned).collect();
            match fields.first().map(String::as_str) {
                Some(w) if w == word => return Ok(fields),
                Some("error") => {
                    return Err(Failure::Failed(format!("the controller rejected a command: {line}")));
                }
                Some("fault") => return Err(Failure::Failed(format!("the controller stopped: {line}"))),
                _ => eprintln!("    (qemu) {line}"),
            }
        }
    }

    /// Waits for QEMU to exit (the image ends it through semihosting), or
    /// stops it.
    fn finish(mut self) {
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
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

/// One solve's answer, as the host or the image gives it.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Answer {
    status: String,
    iterations: u32,
    cost_bits: u64,
    plan_hash: u64,
    accel0: [u64; 2],
}

fn host_answer(planner: &mut impl Planner, problem: &Problem) -> Answer {
    let mut plan = Plan::EMPTY;
    let report = planner.solve(problem, 0.0, &mut plan);
    Answer {
        status: format!("{:?}", report.status),
        iterations: report.iterations,
        cost_bits: report.cost.to_bits(),
        plan_hash: plan_hash(&plan),
        accel0: [plan.accel[0][0].to_bits(), plan.accel[0][1].to_bits()],
    }
}

fn malformed(line: &[String]) -> Failure {
    Failure::Failed(format!("malformed reply from the controller: `{}`", line.join(" ")))
}

fn num<T: std::str::FromStr>(line: &[String], i: usize) -> Result<T, Failure> {
    line.get(i).and_then(|s| s.parse().ok()).ok_or_else(|| malformed(line))
}

fn hex(line: &[String], i: usize) -> Result<u64, Failure> {
    line.get(i)
        .and_then(|s| u64::from_str_radix(s, 16).ok())
        .ok_or_else(|| malformed(line))
}

/// `count` indices spread evenly over `0..n`, first and last included.
fn spread(n: usize, count: usize) -> Vec<usize> {
    if count == 0 || count >= n {
        return (0..n).collect();
    }
    if count == 1 {
        return vec![0];
    }
    let mut v: Vec<usize> = (0..count)
        .map(|i| (i * (n - 1) + (count - 1) / 2) / (count - 1))
        .collect();
    v.dedup();
    v
}

fn ms(instructions: u64) -> f64 {
    instructions as f64 / CLOCK_HZ * 1e3
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), Failure> {
    if let Some(b) = args.budget_ms.filter(|b| b.is_nan() || *b <= 0.0) {
        return Err(Failure::Input(
            Diagnostic::new(format!("--budget-ms {b} is not positive"))
                .with_help("the issue's target is 20 ms per landing_n150 solve"),
        ));
    }
    let start = Instant::now();
    eprintln!("==> pil {} (case {}): host flight", args.spec, args.case);
    let recorded: Vec<(f64, Problem)> = crate::sim::recorded_problems(&args.case)?
        .into_iter()
        .filter(|(_, p)| p.phase == Phase::Landing)
        .collect();
    if recorded.is_empty() {
        return Err(Failure::Failed(format!("case {} asked no landing solves", args.case)));
    }
    let picked = spread(recorded.len(), args.solves);
    eprintln!(
        "    {} landing solves in the flight; running {} on the emulated controller",
        recorded.len(),
        picked.len()
    );
    let mut host = crate::sim::GeneratedOwned::new();
    let host_start = Instant::now();
    let expected: Vec<Answer> = picked.iter().map(|&i| host_answer(&mut host, &recorded[i].1)).collect();
    let host_ms = host_start.elapsed().as_secs_f64() * 1e3 / picked.len().max(1) as f64;

    eprintln!("==> controller image");
    let tc = cross::ensure_toolchain()?;
    let image = images::build_qemu_controller(tc)?;
    for line in image.describe() {
        eprintln!("    {line}");
    }
    let qemu = ensure_qemu()?;
    eprintln!("    emulator: {qemu}");

    eprintln!("==> mps2-an500 under {QEMU} -icount shift=0");
    let boot = Instant::now();
    let mut emu = Emulator::start(&image.elf, &args.qemu_arg, Duration::from_secs(args.timeout))?;
    let ready = emu.expect("ready")?;
    let words: usize = num(&ready, 2)?;
    if words != firmware::pil::PROBLEM_WORDS {
        return Err(Failure::Failed(format!(
            "the image reads {words} words per problem, xtask writes {}: rebuild it (`cargo xtask firmware`)",
            firmware::pil::PROBLEM_WORDS
        )));
    }
    eprintln!("    booted in {:.2} s", boot.elapsed().as_secs_f64());

    // Calibration: two loops of known length; their difference cancels
    // the call and timer-read overhead.
    let mut calib = Vec::new();
    for n in CALIB {
        emu.send(&format!("calib {n}"))?;
        let line = emu.expect("calib")?;
        let ticks: u64 = num(&line, 2)?;
        let cyccnt: u64 = num(&line, 3)?;
        calib.push((n, ticks, cyccnt));
    }
    let extra = u64::from(CALIB[1] - CALIB[0]) * 2;
    let dticks = calib[1].1.saturating_sub(calib[0].1);
    println!(
        "calibration: spin {} and {} iterations (2 instructions each): {} and {} SysTick ticks; \
         Δ {} ticks × {INSTRUCTIONS_PER_TICK} = {} instructions for {extra} executed ({:+.4} %); DWT CYCCNT read {} and {}",
        calib[0].0,
        calib[1].0,
        calib[0].1,
        calib[1].1,
        dticks,
        dticks * INSTRUCTIONS_PER_TICK,
        (dticks * INSTRUCTIONS_PER_TICK) as f64 / extra as f64 * 100.0 - 100.0,
        calib[0].2,
        calib[1].2
    );

    println!(
        "{:>4} {:>7} {:>8} {:>15} {:>5} {:>13} {:>16} {:>7}  host",
        "#", "t (s)", "horizon", "status", "iters", "instructions", "est. ms @600MHz", "wall s"
    );
    let mut instructions = Vec::new();
    let mut walls = Vec::new();
    let (mut bit_equal, mut same_outcome) = (0usize, 0usize);
    for (j, (&i, want)) in picked.iter().zip(&expected).enumerate() {
        let (t, problem) = &recorded[i];
        let mut line = format!("solve {j} {}", phase_code(problem.phase));
        for w in problem_to_words(problem) {
            line.push_str(&format!(" {:016x}", w.to_bits()));
        }
        let sent = Instant::now();
        emu.send(&line)?;
        let reply = emu.expect("solve")?;
        let wall = sent.elapsed().as_secs_f64();
        let ticks: u64 = num(&reply, 4)?;
        let got = Answer {
            status: reply.get(2).cloned().ok_or_else(|| malformed(&reply))?,
            iterations: num(&reply, 3)?,
            cost_bits: hex(&reply, 5)?,
            plan_hash: hex(&reply, 6)?,
            accel0: [hex(&reply, 7)?, hex(&reply, 8)?],
        };
        let n = ticks * INSTRUCTIONS_PER_TICK;
        instructions.push(n);
        walls.push(wall);
        let verdict = if got == *want {
            bit_equal += 1;
            same_outcome += 1;
            "bit-identical".to_owned()
        } else if got.status == want.status && got.iterations == want.iterations {
            same_outcome += 1;
            format!(
                "same status/iterations, bits differ (cost {:e} vs {:e})",
                f64::from_bits(got.cost_bits),
                f64::from_bits(want.cost_bits)
            )
        } else {
            format!("DIFFERS: host {} in {} iterations", want.status, want.iterations)
        };
        println!(
            "{j:>4} {t:>7.2} {:>8.3} {:>15} {:>5} {n:>13} {:>16.3} {wall:>7.2}  {verdict}",
            problem.horizon,
            got.status,
            got.iterations,
            ms(n)
        );
    }
    emu.send("exit")?;
    let summary = emu.expect("summary")?;
    emu.finish();
    let image_solves: usize = num(&summary, 1)?;

    let mut sorted = instructions.clone();
    sorted.sort_unstable();
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0);
    let (min, max) = (
        sorted.first().copied().unwrap_or(0),
        sorted.last().copied().unwrap_or(0),
    );
    let mut wall_sorted = walls.clone();
    wall_sorted.sort_by(f64::total_cmp);
    let wall_median = wall_sorted.get(wall_sorted.len() / 2).copied().unwrap_or(0.0);
    let wall_max = wall_sorted.last().copied().unwrap_or(0.0);
    let k = picked.len();
    println!(
        "instructions per solve (SysTick × {INSTRUCTIONS_PER_TICK}, -icount shift=0): min {min}, median {median}, max {max} ({image_solves} solves)"
    );
    let target = args.budget_ms.unwrap_or(TARGET_MS);
    println!(
        "estimate, CPI 1, 600 MHz: min {:.3} ms, median {:.3} ms, worst {:.3} ms; {} ms target {} ({:.1}x)",
        ms(min),
        ms(median),
        ms(max),
        target,
        if ms(max) <= target { "met" } else { "MISSED" },
        ms(max) / target
    );
    println!(
        "emulated wall time per solve: median {wall_median:.2} s, max {wall_max:.2} s; whole run {:.1} s",
        start.elapsed().as_secs_f64()
    );
    println!("host (x86-64) solve of the same problems: {host_ms:.2} ms each on average");
    println!("bit-identical to the host solve (status, iterations, cost, whole plan): {bit_equal}/{k}");
    if same_outcome < k {
        return Err(Failure::Failed(format!(
            "{} of {k} solves ended differently (status or iterations) on the emulated Cortex-M7 than on the host",
            k - same_outcome
        )));
    }
    if bit_equal < k {
        return Err(Failure::Failed(format!(
            "{} of {k} solves differ from the host's in the last bits: both are IEEE-754 f64 without FMA \
             contraction and the same libm, so look for a target-specific code path (asm, `mul_add`, \
             a libm arch override)",
            k - bit_equal
        )));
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
    use super::spread;

    #[test]
    fn spread_keeps_both_ends() {
        assert_eq!(spread(10, 0), (0..10).collect::<Vec<_>>());
        assert_eq!(spread(10, 3), vec![0, 5, 9]);
        assert_eq!(spread(10, 2), vec![0, 9]);
        assert_eq!(spread(3, 5), vec![0, 1, 2]);
        assert_eq!(spread(7, 1), vec![0]);
    }
}
