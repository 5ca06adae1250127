//! The frame: header, payload and CRC-32, COBS-stuffed between `0x00`
//! delimiters.
//!
//! Unstuffed frame (all integers little-endian):
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 1 | protocol version ([`VERSION`]) |
//! | 1 | 1 | message kind ([`Kind`]) |
//! | 2 | 4 | sequence number (u32, wraps) |
//! | 6 | 2 | payload length `n` (u16) |
//! | 8 | `n` | payload ([`message`]) |
//! | 8 + `n` | 4 | CRC-32/ISO-HDLC of bytes 0 .. 8 + `n` |
//!
//! On the wire: `0x00`, COBS(frame), `0x00`. COBS (consistent overhead byte
//! stuffing) removes every zero from the frame, so `0x00` only ever means
//! "frame boundary": after garbage, a cut frame or a lost byte the decoder is
//! back in step at the next delimiter, and the leading delimiter of every
//! frame ends whatever garbage preceded it — a valid frame right after a
//! garbage burst is never lost. Overhead: 2 delimiters + 1 byte per 254.
//!
//! [`encode_frame`] writes into a caller's buffer; [`Decoder`] is fed the byte
//! stream one byte (or one slice) at a time and holds at most one frame in a
//! fixed buffer. Neither allocates nor panics.

use super::crc::{Crc32, crc32};
use super::error::LinkError;
use super::message;

/// The protocol version this firmware speaks. Bump on any change to the frame
/// or to a message layout. Version 2: plan samples are thrust accelerations
/// (m/s²), not thrusts (N), and the [`Kind::Answer`] message is new.
/// Version 3: the heartbeat carries the sender's stack high-water mark.
/// Version 4: the state carries the span of the plan the plant flies
/// (`State::plan_start`, `State::arrival`) and the sequence number it
/// expects next (`State::rx_next`), and the answer and the state the
/// elevation cone's share the phase plans with (`cone_share`), for a
/// controller that restarted; the heartbeat the sender's boot count
/// (`Heartbeat::boots`).
pub const VERSION: u8 = 4;

/// Header bytes before the payload.
pub const HEADER_LEN: usize = 8;

/// Checksum bytes after the payload.
pub const CRC_LEN: usize = 4;

/// Smallest unstuffed frame (empty payload).
pub const MIN_FRAME: usize = HEADER_LEN + CRC_LEN;

/// Longest payload of protocol [`VERSION`]: a plan of
/// [`PLAN_MAX`](super::PLAN_MAX) samples.
pub const MAX_PAYLOAD: usize = message::MAX_PAYLOAD;

/// Longest unstuffed frame: the decoder's buffer size.
pub const MAX_FRAME: usize = MIN_FRAME + MAX_PAYLOAD;

/// Longest encoded frame on the wire (delimiters included): size transmit
/// buffers with this.
pub const MAX_ENCODED: usize = encoded_len_max(MAX_PAYLOAD);

/// Upper bound on the wire size of a frame with a `payload_len`-byte payload:
/// COBS adds one byte per started 254-byte run, plus the two delimiters.
pub const fn encoded_len_max(payload_len: usize) -> usize {
    let raw = MIN_FRAME + payload_len;
    raw + raw / 254 + 1 + 2
}

/// What a frame carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// Simulation board → controller: the plant state and time.
    State = 1,
    /// Controller → simulation board: thrust accelerations of a plan.
    Plan = 2,
    /// Either way: liveness, uptime and the sender's link counters.
    Heartbeat = 3,
    /// Controller → simulation board: what a guidance step decided.
    Answer = 4,
}

impl Kind {
    /// Every kind, in code order.
    pub const ALL: [Kind; 4] = [Kind::State, Kind::Plan, Kind::Heartbeat, Kind::Answer];

    /// The kind with wire code `code`, if there is one.
    pub const fn from_code(code: u8) -> Option<Kind> {
        match code {
            1 => Some(Kind::State),
            2 => Some(Kind::Plan),
            3 => Some(Kind::Heartbeat),
            4 => Some(Kind::Answer),
            _ => None,
        }
    }

    /// The wire code.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// Lower-case name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::State => "state",
            Kind::Plan => "plan",
            Kind::Heartbeat => "heartbeat",
            Kind::Answer => "answer",
        }
    }
}

