//! What can go wrong on the link, with messages a person can act on.

use core::fmt;

use super::frame::Kind;

/// An encoding or decoding failure. A received frame that fails any check is
/// reported with one of these, counted in [`LinkStats`](super::LinkStats) and
/// never applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkError {
    /// The caller's output buffer cannot hold the encoded frame.
    BufferTooSmall {
        /// Bytes the frame needs.
        needed: usize,
        /// Bytes the buffer has.
        available: usize,
    },
    /// A payload longer than any message this protocol version defines.
    PayloadTooLong {
        /// Payload length, bytes.
        len: usize,
        /// Longest allowed payload, bytes.
        max: usize,
    },
    /// A received frame overflowed the decoder's buffer (a lost delimiter or
    /// line noise); its bytes were discarded up to the next delimiter.
    FrameTooLong {
        /// Longest frame the decoder holds (unstuffed bytes).
        max: usize,
    },
    /// A frame ended before its header, payload or checksum was complete
    /// (a cut frame).
    Truncated {
        /// Unstuffed bytes received.
        got: usize,
        /// Bytes the frame needed (its header's claim, or the minimum frame).
        needed: usize,
    },
    /// The checksum does not match: the frame was corrupted on the line.
    Checksum {
        /// CRC carried by the frame.
        received: u32,
        /// CRC computed over the received bytes.
        computed: u32,
    },
    /// A valid frame from a peer speaking another protocol version.
    Version {
        /// Version in the frame.
        received: u8,
        /// Version this firmware speaks.
        supported: u8,
    },
    /// A valid frame of a message kind this firmware does not know.
    UnknownKind(u8),
    /// A checksummed frame whose header length disagrees with its size: a
    /// sender bug, not line noise.
    LengthMismatch {
        /// Payload length in the header.
        declared: usize,
        /// Payload bytes actually present.
        actual: usize,
    },
    /// A payload of the wrong size for its message kind.
    PayloadLength {
        /// The message kind.
        kind: Kind,
        /// Payload length received.
        got: usize,
        /// Payload length the kind requires.
        expected: usize,
    },
    /// A plan claiming more thrust samples than [`PLAN_MAX`](super::PLAN_MAX).
    TooManySamples {
        /// Samples claimed.
        count: usize,
        /// Most samples a plan carries.
        max: usize,
    },
    /// A NaN or infinite number in a message field.
    NotFinite {
        /// The field.
        field: &'static str,
    },
    /// A finite number outside its meaningful range (a negative mass, a
    /// non-positive plan step).
    OutOfRange {
        /// The field.
        field: &'static str,
    },
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LinkError::BufferTooSmall { needed, available } => write!(
                f,
                "output buffer too small: the frame needs {needed} bytes, the buffer has {available} \
                 (size it with link::MAX_ENCODED)"
            ),
            LinkError::PayloadTooLong { len, max } => {
                write!(
                    f,
                    "payload of {len} bytes is longer than the protocol's maximum of {max}"
                )
            }
            LinkError::FrameTooLong { max } => write!(
                f,
                "frame longer than {max} bytes discarded: a delimiter was lost or the line carries noise"
            ),
            LinkError::Truncated { got, needed } => write!(
                f,
                "frame cut short: {got} of {needed} bytes arrived (check the serial line and its baud rate)"
            ),
            LinkError::Checksum { received, computed } => write!(
                f,
                "checksum mismatch (frame says {received:#010x}, bytes give {computed:#010x}): \
                 the frame was corrupted on the line"
            ),
            LinkError::Version { received, supported } => write!(
                f,
                "peer speaks link protocol version {received}, this firmware speaks {supported}: \
                 flash both boards from the same build"
            ),
            LinkError::UnknownKind(kind) => write!(
                f,
                "unknown message kind {kind}: the peer runs newer or different firmware"
            ),
            LinkError::LengthMismatch { declared, actual } => write!(
                f,
                "header declares a {declared}-byte payload but {actual} bytes arrived under a valid checksum: \
                 the sender is broken"
            ),
            LinkError::PayloadLength { kind, got, expected } => write!(
                f,
                "{} payload of {got} bytes, expected {expected}: the peer encodes this message differently",
                kind.name()
            ),
            LinkError::TooManySamples { count, max } => {
                write!(f, "plan with {count} thrust samples, at most {max} fit in a frame")
            }
            LinkError::NotFinite { field } => {
                write!(
                    f,
                    "field `{field}` is NaN or infinite: the message was rejected, not applied"
                )
            }
            LinkError::OutOfRange { field } => {
                write!(
                    f,
                    "field `{field}` is out of range: the message was rejected, not applied"
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::fmt::Write;

    /// A fixed-capacity `fmt::Write` sink (no alloc in this crate).
    struct Buf {
        bytes: [u8; 256],
        len: usize,
    }

    impl Write for Buf {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            for &b in s.as_bytes() {
                let slot = self.bytes.get_mut(self.len).ok_or(fmt::Error)?;
                *slot = b;
                self.len += 1;
            }
            Ok(())
        }
    }

    fn render(e: LinkError) -> Buf {
        let mut buf = Buf {
            bytes: [0; 256],
            len: 0,
        };
        assert!(write!(buf, "{e}").is_ok(), "message of {e:?} does not fit in 256 bytes");
        buf
    }

    fn contains(buf: &Buf, needle: &str) -> bool {
        let hay = buf.bytes.get(..buf.len).unwrap_or(&[]);
        hay.windows(needle.len()).any(|w| w == needle.as_bytes())
    }

    #[test]
    fn messages_name_the_numbers() {
        let m = render(LinkError::Checksum {
            received: 0xDEAD_BEEF,
            computed: 1,
        });
        assert!(contains(&m, "0xdeadbeef"));
        assert!(contains(&m, "corrupted"));
        let m = render(LinkError::Version {
            received: 7,
            supported: 1,
        });
        assert!(contains(&m, "version 7"));
        let m = render(LinkError::PayloadLength {
            kind: Kind::State,
            got: 3,
            expected: 50,
        });
        assert!(contains(&m, "state payload of 3 bytes, expected 50"));
        let m = render(LinkError::NotFinite { field: "mass" });
        assert!(contains(&m, "`mass`"));
    }
}
