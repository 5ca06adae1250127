//! The controller board's loop, shared by its two images (`main.rs`: the
//! landing solver; `flight.rs`: the landing and launch solvers of whole
//! flights): LPUART6 at [`BAUD`] on pins 1 (TX) and 0 (RX), each accepted
//! `State` one guidance step ([`Server::push`]), timed with the DWT cycle
//! counter; a heartbeat every [`HEARTBEAT_US`], with the stack's
//! high-water mark (the stack is painted as the loop starts); the LED
//! (pin 13) lit while the guidance runs; WDOG1 fed on every pass and at
//! every solver iteration (`watchdog.rs`).

use embedded_hal::serial::{Read, Write};
use firmware::controller::Server;
use firmware::guidance::Planner;
use firmware::link::{Heartbeat, Message};
use teensy4_bsp::board;

use crate::{clock, stack, watchdog};

unsafe extern "C" {
    /// The stack's lowest address (imxrt-rt's link script: `.stack` in
    /// DTCM, growing down from `__sstack`).
    static __estack: u32;
    /// The stack's top, the initial stack pointer.
    static __sstack: u32;
}

/// The stack's high-water mark so far, bytes ([`stack::peak`]).
fn stack_peak() -> u32 {
    stack::peak((&raw const __estack) as usize, (&raw const __sstack) as usize)
}

/// Link speed, bit/s.
pub const BAUD: u32 = 1_000_000;
/// Silence after which the link counts a timeout, µs.
pub const TIMEOUT_US: u64 = 2_000_000;
/// Heartbeat period, µs.
const HEARTBEAT_US: u64 = 250_000;

/// Serves `server` with `planner` over the link, for ever.
pub fn serve<P: Planner>(mut server: Server, mut planner: P) -> ! {
    // below this frame: the frames above it count in the peak anyway
    stack::paint((&raw const __estack) as usize);
    let board::Resources {
        pins,
        mut gpio2,
        lpuart6,
        ..
    } = board::t41(board::instances());
    let led = board::led(&mut gpio2, pins.p13);
    let mut uart = board::lpuart(lpuart6, pins.p1, pins.p0, BAUD);
    let mut clock = clock::Clock::start();
    let mut next_heartbeat = 0u64;
    watchdog::start();
    server.set_boots(watchdog::count_boot());
    loop {
        watchdog::feed();
        let now = clock.now_us();
        if now >= next_heartbeat {
            next_heartbeat = now + HEARTBEAT_US;
            let beat = Heartbeat {
                stack_peak: stack_peak(),
                ..server.heartbeat(now)
            };
            server.send(&Message::Heartbeat(beat), &mut |bytes| write_all(&mut uart, bytes));
        }
        let _ = server.poll(now);
        let Ok(byte) = uart.read() else { continue };
        let now = clock.now_us();
        let mut cycles = || clock.cycles();
        led.set();
        let _ = server.push(byte, now, &mut planner, &mut cycles, &mut |bytes| {
            write_all(&mut uart, bytes)
        });
        led.clear();
    }
}

/// Writes `bytes` out, blocking.
fn write_all<U: Write<u8>>(uart: &mut U, bytes: &[u8]) {
    for &b in bytes {
        let _ = nb::block!(uart.write(b));
    }
}

/// Stops here for good (a broken build, never a runtime condition).
pub fn halt() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    halt()
}
