//! The board link: a versioned, framed, checksummed message protocol between
//! the simulation board and the controller (and between a host plant and the
//! QEMU controller in processor-in-the-loop runs), over any byte stream.
//!
//! - [`crc`] — CRC-32/ISO-HDLC, with why it and not CRC-16;
//! - [`frame`] — the frame (version, kind, sequence, length, payload, CRC),
//!   COBS between `0x00` delimiters, [`encode_frame`] and the streaming
//!   [`Decoder`];
//! - [`message`] — [`State`] (out), [`Plan`] and [`Answer`] (back),
//!   [`Heartbeat`] (both ways), little-endian and checked;
//! - [`seq`] — serial-number order with wrap-around and the duplicate window;
//! - [`stats`] — [`LinkStats`], what was accepted and what rejected;
//! - [`session`] — [`Sender`] and [`Receiver`] (sequence, statistics,
//!   timeouts on a caller's clock);
//! - [`keeper`] — [`PlanKeeper`], the last valid plan on the plant side.
//!
//! A corrupted, cut, oversized, duplicated, reordered or missing frame is
//! detected and counted, never applied, never a panic. Nothing allocates or
//! touches hardware; the same bytes in give the same results everywhere.
//!
//! ```
//! use firmware::link::{MAX_ENCODED, Message, Receiver, Sender, State};
//!
//! let state = State {
//!     t: 1.0, x: 0.0, z: 100.0, vx: 0.0, vz: -5.0, mass: 20.0, phase: 2, flags: 0,
//!     plan_start: 0.0, arrival: 0.0, rx_next: 0, cone_share: -1.0,
//! };
//! let mut tx = Sender::new(0);
//! let mut wire = [0u8; MAX_ENCODED];
//! let n = tx.encode(&Message::State(state), &mut wire)?;
//!
//! let mut rx = Receiver::new(50_000); // 50 ms timeout
//! let (_, got) = rx.feed(&wire[..n], 0);
//! assert_eq!(got.map(|a| a.message), Some(Message::State(state)));
//! assert_eq!(rx.stats().accepted, 1);
//! # Ok::<(), firmware::link::LinkError>(())
//! ```

pub mod crc;
pub mod error;
pub mod frame;
pub mod keeper;
pub mod message;
pub mod seq;
pub mod session;
pub mod stats;

pub use error::LinkError;
pub use frame::{Decoder, Frame, Kind, MAX_ENCODED, MAX_FRAME, VERSION, encode_frame};
pub use keeper::{Command, Hold, PlanKeeper};
pub use message::{ANSWER_LEN, Answer, Heartbeat, MAX_PAYLOAD, Message, PLAN_MAX, Plan, State};
pub use session::{Accepted, LinkState, Receiver, Sender};
pub use stats::LinkStats;