/// A frame that passed every check: checksum, version, kind and length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame<'a> {
    /// Message kind.
    pub kind: Kind,
    /// Sender's sequence number.
    pub seq: u32,
    /// The payload, still encoded (see [`message`]).
    pub payload: &'a [u8],
}

impl<'a> Frame<'a> {
    /// Checks one unstuffed frame (header, payload, CRC).
    pub fn parse(raw: &'a [u8]) -> Result<Frame<'a>, LinkError> {
        let got = raw.len();
        let declared = declared_len(raw);
        if got < MIN_FRAME {
            let needed = declared.map_or(MIN_FRAME, |n| MIN_FRAME.saturating_add(n));
            return Err(LinkError::Truncated { got, needed });
        }
        let (body, tail) = raw.split_at_checked(got - CRC_LEN).unwrap_or((raw, &[]));
        let received = u32::from_le_bytes(array(tail));
        let computed = crc32(body);
        if received != computed {
            // The header is unverified here; it only sharpens the diagnosis.
            return Err(match declared {
                Some(n) if got < MIN_FRAME.saturating_add(n) => LinkError::Truncated {
                    got,
                    needed: MIN_FRAME.saturating_add(n),
                },
                _ => LinkError::Checksum { received, computed },
            });
        }
        let (header, payload) = body.split_at_checked(HEADER_LEN).unwrap_or((body, &[]));
        let version = header.first().copied().unwrap_or(0);
        if version != VERSION {
            return Err(LinkError::Version {
                received: version,
                supported: VERSION,
            });
        }
        let code = header.get(1).copied().unwrap_or(0);
        let kind = Kind::from_code(code).ok_or(LinkError::UnknownKind(code))?;
        let seq = u32::from_le_bytes(array(header.get(2..6).unwrap_or(&[])));
        let declared = declared.unwrap_or(0);
        if declared != payload.len() {
            return Err(LinkError::LengthMismatch {
                declared,
                actual: payload.len(),
            });
        }
        Ok(Frame { kind, seq, payload })
    }
}

/// The payload length claimed by a (possibly partial, unverified) header.
fn declared_len(raw: &[u8]) -> Option<usize> {
    raw.get(6..8).map(|b| usize::from(u16::from_le_bytes(array(b))))
}

/// The first `N` bytes of `bytes`, zero-padded if it is shorter.
fn array<const N: usize>(bytes: &[u8]) -> [u8; N] {
    let mut out = [0u8; N];
    for (o, b) in out.iter_mut().zip(bytes) {
        *o = *b;
    }
    out
}

/// COBS encoder writing into a caller's buffer; every write is checked.
struct Stuffer<'o> {
    out: &'o mut [u8],
    /// Where the next byte goes.
    pos: usize,
    /// Where the current group's code byte goes.
    code_pos: usize,
    /// Current group's code (1 + data bytes so far).
    code: u8,
}

impl<'o> Stuffer<'o> {
    fn put_at(&mut self, at: usize, b: u8) -> Result<(), LinkError> {
        let available = self.out.len();
        let slot = self.out.get_mut(at).ok_or(LinkError::BufferTooSmall {
            needed: at.saturating_add(1),
            available,
        })?;
        *slot = b;
        Ok(())
    }

    /// Writes the opening delimiter and reserves the first code byte.
    fn start(out: &'o mut [u8]) -> Result<Self, LinkError> {
        let mut s = Stuffer {
            out,
            pos: 2,
            code_pos: 1,
            code: 1,
        };
        s.put_at(0, 0)?;
        Ok(s)
    }

    fn close_group(&mut self) -> Result<(), LinkError> {
        self.put_at(self.code_pos, self.code)?;
        self.code_pos = self.pos;
        self.pos = self.pos.saturating_add(1);
        self.code = 1;
        Ok(())
    }

    fn push(&mut self, b: u8) -> Result<(), LinkError> {
        if b == 0 {
            return self.close_group();
        }
        self.put_at(self.pos, b)?;
        self.pos = self.pos.saturating_add(1);
        self.code = self.code.saturating_add(1);
        if self.code == 0xFF { self.close_group() } else { Ok(()) }
    }

    fn extend(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        bytes.iter().try_for_each(|&b| self.push(b))
    }

