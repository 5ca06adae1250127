//! The controller loop both images run ([`serve`]): the board link on
//! UART0, [`firmware::controller::Server`] over the image's planner, every
//! step and solve timed in SysTick ticks, the stack's high-water mark in
//! each heartbeat, and the panic handler.

use core::cell::RefCell;

use firmware::controller::{Controller, Server};
use firmware::guidance::Planner;
use firmware::link::{Heartbeat, Message};

use crate::{rt, stack, timer, uart, watchdog};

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
/// Heartbeat period, µs of instruction time: the Teensy controller's
/// (`firmware/teensy-controller/src/board.rs`), so that a plant that
/// restarted hears which sequence number the controller expects.
const HEARTBEAT_US: u64 = 250_000;

/// Instructions since boot (SysTick × 40).
fn instructions() -> u64 {
    timer::ticks() * INSTRUCTIONS_PER_TICK
}

/// With `profile=TICKS` on the semihosting command line (`cargo xtask pil
/// --profile`): UART1 initialised, sampling on, and the SysTick reload that
/// samples every TICKS ticks (40 instructions each). Otherwise the full
/// 24-bit range and no sampling.
fn profile_period() -> u32 {
    let ticks = command_arg("profile=").filter(|&t| t >= 64);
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

/// The number after `key` (e.g. `profile=`) in the semihosting command
/// line, if there is one.
fn command_arg(key: &str) -> Option<u32> {
    let mut buf = [0u8; 64];
    let n = timer::command_line(&mut buf);
    let line = buf.get(..n).and_then(|b| core::str::from_utf8(b).ok()).unwrap_or("");
    line.split_ascii_whitespace()
        .find_map(|w| w.strip_prefix(key))
        .and_then(|v| v.parse::<u32>().ok())
}

/// Serves the board link with `planner` until the host's heartbeat ends
/// the run: the body of both images' `controller_main`.
pub fn serve<P: Planner>(planner: &mut P) -> ! {
    // SAFETY: UART0 of mps2-an500; this is the only driver of it.
    let mut uart = unsafe { uart::Uart::new(uart::UART0) };
    uart.init(BAUD);
    stack::paint((&raw const _ebss) as usize);
    timer::start(profile_period());
    watchdog::start(command_arg("hang=").unwrap_or(0));
    let mut server = server();
    server.set_boots(watchdog::count_boot());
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
    let mut next_heartbeat = HEARTBEAT_US;
    loop {
        watchdog::feed();
        // as the Teensy's loop: a heartbeat every period, the link's
        // silence counted
        let now_us = instructions() / 1000;
        if now_us >= next_heartbeat {
            next_heartbeat = now_us + HEARTBEAT_US;
            let beat = Heartbeat {
                stack_peak: stack_peak(),
                ..server.heartbeat(now_us)
            };
            server.send(&Message::Heartbeat(beat), &mut write);
        }
        let _ = server.poll(now_us);
        let Ok(Some(byte)) = uart.try_borrow_mut().map(|mut u| u.try_read_byte()) else {
            continue;
        };
        let now_us = instructions() / 1000;
        let got = server.push(byte, now_us, planner, &mut instructions, &mut write);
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
