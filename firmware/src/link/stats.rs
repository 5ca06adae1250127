//! Link statistics: what arrived, what was rejected and why.

use super::error::LinkError;

/// Counters of one receiving direction. All saturate at `u32::MAX`.
///
/// Every chunk of bytes between two delimiters ends in exactly one of:
/// a rejection (`checksum` … `bad_payload`, its bytes added to
/// `garbage_bytes`), `duplicates`, `late`, or `accepted` (which includes
/// `resyncs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Frames applied: valid, new, with a valid payload.
    pub accepted: u32,
    /// Frames whose CRC did not match (corrupted on the line).
    pub checksum: u32,
    /// Frames cut short (shorter than their header or the minimum frame).
    pub truncated: u32,
    /// Chunks longer than any frame (a lost delimiter, noise).
    pub too_long: u32,
    /// Valid frames of another protocol version.
    pub bad_version: u32,
    /// Valid frames of an unknown message kind.
    pub unknown_kind: u32,
    /// Valid frames whose header length disagrees with their size.
    pub bad_length: u32,
    /// Valid frames whose payload failed its checks (wrong size, NaN or
    /// infinite number, out of range).
    pub bad_payload: u32,
    /// Wire bytes of every rejected chunk: garbage skipped while
    /// resynchronising, corrupted and cut frames included.
    pub garbage_bytes: u32,
    /// Valid frames whose sequence number was accepted before.
    pub duplicates: u32,
    /// Valid frames older than the newest accepted and never accepted
    /// (reordered or stale): never applied.
    pub late: u32,
    /// Sequence numbers skipped over by accepted frames (lost frames, and
    /// frames rejected or arriving late).
    pub missing: u32,
    /// Times the receiver followed a peer whose counter restarted.
    pub resyncs: u32,
    /// Times the link went silent for longer than the timeout.
    pub timeouts: u32,
}

fn bump(counter: &mut u32, by: u32) {
    *counter = counter.saturating_add(by);
}

impl LinkStats {
    /// All counters zero.
    pub const fn new() -> Self {
        LinkStats {
            accepted: 0,
            checksum: 0,
            truncated: 0,
            too_long: 0,
            bad_version: 0,
            unknown_kind: 0,
            bad_length: 0,
            bad_payload: 0,
            garbage_bytes: 0,
            duplicates: 0,
            late: 0,
            missing: 0,
            resyncs: 0,
            timeouts: 0,
        }
    }

    /// Frames and chunks rejected for any reason of form or content.
    pub fn rejected(&self) -> u32 {
        [
            self.checksum,
            self.truncated,
            self.too_long,
            self.bad_version,
            self.unknown_kind,
            self.bad_length,
            self.bad_payload,
        ]
        .iter()
        .fold(0u32, |a, &b| a.saturating_add(b))
    }

    /// Frames that passed the frame checks (CRC, version, kind, length):
    /// exactly the frames that crossed the line intact.
    pub fn valid_frames(&self) -> u32 {
        [self.accepted, self.bad_payload, self.duplicates, self.late]
            .iter()
            .fold(0u32, |a, &b| a.saturating_add(b))
    }

    /// Counts a rejected chunk of `wire_bytes` bytes.
    pub fn record_error(&mut self, error: &LinkError, wire_bytes: usize) {
        let counter = match error {
            LinkError::Checksum { .. } => &mut self.checksum,
            LinkError::Truncated { .. } => &mut self.truncated,
            LinkError::FrameTooLong { .. } => &mut self.too_long,
            LinkError::Version { .. } => &mut self.bad_version,
            LinkError::UnknownKind(_) => &mut self.unknown_kind,
            LinkError::LengthMismatch { .. } => &mut self.bad_length,
            LinkError::PayloadLength { .. }
            | LinkError::TooManySamples { .. }
            | LinkError::NotFinite { .. }
            | LinkError::OutOfRange { .. }
            | LinkError::BufferTooSmall { .. }
            | LinkError::PayloadTooLong { .. } => &mut self.bad_payload,
        };
        bump(counter, 1);
        bump(&mut self.garbage_bytes, u32::try_from(wire_bytes).unwrap_or(u32::MAX));
    }

    pub(super) fn bump_accepted(&mut self, skipped: u32) {
        bump(&mut self.accepted, 1);
        bump(&mut self.missing, skipped);
    }

    pub(super) fn bump_duplicate(&mut self) {
        bump(&mut self.duplicates, 1);
    }

    pub(super) fn bump_late(&mut self) {
        bump(&mut self.late, 1);
    }

    pub(super) fn bump_resync(&mut self) {
        bump(&mut self.accepted, 1);
        bump(&mut self.resyncs, 1);
    }

    pub(super) fn bump_timeout(&mut self) {
        bump(&mut self.timeouts, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_land_in_their_counter() {
        let mut s = LinkStats::new();
        s.record_error(
            &LinkError::Checksum {
                received: 1,
                computed: 2,
            },
            30,
        );
        s.record_error(&LinkError::Truncated { got: 3, needed: 12 }, 4);
        s.record_error(&LinkError::NotFinite { field: "x" }, 60);
        assert_eq!((s.checksum, s.truncated, s.bad_payload), (1, 1, 1));
        assert_eq!(s.garbage_bytes, 94);
        assert_eq!(s.rejected(), 3);
        assert_eq!(s.valid_frames(), 1);
        s.bump_accepted(4);
        assert_eq!((s.accepted, s.missing), (1, 4));
    }

    #[test]
    fn counters_saturate() {
        let mut s = LinkStats {
            checksum: u32::MAX,
            ..LinkStats::new()
        };
        s.record_error(
            &LinkError::Checksum {
                received: 1,
                computed: 2,
            },
            usize::MAX,
        );
        assert_eq!(s.checksum, u32::MAX);
        assert_eq!(s.garbage_bytes, u32::MAX);
        assert_eq!(s.rejected(), u32::MAX);
    }
}
