//! One direction of the link at each end: the [`Sender`] numbers and frames
//! messages, the [`Receiver`] decodes the byte stream, checks every frame and
//! its sequence number, keeps the [`LinkStats`] and watches for silence.
//!
//! Time is whatever the caller passes as `now_us` (a board timer, the
//! simulation clock, a QEMU instruction count): nothing here reads hardware,
//! so both boards, the host and the QEMU processor-in-the-loop run the same
//! code with the same results.

use super::error::LinkError;
use super::frame::Decoder;
use super::message::{Heartbeat, Message};
use super::seq::{SeqWindow, Verdict};
use super::stats::LinkStats;

/// Numbers outgoing messages: one sequence per direction, every kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Sender {
    next_seq: u32,
}

impl Sender {
    /// A sender whose first frame carries `first_seq`.
    pub const fn new(first_seq: u32) -> Self {
        Sender { next_seq: first_seq }
    }

    /// Sequence number of the next frame.
    pub const fn next_seq(&self) -> u32 {
        self.next_seq
    }

    /// Jumps to `expected` when the peer expects a later number than this
    /// sender's next one: it accepted frames of an earlier life of this end
    /// (this end restarted, its count began again), and would take the new
    /// ones as old. Returns whether it jumped. A peer never expects a number
    /// this end has not sent, so without a restart nothing changes.
    pub fn catch_up(&mut self, expected: u32) -> bool {
        let jump = super::seq::seq_newer(expected, self.next_seq);
        if jump {
            self.next_seq = expected;
        }
        jump
    }

    /// Encodes `message` as the next frame into `out` (size it with
    /// [`MAX_ENCODED`](super::MAX_ENCODED)); returns the wire length. The
    /// sequence number advances only when a frame was written.
    pub fn encode(&mut self, message: &Message, out: &mut [u8]) -> Result<usize, LinkError> {
        let n = message.encode_frame(self.next_seq, out)?;
        self.next_seq = self.next_seq.wrapping_add(1);
        Ok(n)
    }
}

/// A message the receiver accepted: new, intact, valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accepted {
    /// Its sequence number.
    pub seq: u32,
    /// The message.
    pub message: Message,
}

/// Whether the peer is being heard.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkState {
    /// No frame accepted yet.
    Waiting,
    /// The last frame was accepted no longer than the timeout ago.
    Up,
    /// Silent for longer than the timeout.
    TimedOut,
}

/// The receiving end of one direction.
#[derive(Clone, Debug)]
pub struct Receiver {
    decoder: Decoder,
    window: SeqWindow,
    stats: LinkStats,
    timeout_us: u64,
    last_rx_us: Option<u64>,
    timed_out: bool,
    last_error: Option<LinkError>,
}

impl Receiver {
    /// A receiver that declares the link timed out after `timeout_us`
    /// without an accepted frame.
    pub const fn new(timeout_us: u64) -> Self {
        Receiver {
            decoder: Decoder::new(),
            window: SeqWindow::new(),
            stats: LinkStats::new(),
            timeout_us,
            last_rx_us: None,
            timed_out: false,
            last_error: None,
        }
    }

    /// The counters.
    pub const fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The most recent rejection, for a log line.
    pub const fn last_error(&self) -> Option<LinkError> {
        self.last_error
    }

    /// Newest accepted sequence number.
    pub const fn last_seq(&self) -> Option<u32> {
        self.window.last()
    }

    /// This end's view of the link as a [`Heartbeat`] at `uptime_us`.
    pub fn heartbeat(&self, uptime_us: u64) -> Heartbeat {
        let s = &self.stats;
        Heartbeat {
            uptime_us,
            rx_ok: s.accepted,
            rx_rejected: s.rejected(),
            rx_missing: s.missing,
            rx_timeouts: s.timeouts,
            last_rx_seq: self.last_seq().unwrap_or(0),
            // the board's to fill in: the session cannot see the stack,
            // nor memory that outlives a reset
            stack_peak: 0,
            boots: 0,
        }
    }

    /// Time of the last accepted frame.
    pub const fn last_rx_us(&self) -> Option<u64> {
        self.last_rx_us
    }

    /// Feeds one received byte at time `now_us`; returns the message it
    /// completed, if that message is accepted.
    pub fn push(&mut self, byte: u8, now_us: u64) -> Option<Accepted> {
        let event = match self.decoder.push(byte)? {
            Ok(frame) => Message::decode(&frame).map(|m| (frame.seq, m)),
            Err(e) => Err(e),
        };
        self.settle(event, now_us)
    }

