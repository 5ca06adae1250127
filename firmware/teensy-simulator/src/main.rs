//! Teensy 4.1 simulation board (thesis §4.2): the plant of the host
//! simulations — case [`CASE`], by default B's Falcon 9 first stage, point
//! mass with drag and lift, RK4 — flown in real time ([`flight::fly_with`]), its guidance on
//! the controller board at the other end of LPUART6 ([`RemoteGuide`]).
//!
//! Pins 1 (TX) and 0 (RX) are LPUART6: cross them with the controller's
//! (TX → RX, RX → TX) and join the grounds. Every RK4 sample waits for the
//! wall clock to reach its simulation time, so the flight takes as long as
//! the real one. The guidance is in lockstep, as in `cargo xtask pil`: at
//! each guidance tick the plant waits for the controller's answer, then
//! catches up with the wall clock (the wait is logged as the step's
//! latency), so the flight is the host's bit for bit. The state (every
//! [`LOG_EVERY`] s), each guidance decision and the touchdown go to the USB
//! serial port as text (`log` over imxrt-log's USB CDC). The LED is lit
//! while the vehicle flies. Built by `cargo xtask firmware`, flashed by
//! `cargo xtask flash simulator`.
//!
//! Whole flights (case D or E: launch, coast and landing) need the
//! whole-flight controller image on the other board (`cargo xtask flash
//! flight`) and [`CASE`] set to the case.
#![no_std]
#![no_main]

use teensy4_bsp as bsp;

use bsp::board;
use bsp::rt::entry;
use embedded_hal::serial::{Read, Write};
use firmware::cases;
use firmware::controller;
use firmware::flight::{self, FlightLog};
use firmware::guidance::{Decision, Phase};
use firmware::plant::State2;
use firmware::remote::{RemoteGuide, Timing, Transport, TransportError};

/// The thesis's case this board flies: "b" (the landing controller's case)
/// or, with the whole-flight controller on the other board, any of
/// [`controller::CASE_MISSIONS`] ("b", "c", "d", "e").
const CASE: &str = "b";
#[path = "../../teensy-controller/src/clock.rs"]
mod clock;

/// Link speed, bit/s (the controller's).
const BAUD: u32 = 1_000_000;
/// Simulation time between logged states, s.
const LOG_EVERY: f64 = 0.1;

/// LPUART6 and the cycle counter as the link's byte stream.
struct Uart<U> {
    uart: U,
    clock: clock::Clock,
}

impl<U: Read<u8> + Write<u8>> Transport for Uart<U> {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        for &b in bytes {
            nb::block!(self.uart.write(b)).map_err(|_| TransportError("LPUART6 write failed"))?;
        }
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout_us: u64) -> Result<usize, TransportError> {
        let start = self.clock.now_us();
        let mut n = 0;
        while n < buf.len() {
            match self.uart.read() {
                Ok(b) => {
                    if let Some(slot) = buf.get_mut(n) {
                        *slot = b;
                    }
                    n += 1;
                }
                // an overrun or framing error: the link's CRC rejects what it broke
                Err(nb::Error::Other(_)) => {}
                Err(nb::Error::WouldBlock) => {
                    if n > 0 || self.clock.now_us().saturating_sub(start) >= timeout_us {
                        break;
                    }
                }
            }
        }
        Ok(n)
    }

    fn now_us(&mut self) -> u64 {
        self.clock.now_us()
    }
}

/// Paces the flight to the wall clock and logs it over USB.
struct Pacer {
    clock: clock::Clock,
    poller: imxrt_log::Poller,
    /// Wall-clock time of simulation time 0, µs (set by the first sample,
    /// after the controller's arrival-time search).
    epoch_us: Option<u64>,
    next_log: f64,
}

impl Pacer {
    /// Waits until the wall clock reaches simulation time `t`, serving USB;
    /// a plant behind the clock (it waited for the controller) runs on.
    fn wait_for(&mut self, t: f64) {
        let now = self.clock.now_us();
        let at = (t.max(0.0) * 1e6) as u64;
        let epoch = *self.epoch_us.get_or_insert(now.saturating_sub(at));
        let due = epoch.saturating_add(at);
        while self.clock.now_us() < due {
            self.poller.poll();
        }
    }

