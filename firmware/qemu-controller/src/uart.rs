//! Driver of the CMSDK APB UART (ARM DDI 0479, "Cortex-M System Design Kit"):
//! polled transmit and receive, no interrupts. On mps2-an500 UART0 is at
//! `0x4000_4000` and UART1 at `0x4000_5000`; QEMU connects them to its first
//! and second `-serial` chardevs.

use core::ptr::{read_volatile, write_volatile};

/// Register offsets.
const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const BAUDDIV: usize = 0x10;

/// STATE bits.
const TX_FULL: u32 = 1 << 0;
const RX_FULL: u32 = 1 << 1;
/// CTRL bits.
const TX_EN: u32 = 1 << 0;
const RX_EN: u32 = 1 << 1;

/// mps2-an500's UART0 (the board link: QEMU's first `-serial`).
pub const UART0: usize = 0x4000_4000;
/// mps2-an500's UART1 (the profile's samples: QEMU's second `-serial`).
pub const UART1: usize = 0x4000_5000;
/// The peripheral clock of mps2-an500, Hz.
pub const PCLK_HZ: u32 = 25_000_000;

/// One CMSDK APB UART.
pub struct Uart {
    base: usize,
}

impl Uart {
    /// The UART whose registers start at `base`.
    ///
    /// # Safety
    /// `base` must be the address of a CMSDK APB UART that nothing else
    /// drives while this value lives.
    pub const unsafe fn new(base: usize) -> Self {
        Self { base }
    }

    fn read(&self, offset: usize) -> u32 {
        // SAFETY: `base + offset` is one of the UART's 32-bit registers
        // (the contract of `new`); MMIO, so volatile.
        unsafe { read_volatile((self.base + offset) as *const u32) }
    }

    fn write(&mut self, offset: usize, value: u32) {
        // SAFETY: as in `read`; `&mut self` orders writes from this driver.
        unsafe { write_volatile((self.base + offset) as *mut u32, value) }
    }

    /// Sets the divider for `baud` (QEMU wants BAUDDIV ≥ 16, and ignores
    /// the rate otherwise) and enables the transmitter and the receiver.
    pub fn init(&mut self, baud: u32) {
        let div = (PCLK_HZ / baud.max(1)).max(16);
        self.write(CTRL, 0);
        self.write(BAUDDIV, div);
        self.write(CTRL, TX_EN | RX_EN);
    }

    /// Sends one byte, waiting while the transmit buffer is full.
    pub fn write_byte(&mut self, b: u8) {
        while self.read(STATE) & TX_FULL != 0 {
            core::hint::spin_loop();
        }
        self.write(DATA, u32::from(b));
    }

    /// The byte received, if one is waiting.
    pub fn try_read_byte(&mut self) -> Option<u8> {
        if self.read(STATE) & RX_FULL == 0 {
            return None;
        }
        Some((self.read(DATA) & 0xff) as u8)
    }
}

impl core::fmt::Write for Uart {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        s.bytes().for_each(|b| self.write_byte(b));
        Ok(())
    }
}
