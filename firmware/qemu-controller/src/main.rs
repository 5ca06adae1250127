//! Emulated controller for QEMU's `mps2-an500` (Cortex-M7 with FPU, 25 MHz,
//! CMSDK UART0): the guidance's generated solvers — the very
//! [`firmware::guidance::Generated`] planner the host simulations fly —
//! behind a serial port, each solve timed in SysTick ticks, which under
//! `-icount shift=0` are instruction counts (× 40).
//!
//! Phase 1 of processor-in-the-loop: `cargo xtask pil` records the problems
//! of a host flight, sends them (protocol in [`proto`]) and compares the
//! answers with its own solves. Phase 2 flies the closed loop over the
//! board link.
#![no_std]
#![no_main]

mod proto;
mod rt;
mod timer;
mod uart;

use core::hint::black_box;
use core::mem::size_of;

use firmware::guidance::{Generated, Plan, Planner};
use firmware::pil::{PROBLEM_WORDS, phase_from_code, plan_hash, problem_from_words};
use generated_solver::{landing_n150, launch_n150};

use proto::{Command, Port};

/// The landing solver's storage (~0.5 MB: a static, in `.bss`).
static mut LANDING: landing_n150::Solver = landing_n150::Solver::new();
/// The launch solver's storage.
static mut LAUNCH: launch_n150::Solver = launch_n150::Solver::new();

/// `size_of` of the landing and launch solvers and of a plan on this
/// target, read back from the ELF by `cargo xtask firmware`.
#[unsafe(no_mangle)]
pub static CONTROLLER_SIZES: [u32; 3] = [
    size_of::<landing_n150::Solver>() as u32,
    size_of::<launch_n150::Solver>() as u32,
    size_of::<Plan>() as u32,
];

/// Serial speed: QEMU ignores it, a real CMSDK UART would not.
const BAUD: u32 = 115_200;

/// Solve timings so far.
struct Tally {
    solves: u32,
    min: u64,
    max: u64,
    total: u64,
}

/// Called by the reset handler once RAM and the FPU are ready.
#[unsafe(no_mangle)]
pub extern "C" fn controller_main() -> ! {
    // SAFETY: UART0 of mps2-an500; this is the only driver of it.
    let mut uart = unsafe { uart::Uart::new(uart::UART0) };
    uart.init(BAUD);
    timer::start();
    let mut port = Port::new(uart);
    // SAFETY: `controller_main` runs once and never returns; no interrupt
    // handler touches the solvers; these are their only borrows.
    let (landing, launch) = unsafe { (&mut *&raw mut LANDING, &mut *&raw mut LAUNCH) };
    let mut planner = Generated::new(landing, launch);
    let sizes = black_box(&CONTROLLER_SIZES);
    port.reply(format_args!(
        "ready qemu-controller {PROBLEM_WORDS} {} {}",
        sizes[0], sizes[1]
    ));
    let mut words = [0.0; PROBLEM_WORDS];
    let mut tally = Tally {
        solves: 0,
        min: u64::MAX,
        max: 0,
        total: 0,
    };
    loop {
        match port.command(&mut words) {
            Ok(Command::Calib(n)) => {
                let (t0, c0) = (timer::ticks(), timer::cycles());
                timer::spin(n);
                let (t1, c1) = (timer::ticks(), timer::cycles());
                port.reply(format_args!("calib {n} {} {}", t1 - t0, c1.wrapping_sub(c0)));
            }
            Ok(Command::Solve { k, phase }) => {
                let Some(phase) = phase_from_code(phase) else {
                    port.reply(format_args!("error {k} unknown phase code"));
                    continue;
                };
                let problem = problem_from_words(phase, &words);
                let mut plan = Plan::EMPTY;
                let t0 = timer::ticks();
                let report = planner.solve(&problem, 0.0, &mut plan);
                let ticks = timer::ticks() - t0;
                tally.solves += 1;
                tally.min = tally.min.min(ticks);
                tally.max = tally.max.max(ticks);
                tally.total += ticks;
                port.reply(format_args!(
                    "solve {k} {:?} {} {ticks} {:016x} {:016x} {:016x} {:016x}",
                    report.status,
                    report.iterations,
                    report.cost.to_bits(),
                    plan_hash(&plan),
                    plan.accel[0][0].to_bits(),
                    plan.accel[0][1].to_bits(),
                ));
            }
            Ok(Command::Exit) => {
                port.reply(format_args!(
                    "summary {} {} {} {}",
                    tally.solves,
                    if tally.solves == 0 { 0 } else { tally.min },
                    tally.max,
                    tally.total
                ));
                timer::exit(0);
            }
            Err(what) => port.reply(format_args!("error - {what}")),
        }
    }
}

/// A panic (none is reachable in the solvers or the guidance, by design):
/// say so on the serial port, then park the core.
#[panic_handler]
fn on_panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: the core is about to park; whatever driver held UART0 will
    // never run again, so this is its only user from now on.
    let mut uart = unsafe { uart::Uart::new(uart::UART0) };
    for b in b"fault panic\n" {
        uart.write_byte(*b);
    }
    loop {
        core::hint::spin_loop();
    }
}
