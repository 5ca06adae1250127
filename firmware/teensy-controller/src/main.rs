//! Teensy 4.1 controller board (thesis §4.2): the guidance of the host
//! simulations — case B's landing, time-to-go horizon, the generated
//! landing_n150 solver — flown on the i.MX RT1062's Cortex-M7 at 600 MHz.
//!
//! Pins 1 (TX) and 0 (RX) are LPUART6, the link to the simulation board
//! (`firmware::link` frames at [`BAUD`]): each accepted `State` is one
//! guidance step ([`firmware::controller::Server`]), acknowledged at once
//! and answered with the plan's remaining thrust accelerations (`Plan`
//! frames) and an `Answer` carrying the decision, the solve's status,
//! iterations and DWT cycle counts; a heartbeat goes out every
//! [`HEARTBEAT_US`]. The LED (pin 13) is lit while
//! the guidance runs. Built by `cargo xtask firmware`, flashed by `cargo
//! xtask flash controller`.
#![no_std]
#![no_main]

use teensy4_bsp as bsp;

use bsp::board;
use bsp::rt::entry;
use embedded_hal::serial::{Read, Write};
use firmware::cases;
use firmware::controller::{Controller, Server};
use firmware::guidance::{GeneratedLanding, Horizon, Phase};
use firmware::link::Message;

mod clock;
mod storage;

/// `size_of` of the landing solver (and 0: no launch solver), read back
/// from the ELF by `cargo xtask firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [size_of::<generated_solver::landing_n150::Solver>() as u32, 0];

/// Link speed, bit/s.
const BAUD: u32 = 1_000_000;
/// Silence after which the link counts a timeout, µs.
const TIMEOUT_US: u64 = 2_000_000;
/// Heartbeat period, µs.
const HEARTBEAT_US: u64 = 250_000;

#[entry]
fn main() -> ! {
    let board::Resources {
        pins,
        mut gpio2,
        lpuart6,
        ..
    } = board::t41(board::instances());
    let led = board::led(&mut gpio2, pins.p13);
    let mut uart = board::lpuart(lpuart6, pins.p1, pins.p0, BAUD);
    let mut clock = clock::Clock::start();
    let mut planner = GeneratedLanding::new(storage::landing());

    let guidance = cases::Guidance {
        policy: Horizon::TimeToGo,
        period: 1.0,
        throttle: 0.95,
        drag: false,
        ignition: firmware::guidance::Ignition::Now,
    };
    let leg = cases::find("b").and_then(|c| c.scenario(&guidance, true).landing);
    let Some(leg) = leg else {
        // the cases are compiled in: case B always has a landing
        halt()
    };
    let mut server = Server::new(Controller::new(Phase::Landing, leg), TIMEOUT_US);
    let mut next_heartbeat = 0u64;
    loop {
        let now = clock.now_us();
        if now >= next_heartbeat {
            next_heartbeat = now + HEARTBEAT_US;
            let beat = server.heartbeat(now);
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
fn halt() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    halt()
}