    /// Feeds bytes until one message is accepted; returns how many bytes were
    /// consumed and that message. Call again with the rest.
    pub fn feed(&mut self, bytes: &[u8], now_us: u64) -> (usize, Option<Accepted>) {
        let mut used = 0;
        while let Some(rest) = bytes.get(used..).filter(|r| !r.is_empty()) {
            let (n, event) = self.decoder.feed(rest);
            used += n;
            let event = match event {
                None => return (used, None),
                Some(Ok(frame)) => Message::decode(&frame).map(|m| (frame.seq, m)),
                Some(Err(e)) => Err(e),
            };
            if let Some(accepted) = self.settle(event, now_us) {
                return (used, Some(accepted));
            }
        }
        (used, None)
    }

    /// Sequence and statistics for a completed chunk.
    fn settle(&mut self, event: Result<(u32, Message), LinkError>, now_us: u64) -> Option<Accepted> {
        let (seq, message) = match event {
            Ok(ok) => ok,
            Err(e) => {
                self.stats.record_error(&e, self.decoder.last_chunk_len());
                self.last_error = Some(e);
                return None;
            }
        };
        match self.window.check(seq) {
            Verdict::New { skipped } => self.stats.bump_accepted(skipped),
            Verdict::Resync => self.stats.bump_resync(),
            Verdict::Duplicate => {
                self.stats.bump_duplicate();
                return None;
            }
            Verdict::Late => {
                self.stats.bump_late();
                return None;
            }
        }
        self.last_rx_us = Some(now_us);
        self.timed_out = false;
        Some(Accepted { seq, message })
    }

