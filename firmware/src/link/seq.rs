//! Sequence numbers: serial-number arithmetic (RFC 1982) over `u32`, and a
//! sliding window that tells a new frame from a duplicate or a late one.
//!
//! `a` is newer than `b` when `a − b (mod 2³²)` is in `1 .. 2³¹`: the counter
//! wraps from `u32::MAX` to 0 without looking like a jump backwards. The
//! window remembers which of the last [`WINDOW`] sequence numbers were
//! accepted (as IPsec's anti-replay window does), so a repeated frame counts
//! as a duplicate and an older, never-seen one as late (reordered).

/// How many sequence numbers behind the newest the window remembers.
pub const WINDOW: u32 = 64;

/// Consecutive old frames (late or repeated) after which the tracker
/// assumes the peer restarted (its counter began again) and follows it.
/// Reordering or duplication on a serial line never produces that many in
/// a row; a rebooted controller always does — as repeats when it restarts
/// within [`WINDOW`] frames of its old counter, as late frames after that.
pub const RESYNC_AFTER: u32 = 16;

/// Whether `a` comes after `b` in serial-number order.
pub const fn seq_newer(a: u32, b: u32) -> bool {
    let d = a.wrapping_sub(b);
    d != 0 && d < 1 << 31
}

/// How a sequence number relates to what was accepted before.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Newer than every accepted one; `skipped` numbers in between never
    /// arrived (yet).
    New {
        /// Sequence numbers jumped over.
        skipped: u32,
    },
    /// Accepted before: a repeated frame.
    Duplicate,
    /// Older than the newest accepted and not accepted before: reordered or
    /// stale. Never applied.
    Late,
    /// Old (late or repeated) again and again: the peer restarted; accept
    /// and follow it.
    Resync,
}

/// The receiver's memory of accepted sequence numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SeqWindow {
    last: Option<u32>,
    /// Bit `i`: `last − i` was accepted.
    seen: u64,
    /// Old (late or repeated) frames in a row.
    old_run: u32,
}

impl SeqWindow {
    /// A window that has accepted nothing.
    pub const fn new() -> Self {
        SeqWindow {
            last: None,
            seen: 0,
            old_run: 0,
        }
    }

    /// The newest accepted sequence number.
    pub const fn last(&self) -> Option<u32> {
        self.last
    }

    /// Classifies `seq` without changing anything.
    pub fn classify(&self, seq: u32) -> Verdict {
        let Some(last) = self.last else {
            return Verdict::New { skipped: 0 };
        };
        if seq_newer(seq, last) {
            return Verdict::New {
                skipped: seq.wrapping_sub(last).wrapping_sub(1),
            };
        }
        let back = last.wrapping_sub(seq);
        if self.old_run.saturating_add(1) >= RESYNC_AFTER {
            Verdict::Resync
        } else if back < WINDOW && (self.seen >> back) & 1 == 1 {
            Verdict::Duplicate
        } else {
            Verdict::Late
        }
    }

    /// Classifies `seq` and records it; the frame may be applied only when
    /// the verdict is [`Verdict::New`] or [`Verdict::Resync`].
    pub fn check(&mut self, seq: u32) -> Verdict {
        let verdict = self.classify(seq);
        match verdict {
            Verdict::New { .. } => {
                let shift = self.last.map_or(u32::MAX, |last| seq.wrapping_sub(last));
                self.seen = if shift < WINDOW { (self.seen << shift) | 1 } else { 1 };
                self.last = Some(seq);
                self.old_run = 0;
            }
            Verdict::Resync => {
                self.seen = 1;
                self.last = Some(seq);
                self.old_run = 0;
            }
            Verdict::Late | Verdict::Duplicate => self.old_run = self.old_run.saturating_add(1),
        }
        verdict
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serial_order_wraps() {
        assert!(seq_newer(1, 0));
        assert!(seq_newer(0, u32::MAX));
        assert!(seq_newer(5, u32::MAX - 5));
        assert!(!seq_newer(u32::MAX, 0));
        assert!(!seq_newer(7, 7));
        assert!(seq_newer((1 << 31) - 1, 0));
        assert!(!seq_newer(1 << 31, 0));
    }

    #[test]
    fn in_order_across_the_wrap() {
        let mut w = SeqWindow::new();
        let mut seq = u32::MAX - 3;
        for _ in 0..10 {
            assert_eq!(w.check(seq), Verdict::New { skipped: 0 }, "seq {seq}");
            seq = seq.wrapping_add(1);
        }
        assert_eq!(w.last(), Some(5));
    }

    #[test]
    fn gaps_duplicates_and_late_frames() {
        let mut w = SeqWindow::new();
        assert_eq!(w.check(u32::MAX - 1), Verdict::New { skipped: 0 });
        assert_eq!(w.check(2), Verdict::New { skipped: 3 }); // MAX, 0, 1 skipped
        assert_eq!(w.check(2), Verdict::Duplicate);
        assert_eq!(w.check(u32::MAX - 1), Verdict::Duplicate);
        assert_eq!(w.check(0), Verdict::Late);
        assert_eq!(w.check(0), Verdict::Late); // never accepted, so still late
        assert_eq!(w.check(3), Verdict::New { skipped: 0 });
        assert_eq!(w.check(3 + WINDOW + 10), Verdict::New { skipped: WINDOW + 9 });
        assert_eq!(w.check(3), Verdict::Late); // fell out of the window
        assert_eq!(w.last(), Some(3 + WINDOW + 10));
    }

    /// A window that accepted `before`, then a peer restarted at 0 whose
    /// first `RESYNC_AFTER - 1` numbers come as `old`, then the resync.
    fn restarted(before: core::ops::Range<u32>, old: Verdict) -> SeqWindow {
        let mut w = SeqWindow::new();
        for seq in before {
            assert!(matches!(w.check(seq), Verdict::New { .. }));
        }
        for seq in 0..RESYNC_AFTER - 1 {
            assert_eq!(w.check(seq), old);
        }
        assert_eq!(w.check(RESYNC_AFTER - 1), Verdict::Resync);
        assert_eq!(w.check(RESYNC_AFTER), Verdict::New { skipped: 0 });
        w
    }

    #[test]
    fn a_restarted_peer_is_followed() {
        let mut w = restarted(1000..1100, Verdict::Late);
        assert_eq!(w.check(RESYNC_AFTER - 1), Verdict::Duplicate);
    }

    #[test]
    fn a_peer_restarted_within_the_window_is_followed() {
        // its new numbers are ones the window saw accepted: repeats
        let mut w = restarted(0..40, Verdict::Duplicate);
        // the old counter's frames are forgotten: late now; a new frame
        // ends the run of old ones
        assert_eq!(w.check(3), Verdict::Late);
        assert_eq!(w.check(RESYNC_AFTER), Verdict::Duplicate);
        assert_eq!(w.check(RESYNC_AFTER + 1), Verdict::New { skipped: 0 });
    }
}
