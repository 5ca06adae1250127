//! Phase-1 serial protocol of the controller image: whitespace-separated
//! ASCII tokens, one command or reply per line, numbers as the 16 hex digits
//! of their IEEE-754 bits (exact both ways). Phase 2 replaces this module
//! with the framed board link (`firmware::link`).
//!
//! Host → image:
//! - `calib N`: spin `2N + 1` instructions, reply `calib N TICKS CYCCNT`;
//! - `solve K PHASE W…`: guidance problem number `K` of phase code `PHASE`
//!   (`firmware::pil::phase_code`) in [`PROBLEM_WORDS`] words `W`; reply
//!   `solve K STATUS ITERATIONS TICKS COST PLAN_HASH A0X A0Z` (cost and the
//!   first commanded thrust acceleration as bits, the plan's
//!   `firmware::pil::plan_hash`);
//! - `exit`: reply `summary SOLVES MIN_TICKS MAX_TICKS TOTAL_TICKS`, end QEMU.
//!
//! The image starts with `ready qemu-controller WORDS LANDING_BYTES
//! LAUNCH_BYTES`. A malformed command gets `error K WHAT` and is skipped to
//! the end of its line.

use core::fmt::Write;

use firmware::pil::PROBLEM_WORDS;

use crate::uart::Uart;

/// Longest token: 16 hex digits, or a command word.
const TOKEN: usize = 20;

/// The serial port, tokenised.
pub struct Port {
    /// The UART.
    pub uart: Uart,
    buf: [u8; TOKEN],
    len: usize,
    /// The last token ended its line.
    pub at_eol: bool,
}

/// What the host asked.
pub enum Command {
    /// Spin `n` iterations and report the ticks.
    Calib(u32),
    /// Solve problem `k` of phase code `phase` given in `words`.
    Solve {
        /// Number of the problem.
        k: u32,
        /// Phase code.
        phase: u8,
    },
    /// Print the summary, stop.
    Exit,
}

impl Port {
    /// A port over `uart`.
    pub fn new(uart: Uart) -> Self {
        Self {
            uart,
            buf: [0; TOKEN],
            len: 0,
            at_eol: true,
        }
    }

    /// The next token (`None` when it is longer than [`TOKEN`] bytes).
    fn token(&mut self) -> Option<&[u8]> {
        self.len = 0;
        let mut long = false;
        let mut b = self.uart.read_byte();
        while b.is_ascii_whitespace() {
            b = self.uart.read_byte();
        }
        loop {
            match self.buf.get_mut(self.len) {
                Some(slot) => {
                    *slot = b;
                    self.len += 1;
                }
                None => long = true,
            }
            b = self.uart.read_byte();
            if b.is_ascii_whitespace() {
                self.at_eol = b == b'\n';
                break;
            }
        }
        if long { None } else { self.buf.get(..self.len) }
    }

    /// Skips to the end of the current line.
    pub fn skip_line(&mut self) {
        while !self.at_eol {
            self.at_eol = self.uart.read_byte() == b'\n';
        }
    }

    fn decimal(&mut self) -> Option<u32> {
        let t = self.token()?;
        if t.is_empty() || t.len() > 9 {
            return None;
        }
        t.iter()
            .try_fold(0u32, |n, d| d.is_ascii_digit().then(|| n * 10 + u32::from(d - b'0')))
    }

    fn hex(&mut self) -> Option<u64> {
        let t = self.token()?;
        if t.len() != 16 {
            return None;
        }
        t.iter().try_fold(0u64, |n, d| {
            let v = match d {
                b'0'..=b'9' => d - b'0',
                b'a'..=b'f' => d - b'a' + 10,
                _ => return None,
            };
            Some(n << 4 | u64::from(v))
        })
    }

    /// The next command, and for `solve` its words in `words`; `Err` with
    /// what was wrong (the rest of the line is then skipped).
    pub fn command(&mut self, words: &mut [f64; PROBLEM_WORDS]) -> Result<Command, &'static str> {
        self.skip_line();
        let cmd = match self.token() {
            Some(b"calib") => Command::Calib(self.decimal().ok_or("calib wants a decimal count")?),
            Some(b"solve") => {
                let k = self.decimal().ok_or("solve wants a decimal problem number")?;
                let phase = self.decimal().ok_or("solve wants a phase code")?;
                let phase = u8::try_from(phase).map_err(|_| "phase code out of range")?;
                for w in words.iter_mut() {
                    if self.at_eol {
                        return Err("too few words");
                    }
                    *w = f64::from_bits(self.hex().ok_or("a word is not 16 lower-case hex digits")?);
                }
                Command::Solve { k, phase }
            }
            Some(b"exit") => Command::Exit,
            _ => return Err("unknown command (calib, solve, exit)"),
        };
        if !self.at_eol {
            return Err("extra tokens at the end of the line");
        }
        Ok(cmd)
    }

    /// Writes one reply line (the UART never fails).
    pub fn reply(&mut self, args: core::fmt::Arguments<'_>) {
        let _ = self.uart.write_fmt(args);
        self.uart.write_byte(b'\n');
    }
}