    /// Serves USB for `us` microseconds.
    fn idle(&mut self, us: u64) {
        let until = self.clock.now_us().saturating_add(us);
        while self.clock.now_us() < until {
            self.poller.poll();
        }
    }
}

impl FlightLog for Pacer {
    fn sample(&mut self, t: f64, phase: Phase, state: &State2, thrust: [f64; 2]) {
        self.wait_for(t);
        if t >= self.next_log {
            self.next_log = t + LOG_EVERY;
            log::info!(
                "t {t:.3} {phase:?} x {:.2} z {:.2} vx {:.3} vz {:.3} m {:.1} T ({:.0}, {:.0})",
                state.x,
                state.z,
                state.vx,
                state.vz,
                state.m,
                thrust[0],
                thrust[1]
            );
        }
        self.poller.poll();
    }

    fn decision(&mut self, t: f64, phase: Phase, decision: &Decision) {
        let late_ms = self
            .epoch_us
            .map_or(0.0, |e| (self.clock.now_us().saturating_sub(e) as f64 / 1e3) - t * 1e3);
        log::info!("t {t:.3} {phase:?} guidance ({late_ms:.1} ms behind the clock): {decision:?}");
    }

    fn terminal_descent(&mut self, t: f64, state: &State2) {
        log::info!(
            "t {t:.3} terminal descent from z {:.3} m, vz {:.3} m/s",
            state.z,
            state.vz
        );
    }
}

#[entry]
fn main() -> ! {
    let board::Resources {
        pins,
        mut gpio2,
        lpuart6,
        usb,
        ..
    } = board::t41(board::instances());
    let led = board::led(&mut gpio2, pins.p13);
    let uart = board::lpuart(lpuart6, pins.p1, pins.p0, BAUD);
    let Ok(poller) = imxrt_log::log::usbd(usb, imxrt_log::Interrupts::Disabled) else {
        // the logger is set up once, here
        halt()
    };
    let clock = clock::Clock::start();
    let link_clock = clock.fork();
    let mut pacer = Pacer {
        clock,
        poller,
        epoch_us: None,
        next_log: 0.0,
    };
    // Time for the USB host to open the port before the flight starts.
    pacer.idle(3_000_000);

    let guidance = cases::Guidance::DEFAULT;
    let (Some(case), Some(mission)) = (cases::find(CASE), controller::mission_of(CASE)) else {
        // the cases are compiled in, each with its controller mission
        halt()
    };
    let scenario = case.scenario(&guidance, true);
    let transport = Uart {
        uart,
        clock: link_clock,
    };
    let mut guide = RemoteGuide::new(transport, mission, Timing::DEFAULT);
    log::info!("case {CASE}: {}, guidance on the controller board", case.title);
    led.set();
    let out = flight::fly_with(&scenario, &mut guide, &mut pacer);
    led.clear();
    let s = out.last.state;
    log::info!(
        "end {:?} at t {:.3}: x {:.4} z {:.4} vx {:.4} vz {:.4} m {:.1}; {} solves ({} failed); link: {:?}",
        out.end,
        out.last.t,
        s.x,
        s.z,
        s.vx,
        s.vz,
        s.m,
        out.stats.solves,
        out.stats.failures,
        guide.exchanges()
    );
    if let Some(e) = guide.error() {
        log::warn!("the controller was lost: {e}");
    } else {
        // the controller's heartbeat carries its stack high-water mark
        let uptime = guide.transport_mut().now_us();
        match guide.finish(uptime) {
            Ok(h) => log::info!(
                "controller: stack peak {} bytes, {} boots (0: not counted); link {} frames accepted, {} rejected, \
                 {} missing, {} timeouts",
                h.stack_peak,
                h.boots,
                h.rx_ok,
                h.rx_rejected,
                h.rx_missing,
                h.rx_timeouts
            ),
            Err(e) => log::warn!("no heartbeat from the controller at the end: {e}"),
        }
    }
    loop {
        pacer.idle(1_000_000);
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