    /// Writes the last code byte and the closing delimiter; the wire length.
    fn finish(mut self) -> Result<usize, LinkError> {
        self.put_at(self.code_pos, self.code)?;
        self.put_at(self.pos, 0)?;
        Ok(self.pos.saturating_add(1))
    }
}

/// Encodes one frame into `out`; returns the bytes written (delimiters
/// included). `out` must hold [`encoded_len_max`]`(payload.len())` bytes
/// ([`MAX_ENCODED`] always suffices).
pub fn encode_frame(kind: Kind, seq: u32, payload: &[u8], out: &mut [u8]) -> Result<usize, LinkError> {
    let len = payload.len();
    if len > MAX_PAYLOAD {
        return Err(LinkError::PayloadTooLong { len, max: MAX_PAYLOAD });
    }
    let needed = encoded_len_max(len);
    if out.len() < needed {
        return Err(LinkError::BufferTooSmall {
            needed,
            available: out.len(),
        });
    }
    // len <= MAX_PAYLOAD < 65536 (checked at compile time below).
    let len16 = u16::try_from(len).map_err(|_| LinkError::PayloadTooLong { len, max: MAX_PAYLOAD })?;
    let mut header = [0u8; HEADER_LEN];
    header[0] = VERSION;
    header[1] = kind.code();
    header[2..6].copy_from_slice(&seq.to_le_bytes());
    header[6..8].copy_from_slice(&len16.to_le_bytes());
    let mut crc = Crc32::new();
    crc.update(&header);
    crc.update(payload);
    let mut s = Stuffer::start(out)?;
    s.extend(&header)?;
    s.extend(payload)?;
    s.extend(&crc.finish().to_le_bytes())?;
    s.finish()
}

const _: () = assert!(MAX_PAYLOAD <= u16::MAX as usize, "the header's length field is a u16");

/// Streaming decoder: feed it the received bytes, it yields checked frames
/// and reports bad ones. A state machine over one fixed buffer of
/// [`MAX_FRAME`] bytes: COBS is undone byte by byte as data arrives.
#[derive(Clone, Debug)]
pub struct Decoder {
    buf: [u8; MAX_FRAME],
    /// Unstuffed bytes held.
    len: usize,
    /// Data bytes left in the current COBS group (0: next byte is a code).
    group_left: u8,
    /// The current group ends in an (implicit) zero.
    zero_pending: bool,
    /// The chunk outgrew the buffer; discard until the next delimiter.
    overflow: bool,
    /// Wire bytes of the current chunk (delimiters excluded).
    wire: usize,
    /// Wire bytes of the chunk behind the last event.
    last_wire: usize,
    /// The buffer holds a valid frame: (kind, seq, payload length).
    ready: Option<(Kind, u32, usize)>,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

/// What one byte did to the decoder, without borrowing it.
enum Step {
    Nothing,
    Ready,
    Rejected(LinkError),
}

impl Decoder {
    /// A decoder waiting for a delimiter or a frame.
    pub const fn new() -> Self {
        Decoder {
            buf: [0; MAX_FRAME],
            len: 0,
            group_left: 0,
            zero_pending: false,
            overflow: false,
            wire: 0,
            last_wire: 0,
            ready: None,
        }
    }

    /// Wire bytes (delimiters excluded) of the chunk behind the last frame or
    /// error reported: what a rejected chunk cost in skipped bytes.
    pub const fn last_chunk_len(&self) -> usize {
        self.last_wire
    }

    /// Forgets any partial frame (the next byte starts afresh).
    pub fn reset(&mut self) {
        self.len = 0;
        self.group_left = 0;
        self.zero_pending = false;
        self.overflow = false;
        self.wire = 0;
    }

    /// Feeds one byte. `Some(Ok(frame))` when it completed a valid frame,
    /// `Some(Err(e))` when it completed a bad one, `None` otherwise (inside a
    /// frame, or an idle delimiter).
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame<'_>, LinkError>> {
        match self.step(byte) {
            Step::Nothing => None,
            Step::Rejected(e) => Some(Err(e)),
            Step::Ready => self.frame().map(Ok),
        }
    }

    /// Feeds bytes until one completes a frame or an error. Returns how many
    /// bytes were consumed and that event; feed the rest of `bytes` next.
    pub fn feed(&mut self, bytes: &[u8]) -> (usize, Option<Result<Frame<'_>, LinkError>>) {
        for (i, &b) in bytes.iter().enumerate() {
            match self.step(b) {
                Step::Nothing => {}
                Step::Rejected(e) => return (i + 1, Some(Err(e))),
                Step::Ready => return (i + 1, self.frame().map(Ok)),
            }
        }
        (bytes.len(), None)
    }

