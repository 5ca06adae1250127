//! The frame checksum: CRC-32/ISO-HDLC (the CRC of Ethernet, zlib and PNG).
//!
//! Why CRC-32 rather than CRC-16/CCITT: a plan frame is up to ~560 bytes
//! (4.5 kbit). Over that length CRC-32 still detects every burst of up to 32
//! bits and lets a random corruption through with probability 2⁻³² instead
//! of 2⁻¹⁶. The fault-injection tests corrupt tens of thousands of frames, so
//! with CRC-16 a corrupted frame passing its check would be expected in a long
//! campaign; with CRC-32 it is not. The cost is two more bytes per frame and a
//! 1 KiB table built at compile time (no runtime initialisation, no `std`).
//!
//! Parameters (Rocksoft model): width 32, poly 0x04C11DB7 (reflected
//! 0xEDB88320), init 0xFFFFFFFF, refin and refout, xorout 0xFFFFFFFF,
//! check 0xCBF43926 (the CRC of the ASCII bytes `123456789`).

/// The reflected polynomial 0x04C11DB7.
const POLY: u32 = 0xEDB8_8320;

/// The byte-wise lookup table, built by the compiler.
static TABLE: [u32; 256] = build_table();

const fn build_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 1 == 1 { (c >> 1) ^ POLY } else { c >> 1 };
            bit += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

/// The published check value: CRC-32/ISO-HDLC of `b"123456789"`.
pub const CHECK: u32 = 0xCBF4_3926;

/// A running CRC-32/ISO-HDLC over bytes fed in pieces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crc32 {
    state: u32,
}

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc32 {
    /// A CRC over no bytes yet.
    pub const fn new() -> Self {
        Self { state: 0xFFFF_FFFF }
    }

    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            let index = usize::from((self.state as u8) ^ b);
            // `index` < 256 by construction; `get` keeps the panic path out.
            let entry = TABLE.get(index).copied().unwrap_or(0);
            self.state = (self.state >> 8) ^ entry;
        }
    }

    /// The CRC of everything fed so far.
    pub const fn finish(&self) -> u32 {
        self.state ^ 0xFFFF_FFFF
    }
}

/// CRC-32/ISO-HDLC of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = Crc32::new();
    crc.update(bytes);
    crc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_check_value() {
        assert_eq!(crc32(b"123456789"), CHECK);
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn empty_and_known_strings() {
        assert_eq!(crc32(b""), 0);
        // zlib.crc32(b"The quick brown fox jumps over the lazy dog")
        assert_eq!(crc32(b"The quick brown fox jumps over the lazy dog"), 0x414F_A339);
    }

    #[test]
    fn pieces_equal_whole() {
        let data = b"rocket guidance over a serial line";
        for split in 0..=data.len() {
            let (a, b) = data.split_at(split);
            let mut crc = Crc32::new();
            crc.update(a);
            crc.update(b);
            assert_eq!(crc.finish(), crc32(data));
        }
    }

    #[test]
    fn every_single_bit_flip_is_detected() {
        let mut data = *b"0123456789abcdef0123456789abcdef";
        let good = crc32(&data);
        for i in 0..data.len() * 8 {
            if let Some(byte) = data.get_mut(i / 8) {
                *byte ^= 1 << (i % 8);
            }
            assert_ne!(crc32(&data), good, "bit {i}");
            if let Some(byte) = data.get_mut(i / 8) {
                *byte ^= 1 << (i % 8);
            }
        }
    }
}
