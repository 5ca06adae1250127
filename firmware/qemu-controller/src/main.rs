//! Emulated controller for QEMU's `mps2-an500` (Cortex-M7 with FPU, 25 MHz,
//! CMSDK UART0): the controller board's guidance loop
//! ([`firmware::controller::Server`]: the MPC of the host simulations with
//! the generated landing and launch solvers, [`firmware::guidance::Generated`])
//! behind the framed board link on the serial port. Every guidance step and
//! every solve is timed in SysTick ticks, which under `-icount shift=0` are
//! instruction counts (× 40), and the counts travel in the step's `Answer`.
//!
//! Processor in the loop, phase 2: `cargo xtask pil` runs the plant on the
//! host and flies the case through this image. Missions (the upper nibble of
//! a BEGIN state's flags): 0 case B, 1 case C (landings), 2 case D, 3 case E
//! (launch, coast and landing; the BEGIN state's phase picks the leg), all
//! time-to-go, 1 s period, 95 % throttle, vacuum guidance — `cargo xtask
//! sim`'s defaults.
//! At boot the image sends a heartbeat; a heartbeat from the host makes it
//! answer with its final heartbeat and end QEMU (semihosting). With
//! `profile=TICKS` on the semihosting command line (`cargo xtask pil
//! --profile`) SysTick also samples the program counter onto UART1. The
//! stack is painted at boot; each heartbeat carries its high-water mark.
#![no_std]
#![no_main]

mod rt;
mod stack;
mod timer;
mod uart;

use core::cell::RefCell;

use firmware::controller::{Controller, Server};
use firmware::guidance::Generated;
use firmware::link::{Heartbeat, Message};
use generated_solver::{landing_n150, launch_n150};

/// The landing solver's storage (~0.5 MB: a static, in `.bss`).
static mut LANDING: landing_n150::Solver = landing_n150::Solver::new();
/// The launch solver's storage (~0.65 MB; the emulated board's 4 MB of
/// RAM hold both).
static mut LAUNCH: launch_n150::Solver = launch_n150::Solver::new();

/// `size_of` of the landing and the launch solver, read back from the ELF
/// by `cargo xtask firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [
    size_of::<landing_n150::Solver>() as u32,
    size_of::<launch_n150::Solver>() as u32,
];

unsafe extern "C" {
    /// End of `.bss` (link.x): the stack's lowest address.
    static _ebss: u32;
    /// Top of RAM (link.x): the initial stack pointer.
    static _stack_top: u32;
}

/// The stack's high-water mark so far, bytes ([`stack::peak`]).
fn stack_peak() -> u32 {
    stack::peak((&raw const _ebss) as usize, (&raw const _stack_top) as usize)
}

/// Serial speed: QEMU ignores it, a real CMSDK UART would not.
const BAUD: u32 = 115_200;
/// Instructions per SysTick tick under `-icount shift=0`.
const INSTRUCTIONS_PER_TICK: u64 = 40;
/// Link silence counted as a timeout, µs (of instruction time).
const TIMEOUT_US: u64 = 10_000_000;

/// Instructions since boot (SysTick × 40).
fn instructions() -> u64 {
    timer::ticks() * INSTRUCTIONS_PER_TICK
}

/// With `profile=TICKS` on the semihosting command line (`cargo xtask pil
/// --profile`): UART1 initialised, sampling on, and the SysTick reload that
/// samples every TICKS ticks (40 instructions each). Otherwise the full
/// 24-bit range and no sampling.
fn profile_period() -> u32 {
    let mut buf = [0u8; 64];
    let n = timer::command_line(&mut buf);
    let line = buf.get(..n).and_then(|b| core::str::from_utf8(b).ok()).unwrap_or("");
    let ticks = line
        .split_ascii_whitespace()
        .find_map(|w| w.strip_prefix("profile="))
        .and_then(|v| v.parse::<u32>().ok())
        .filter(|&t| t >= 64);
    let Some(ticks) = ticks else {
        return timer::WRAP_RELOAD;
    };
    // SAFETY: UART1 of mps2-an500; from here on only the SysTick handler
    // drives it.
    let mut samples = unsafe { uart::Uart::new(uart::UART1) };
    samples.init(BAUD);
    rt::SAMPLING.store(true, core::sync::atomic::Ordering::Relaxed);
    ticks.saturating_sub(1)
}

/// Called by the reset handler once RAM and the FPU are ready.
#[unsafe(no_mangle)]
pub extern "C" fn controller_main() -> ! {
    // SAFETY: UART0 of mps2-an500; this is the only driver of it.
    let mut uart = unsafe { uart::Uart::new(uart::UART0) };
    uart.init(BAUD);
    stack::paint((&raw const _ebss) as usize);
    timer::start(profile_period());
    // SAFETY: `controller_main` runs once and never returns; no interrupt
    // handler touches the solvers; these are their only borrows.
    let (landing, launch) = unsafe { (&mut *&raw mut LANDING, &mut *&raw mut LAUNCH) };
    let mut planner = Generated::new(landing, launch);
    let mut server = server();
    // Read here, written by `push`: never at the same time.
    let uart = RefCell::new(uart);
    let mut write = |bytes: &[u8]| {
        if let Ok(mut u) = uart.try_borrow_mut() {
            bytes.iter().for_each(|&b| u.write_byte(b));
        }
    };
    let boot = Heartbeat {
        stack_peak: stack_peak(),
        ..server.heartbeat(0)
    };
    server.send(&Message::Heartbeat(boot), &mut write);
    loop {
        let Ok(byte) = uart.try_borrow_mut().map(|mut u| u.read_byte()) else {
            continue;
        };
        let now_us = instructions() / 1000;
        let got = server.push(byte, now_us, &mut planner, &mut instructions, &mut write);
        if let Some(Message::Heartbeat(_)) = got {
            let last = Heartbeat {
                stack_peak: stack_peak(),
                ..server.heartbeat(now_us)
            };
            server.send(&Message::Heartbeat(last), &mut write);
            timer::exit(0);
        }
    }
}

/// The server of every case's flight. Never inlined: the missions and the
/// controller it builds the server from are temporaries of this frame,
/// gone before the guidance runs, where in `controller_main`'s they would
/// stay on the stack under every solve (8.4 KB of the peak `pil` reports:
/// 55 268 bytes over case B before, 46 892 after).
#[inline(never)]
fn server() -> Server {
    // the cases are compiled in: each of them exists
    let Some(controller) = Controller::for_cases() else {
        timer::exit(2)
    };
    Server::new(controller, TIMEOUT_US)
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