    /// The frame completed by the last byte, if it was valid.
    fn frame(&self) -> Option<Frame<'_>> {
        let (kind, seq, n) = self.ready?;
        let payload = self.buf.get(HEADER_LEN..HEADER_LEN.checked_add(n)?)?;
        Some(Frame { kind, seq, payload })
    }

    fn store(&mut self, b: u8) {
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = b;
                self.len += 1;
            }
            None => self.overflow = true,
        }
    }

    fn step(&mut self, byte: u8) -> Step {
        self.ready = None;
        if byte == 0 {
            return self.end_of_chunk();
        }
        self.wire = self.wire.saturating_add(1);
        if self.overflow {
            return Step::Nothing;
        }
        if self.group_left == 0 {
            if self.zero_pending {
                self.store(0);
            }
            self.group_left = byte - 1;
            self.zero_pending = byte < 0xFF;
        } else {
            self.store(byte);
            self.group_left -= 1;
        }
        Step::Nothing
    }

    fn end_of_chunk(&mut self) -> Step {
        let (wire, len, overflow, cut) = (self.wire, self.len, self.overflow, self.group_left != 0);
        let missing = usize::from(self.group_left);
        self.reset();
        if wire == 0 {
            return Step::Nothing; // idle line or back-to-back delimiters
        }
        self.last_wire = wire;
        if overflow {
            return Step::Rejected(LinkError::FrameTooLong { max: MAX_FRAME });
        }
        let raw = self.buf.get(..len).unwrap_or(&[]);
        if cut {
            let at_least = len.saturating_add(missing).max(MIN_FRAME);
            let needed = declared_len(raw).map_or(at_least, |n| at_least.max(MIN_FRAME.saturating_add(n)));
            return Step::Rejected(LinkError::Truncated { got: len, needed });
        }
        match Frame::parse(raw) {
            Ok(f) => {
                self.ready = Some((f.kind, f.seq, f.payload.len()));
                Step::Ready
            }
            Err(e) => Step::Rejected(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAYLOAD: [u8; 12] = [0, 1, 2, 0, 0, 255, 254, 7, 0, 9, 10, 0];

    fn encode(kind: Kind, seq: u32, payload: &[u8]) -> ([u8; MAX_ENCODED], usize) {
        let mut out = [0xAA; MAX_ENCODED];
        let r = encode_frame(kind, seq, payload, &mut out);
        assert!(r.is_ok(), "encode failed: {r:?}");
        (out, r.unwrap_or(0))
    }

    /// Feeds `bytes`, returns (valid frames as (kind, seq, payload len), errors).
    fn decode_all(
        d: &mut Decoder,
        bytes: &[u8],
        frames: &mut [(Kind, u32, usize)],
        errors: &mut [Option<LinkError>],
    ) -> (usize, usize) {
        let (mut nf, mut ne) = (0, 0);
        for &b in bytes {
            match d.push(b) {
                Some(Ok(f)) => {
                    if let Some(slot) = frames.get_mut(nf) {
                        *slot = (f.kind, f.seq, f.payload.len());
                    }
                    nf += 1;
                }
                Some(Err(e)) => {
                    if let Some(slot) = errors.get_mut(ne) {
                        *slot = Some(e);
                    }
                    ne += 1;
                }
                None => {}
            }
        }
        (nf, ne)
    }

    #[test]
    fn round_trip_and_no_zero_inside() {
        let (out, n) = encode(Kind::Plan, 0xDEAD_BEEF, &PAYLOAD);
        assert!(n <= encoded_len_max(PAYLOAD.len()));
        assert_eq!(out.first(), Some(&0));
        assert_eq!(out.get(n - 1), Some(&0));
        assert!(out.get(1..n - 1).is_some_and(|inner| inner.iter().all(|&b| b != 0)));
        let mut d = Decoder::new();
        let mut got = None;
        for &b in out.get(..n).unwrap_or(&[]) {
            if let Some(r) = d.push(b) {
                got = Some(r.map(|f| (f.kind, f.seq, f.payload == PAYLOAD)));
            }
        }
        assert_eq!(got, Some(Ok((Kind::Plan, 0xDEAD_BEEF, true))));
        assert_eq!(d.last_chunk_len(), n - 2);
    }

    #[test]
    fn known_wire_bytes() {
        // Empty heartbeat, seq 1: header 04 03 01000000 0000, then its CRC-32
        // 0x1bdc18ab (python: zlib.crc32(bytes([4,3,1,0,0,0,0,0]))).
        let (out, n) = encode(Kind::Heartbeat, 1, &[]);
        let expect = [
            0x00, 0x04, 0x04, 0x03, 0x01, 0x01, 0x01, 0x01, 0x01, 0x05, 0xab, 0x18, 0xdc, 0x1b, 0x00,
        ];
        assert_eq!(out.get(..n), Some(&expect[..]));
    }

    #[test]
    fn long_runs_without_zeros_round_trip() {
        for len in [0usize, 1, 241, 242, 246, 253, 254, 255, 300, 508, MAX_PAYLOAD] {
            let mut payload = [0u8; MAX_PAYLOAD];
            for (i, p) in payload.iter_mut().enumerate() {
                *p = (i % 255) as u8 + 1;
            }
            let payload = payload.get(..len).unwrap_or(&[]);
            let (out, n) = encode(Kind::State, 7, payload);
            assert!(n <= encoded_len_max(len), "len {len}: {n} bytes");
            let mut d = Decoder::new();
            let (consumed, ev) = d.feed(out.get(..n).unwrap_or(&[]));
            assert_eq!(consumed, n);
            assert!(
                matches!(ev, Some(Ok(f)) if f.payload == payload && f.seq == 7),
                "len {len}"
            );
        }
    }

    #[test]
    fn encoder_refuses_small_buffers_and_long_payloads() {
        let mut small = [0u8; 10];
        assert_eq!(
            encode_frame(Kind::State, 0, &PAYLOAD, &mut small),
            Err(LinkError::BufferTooSmall {
                needed: encoded_len_max(PAYLOAD.len()),
                available: 10
            })
        );
        let big = [1u8; MAX_PAYLOAD + 1];
        let mut out = [0u8; MAX_ENCODED + 8];
        assert_eq!(
            encode_frame(Kind::State, 0, &big, &mut out),
            Err(LinkError::PayloadTooLong {
                len: MAX_PAYLOAD + 1,
                max: MAX_PAYLOAD
            })
        );
    }

    #[test]
    fn every_bit_flip_is_rejected() {
        let (out, n) = encode(Kind::State, 42, &PAYLOAD);
        for bit in 8..(n - 1) * 8 {
            let mut bad = out;
            if let Some(b) = bad.get_mut(bit / 8) {
                *b ^= 1 << (bit % 8);
            }
            let mut d = Decoder::new();
            let mut frames = [(Kind::State, 0, 0); 4];
            let mut errors = [None; 4];
            let (nf, ne) = decode_all(&mut d, bad.get(..n).unwrap_or(&[]), &mut frames, &mut errors);
            assert_eq!(nf, 0, "bit {bit} accepted");
            assert!(ne >= 1, "bit {bit} not reported");
        }
    }

    #[test]
    fn cut_frames_are_truncated_and_next_frame_survives() {
        let (out, n) = encode(Kind::State, 5, &PAYLOAD);
        let (next, m) = encode(Kind::State, 6, &PAYLOAD);
        for cut in 2..n - 1 {
            let mut d = Decoder::new();
            let mut frames = [(Kind::State, 0, 0); 4];
            let mut errors = [None; 4];
            let (nf, ne) = decode_all(&mut d, out.get(..cut).unwrap_or(&[]), &mut frames, &mut errors);
            assert_eq!((nf, ne), (0, 0));
            let (nf, ne) = decode_all(&mut d, next.get(..m).unwrap_or(&[]), &mut frames, &mut errors);
            assert_eq!(nf, 1, "cut at {cut}");
            assert_eq!(frames[0], (Kind::State, 6, PAYLOAD.len()));
            assert_eq!(ne, 1, "cut at {cut}");
            assert!(
                matches!(
                    errors[0],
                    Some(LinkError::Truncated { .. } | LinkError::Checksum { .. })
                ),
                "cut at {cut}: {:?}",
                errors[0]
            );
        }
    }

    #[test]
    fn header_checks_after_a_good_checksum() {
        let mut raw = [0u8; MIN_FRAME + 2];
        let build = |raw: &mut [u8; MIN_FRAME + 2], version: u8, kind: u8, len: u16| {
            raw[0] = version;
            raw[1] = kind;
            raw[2..6].copy_from_slice(&9u32.to_le_bytes());
            raw[6..8].copy_from_slice(&len.to_le_bytes());
            raw[8] = 0x11;
            raw[9] = 0x22;
            let crc = crc32(&raw[..10]);
            raw[10..].copy_from_slice(&crc.to_le_bytes());
        };
        build(&mut raw, VERSION, 2, 2);
        assert!(matches!(
            Frame::parse(&raw),
            Ok(Frame {
                kind: Kind::Plan,
                seq: 9,
                payload: [0x11, 0x22]
            })
        ));
        build(&mut raw, VERSION + 1, 2, 2);
        assert_eq!(
            Frame::parse(&raw),
            Err(LinkError::Version {
                received: VERSION + 1,
                supported: VERSION
            })
        );
        build(&mut raw, VERSION, 77, 2);
        assert_eq!(Frame::parse(&raw), Err(LinkError::UnknownKind(77)));
        build(&mut raw, VERSION, 1, 1);
        assert_eq!(
            Frame::parse(&raw),
            Err(LinkError::LengthMismatch { declared: 1, actual: 2 })
        );
        build(&mut raw, VERSION, 1, 2);
        raw[8] ^= 4;
        assert!(matches!(Frame::parse(&raw), Err(LinkError::Checksum { .. })));
        assert_eq!(
            Frame::parse(&raw[..5]),
            Err(LinkError::Truncated {
                got: 5,
                needed: MIN_FRAME
            })
        );
        // A good checksum over a header that lies about the length.
        build(&mut raw, VERSION, 1, 40);
        assert_eq!(
            Frame::parse(&raw),
            Err(LinkError::LengthMismatch {
                declared: 40,
                actual: 2
            })
        );
        // A clean cut: the checksum fails and the (unverified) header claims
        // more bytes than arrived.
        raw[12] ^= 1;
        assert_eq!(
            Frame::parse(&raw),
            Err(LinkError::Truncated {
                got: MIN_FRAME + 2,
                needed: MIN_FRAME + 40
            })
        );
    }

    #[test]
    fn garbage_without_delimiter_overflows_then_resyncs() {
        let mut d = Decoder::new();
        let mut errors = [None; 4];
        let mut frames = [(Kind::State, 0, 0); 4];
        let noise = [0x5Au8; 3 * MAX_ENCODED];
        let (nf, ne) = decode_all(&mut d, &noise, &mut frames, &mut errors);
        assert_eq!((nf, ne), (0, 0));
        let (out, n) = encode(Kind::Heartbeat, 3, &PAYLOAD);
        let (nf, ne) = decode_all(&mut d, out.get(..n).unwrap_or(&[]), &mut frames, &mut errors);
        assert_eq!((nf, ne), (1, 1));
        assert_eq!(errors[0], Some(LinkError::FrameTooLong { max: MAX_FRAME }));
        assert_eq!(frames[0], (Kind::Heartbeat, 3, PAYLOAD.len()));
    }

    #[test]
    fn idle_delimiters_and_tiny_chunks() {
        let mut d = Decoder::new();
        let mut errors = [None; 4];
        let mut frames = [(Kind::State, 0, 0); 4];
        let (nf, ne) = decode_all(&mut d, &[0, 0, 0, 0], &mut frames, &mut errors);
        assert_eq!((nf, ne), (0, 0));
        let (nf, ne) = decode_all(&mut d, &[0x01, 0], &mut frames, &mut errors);
        assert_eq!((nf, ne), (0, 1));
        assert_eq!(
            errors[0],
            Some(LinkError::Truncated {
                got: 0,
                needed: MIN_FRAME
            })
        );
        assert_eq!(d.last_chunk_len(), 1);
    }

    #[test]
    fn kind_codes_round_trip() {
        for k in Kind::ALL {
            assert_eq!(Kind::from_code(k.code()), Some(k));
        }
        assert_eq!(Kind::from_code(0), None);
        assert_eq!(Kind::from_code(5), None);
    }
}
