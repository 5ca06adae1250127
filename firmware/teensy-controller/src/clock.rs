//! Time on the Teensy boards (the controller's, shared with the simulation
//! board): the DWT cycle counter at the core clock
//! (`board::ARM_FREQUENCY`, 600 MHz), extended to 64 bits.

use cortex_m::peripheral::DWT;
use teensy4_bsp::board;

/// The running cycle counter.
pub struct Clock {
    last: u32,
    high: u64,
}

impl Clock {
    /// Starts the DWT cycle counter (trace enabled in the DCB). Call once.
    pub fn start() -> Self {
        // SAFETY: called once from `main` before anything else touches the
        // core peripherals; only the DCB's trace enable and the DWT's
        // counter are written, nothing else reads them.
        let mut core = unsafe { cortex_m::Peripherals::steal() };
        core.DCB.enable_trace();
        DWT::unlock();
        core.DWT.enable_cycle_counter();
        Self {
            last: DWT::cycle_count(),
            high: 0,
        }
    }

    /// A second reader of the same running counter (no hardware access):
    /// each reader extends the 32-bit counter on its own, so each must be
    /// read at least every 7 s. The simulation board's link and its pacer
    /// each keep one.
    #[allow(dead_code)]
    pub fn fork(&self) -> Self {
        Self {
            last: self.last,
            high: self.high,
        }
    }

    /// Cycles since [`start`](Self::start), 64-bit (call at least every
    /// 7 s, the 32-bit counter's period at 600 MHz).
    pub fn cycles(&mut self) -> u64 {
        let now = DWT::cycle_count();
        self.high += u64::from(now.wrapping_sub(self.last));
        self.last = now;
        self.high
    }

    /// Microseconds since [`start`](Self::start).
    pub fn now_us(&mut self) -> u64 {
        self.cycles() / u64::from(board::ARM_FREQUENCY / 1_000_000)
    }
}