    /// The link state at `now_us`; counts a timeout once when the link goes
    /// silent. Call it every control cycle.
    pub fn poll(&mut self, now_us: u64) -> LinkState {
        let Some(last) = self.last_rx_us else {
            return LinkState::Waiting;
        };
        if now_us.saturating_sub(last) > self.timeout_us {
            if !self.timed_out {
                self.timed_out = true;
                self.stats.bump_timeout();
            }
            LinkState::TimedOut
        } else {
            LinkState::Up
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::frame::{Kind, MAX_ENCODED, encode_frame};
    use super::super::message::{Heartbeat, STATE_LEN, State};
    use super::*;

    fn state(t: f64) -> Message {
        Message::State(State {
            t,
            x: 1.0,
            z: 2.0,
            vx: 3.0,
            vz: 4.0,
            mass: 5.0,
            phase: 0,
            flags: 0,
            plan_start: 0.0,
            arrival: 0.0,
            rx_next: 0,
            cone_share: -1.0,
        })
    }

    /// Sends `m` with `seq` through `rx`; the accepted message, if any.
    fn deliver(rx: &mut Receiver, seq: u32, m: &Message, now: u64) -> Option<Accepted> {
        let mut wire = [0u8; MAX_ENCODED];
        let mut tx = Sender::new(seq);
        let n = tx.encode(m, &mut wire).unwrap_or(0);
        assert!(n > 0);
        let mut got = None;
        for &b in wire.get(..n).unwrap_or(&[]) {
            if let Some(a) = rx.push(b, now) {
                got = Some(a);
            }
        }
        got
    }

    #[test]
    fn sender_numbers_frames_and_wraps() {
        let mut tx = Sender::new(u32::MAX);
        let mut wire = [0u8; MAX_ENCODED];
        let mut rx = Receiver::new(1000);
        for k in 0..4u32 {
            let r = tx.encode(&state(f64::from(k)), &mut wire);
            assert!(r.is_ok(), "encode: {r:?}");
            let n = r.unwrap_or(0);
            let (used, got) = rx.feed(wire.get(..n).unwrap_or(&[]), 0);
            assert_eq!(used, n);
            assert_eq!(got.map(|a| a.seq), Some(u32::MAX.wrapping_add(k)));
        }
        assert_eq!(tx.next_seq(), 3);
        assert_eq!(rx.stats().accepted, 4);
        assert_eq!(rx.stats().late, 0);
        assert_eq!(rx.stats().missing, 0);
    }

    #[test]
    fn a_restarted_sender_catches_up_with_what_its_peer_expects() {
        let mut tx = Sender::new(0);
        assert!(!tx.catch_up(0), "nothing accepted yet");
        let mut wire = [0u8; MAX_ENCODED];
        for _ in 0..3 {
            assert!(tx.encode(&state(1.0), &mut wire).is_ok());
        }
        // a peer that lost frames, or has them in flight, expects no more
        for expected in [0, 1, 3] {
            assert!(!tx.catch_up(expected));
            assert_eq!(tx.next_seq(), 3);
        }
        // one that accepted up to 41 from this end's earlier life
        assert!(tx.catch_up(42));
        assert_eq!(tx.next_seq(), 42);
        // across the wrap
        let mut tx = Sender::new(u32::MAX - 1);
        assert!(tx.catch_up(2));
        assert_eq!(tx.next_seq(), 2);
    }

    #[test]
    fn sequence_faults_are_counted_not_applied() {
        let mut rx = Receiver::new(1000);
        assert!(deliver(&mut rx, 10, &state(1.0), 0).is_some());
        assert!(deliver(&mut rx, 10, &state(1.0), 0).is_none()); // duplicate
        assert!(deliver(&mut rx, 13, &state(2.0), 0).is_some()); // 11, 12 missing
        assert!(deliver(&mut rx, 12, &state(3.0), 0).is_none()); // late
        let s = rx.stats();
        assert_eq!((s.accepted, s.duplicates, s.missing, s.late), (2, 1, 2, 1));
        assert_eq!(rx.last_seq(), Some(13));
    }

    #[test]
    fn bad_payload_is_rejected_with_its_bytes_counted() {
        let mut rx = Receiver::new(1000);
        let mut payload = [0u8; STATE_LEN];
        if let Message::State(s) = state(1.0) {
            assert_eq!(s.encode(&mut payload), Ok(STATE_LEN));
        }
        payload[0..8].copy_from_slice(&f64::NAN.to_le_bytes());
        let mut wire = [0u8; MAX_ENCODED];
        let n = encode_frame(Kind::State, 1, &payload, &mut wire).unwrap_or(0);
        let (used, got) = rx.feed(wire.get(..n).unwrap_or(&[]), 0);
        assert_eq!((used, got), (n, None));
        assert_eq!(rx.stats().bad_payload, 1);
        assert_eq!(rx.stats().garbage_bytes as usize, n - 2);
        assert_eq!(rx.last_error(), Some(LinkError::NotFinite { field: "t" }));
        // The sequence number was not consumed: 1 is still new.
        assert!(deliver(&mut rx, 1, &state(1.0), 0).is_some());
    }

    #[test]
    fn feed_returns_each_accepted_message() {
        let mut wire = [0u8; 4 * MAX_ENCODED];
        let mut tx = Sender::new(0);
        let mut len = 0;
        for m in [state(1.0), Message::Heartbeat(Heartbeat::default()), state(2.0)] {
            let rest = wire.get_mut(len..).unwrap_or(&mut []);
            len += tx.encode(&m, rest).unwrap_or(0);
        }
        let mut rx = Receiver::new(1000);
        let mut bytes = wire.get(..len).unwrap_or(&[]);
        let mut seqs = [u32::MAX; 3];
        let mut k = 0;
        while !bytes.is_empty() {
            let (n, got) = rx.feed(bytes, 0);
            bytes = bytes.get(n..).unwrap_or(&[]);
            if let (Some(a), Some(slot)) = (got, seqs.get_mut(k)) {
                *slot = a.seq;
                k += 1;
            }
        }
        assert_eq!(seqs, [0, 1, 2]);
    }

    #[test]
    fn timeouts_are_counted_once_per_silence() {
        let mut rx = Receiver::new(100);
        assert_eq!(rx.poll(1_000_000), LinkState::Waiting);
        assert!(deliver(&mut rx, 0, &state(0.0), 1000).is_some());
        assert_eq!(rx.poll(1100), LinkState::Up);
        assert_eq!(rx.poll(1101), LinkState::TimedOut);
        assert_eq!(rx.poll(5000), LinkState::TimedOut);
        assert_eq!(rx.stats().timeouts, 1);
        assert!(deliver(&mut rx, 1, &state(0.0), 6000).is_some());
        assert_eq!(rx.poll(6050), LinkState::Up);
        assert_eq!(rx.poll(500), LinkState::Up); // a clock going backwards is no silence
        assert_eq!(rx.poll(7000), LinkState::TimedOut);
        assert_eq!(rx.stats().timeouts, 2);
    }
}
