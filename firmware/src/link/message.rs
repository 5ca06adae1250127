//! The typed messages and their payloads: explicit little-endian fields, no
//! padding, no `unsafe`. Decoding checks the length and that every float is
//! finite (and in range where a range is obvious); a message that fails is an
//! error, never a value.
//!
//! | kind | payload bytes |
//! |---|---|
//! | [`State`] | [`STATE_LEN`] = 50 |
//! | [`Plan`] | [`PLAN_HEAD_LEN`] + 16 × samples = 32 .. [`MAX_PAYLOAD`] (544) |
//! | [`Heartbeat`] | [`HEARTBEAT_LEN`] = 28 |

use super::error::LinkError;
use super::frame::{Frame, Kind, encode_frame};

/// Most thrust samples one plan frame carries.
///
/// The controller sends only the window the plant flies before the next
/// plan can arrive (a few solve periods, not the whole horizon): at
/// 115 200 baud a 32-sample frame (~560 bytes) takes ~49 ms on the line.
pub const PLAN_MAX: usize = 32;

/// Payload bytes of a [`State`].
pub const STATE_LEN: usize = 50;

/// Payload bytes of a [`Plan`] before its samples.
pub const PLAN_HEAD_LEN: usize = 32;

/// Payload bytes per plan sample (Tx, Tz as f64).
pub const PLAN_SAMPLE_LEN: usize = 16;

/// Payload bytes of a [`Heartbeat`].
pub const HEARTBEAT_LEN: usize = 28;

/// Longest payload: a full plan.
pub const MAX_PAYLOAD: usize = PLAN_HEAD_LEN + PLAN_SAMPLE_LEN * PLAN_MAX;

/// Simulation board → controller: the plant state at sim time `t`.
///
/// Layout: `t` @0, `x` @8, `z` @16, `vx` @24, `vz` @32, `mass` @40 (f64),
/// `phase` @48, `flags` @49 (u8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Simulation time, s.
    pub t: f64,
    /// Horizontal position, m.
    pub x: f64,
    /// Altitude, m.
    pub z: f64,
    /// Horizontal velocity, m/s.
    pub vx: f64,
    /// Vertical velocity, m/s.
    pub vz: f64,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Flight phase code (the guidance's `Phase` as the boards agree on it:
    /// 0 launch, 1 coast, 2 landing); opaque to the link.
    pub phase: u8,
    /// Event flags (touchdown, apogee, …), opaque to the link.
    pub flags: u8,
}

/// Controller → simulation board: a thrust plan and the solve that made it.
///
/// Layout: `t0` @0, `dt` @8 (f64), `state_seq` @16 (u32), `cycles` @20 (u64),
/// `iterations` @28 (u16), `status` @30 (u8), sample count @31 (u8), then
/// the samples `(Tx, Tz)` as f64 pairs from @32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Simulation time of the first sample, s.
    pub t0: f64,
    /// Time between samples (zero-order hold), s (> 0).
    pub dt: f64,
    /// Sequence number of the [`State`] frame the solve started from (the
    /// plant measures the loop latency with it).
    pub state_seq: u32,
    /// Cycles the solve took (on QEMU an instruction-count estimate).
    pub cycles: u64,
    /// Interior-point iterations.
    pub iterations: u16,
    /// Solver status code, opaque to the link (the controller sends its
    /// solver's status discriminant).
    pub status: u8,
    len: u8,
    thrust: [[f64; 2]; PLAN_MAX],
}

/// Either way: liveness and the sender's view of the link.
///
/// Layout: `uptime_us` @0 (u64), `rx_ok` @8, `rx_rejected` @12, `rx_missing`
/// @16, `rx_timeouts` @20, `last_rx_seq` @24 (u32).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Heartbeat {
    /// Sender's uptime, µs.
    pub uptime_us: u64,
    /// Frames the sender accepted (its [`LinkStats::accepted`](super::LinkStats::accepted), truncated to u32).
    pub rx_ok: u32,
    /// Frames or chunks the sender rejected ([`LinkStats::rejected`](super::LinkStats::rejected)).
    pub rx_rejected: u32,
    /// Sequence numbers the sender saw skipped ([`LinkStats::missing`](super::LinkStats::missing)).
    pub rx_missing: u32,
    /// Receive timeouts at the sender ([`LinkStats::timeouts`](super::LinkStats::timeouts)).
    pub rx_timeouts: u32,
    /// Last sequence number the sender accepted (0 before any).
    pub last_rx_seq: u32,
}

/// Any message.
///
/// As large as a full [`Plan`] (~560 bytes): without `alloc` there is no box
/// to put the plan in, and a receiver holds one message at a time.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    /// A plant state.
    State(State),
    /// A thrust plan.
    Plan(Plan),
    /// A heartbeat.
    Heartbeat(Heartbeat),
}

/// Checked little-endian writer over a caller's buffer.
struct Writer<'o> {
    out: &'o mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) -> Result<(), LinkError> {
        let needed = self.pos.saturating_add(b.len());
        let too_small = LinkError::BufferTooSmall {
            needed,
            available: self.out.len(),
        };
        // Two steps, so the optimiser sees `dst.len() == b.len()` and drops
        // `copy_from_slice`'s length check (a panic path).
        let rest = self.out.get_mut(self.pos..).ok_or(too_small)?;
        let dst = rest.get_mut(..b.len()).ok_or(too_small)?;
        dst.copy_from_slice(b);
        self.pos = needed;
        Ok(())
    }
    fn f64(&mut self, v: f64) -> Result<(), LinkError> {
        self.bytes(&v.to_le_bytes())
    }
}

/// Little-endian reader; the caller checked the total length first.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        let (head, rest) = self.bytes.split_at_checked(N).unwrap_or((self.bytes, &[]));
        for (o, b) in out.iter_mut().zip(head) {
            *o = *b;
        }
        self.bytes = rest;
        out
    }
    fn u8(&mut self) -> u8 {
        let [b] = self.take::<1>();
        b
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    /// A finite f64, or [`LinkError::NotFinite`] naming `field`.
    fn f64(&mut self, field: &'static str) -> Result<f64, LinkError> {
        let v = f64::from_le_bytes(self.take());
        if v.is_finite() {
            Ok(v)
        } else {
            Err(LinkError::NotFinite { field })
        }
    }
}

fn expect_len(kind: Kind, got: usize, expected: usize) -> Result<(), LinkError> {
    if got == expected {
        Ok(())
    } else {
        Err(LinkError::PayloadLength { kind, got, expected })
    }
}

/// `dt > 0` (false for NaN).
fn dt_positive(dt: f64) -> bool {
    dt > 0.0
}

fn finite(v: f64, field: &'static str) -> Result<(), LinkError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(LinkError::NotFinite { field })
    }
}

impl State {
    /// Checks the fields a receiver checks.
    pub fn validate(&self) -> Result<(), LinkError> {
        finite(self.t, "t")?;
        finite(self.x, "x")?;
        finite(self.z, "z")?;
        finite(self.vx, "vx")?;
        finite(self.vz, "vz")?;
        finite(self.mass, "mass")?;
        if self.mass > 0.0 {
            Ok(())
        } else {
            Err(LinkError::OutOfRange { field: "mass" })
        }
    }

    /// Writes the payload into `out`; returns [`STATE_LEN`].
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        self.validate()?;
        let mut w = Writer { out, pos: 0 };
        for v in [self.t, self.x, self.z, self.vx, self.vz, self.mass] {
            w.f64(v)?;
        }
        w.bytes(&[self.phase, self.flags])?;
        Ok(w.pos)
    }

    /// Reads and checks a payload.
    pub fn decode(payload: &[u8]) -> Result<State, LinkError> {
        expect_len(Kind::State, payload.len(), STATE_LEN)?;
        let mut r = Reader { bytes: payload };
        let s = State {
            t: r.f64("t")?,
            x: r.f64("x")?,
            z: r.f64("z")?,
            vx: r.f64("vx")?,
            vz: r.f64("vz")?,
            mass: r.f64("mass")?,
            phase: r.u8(),
            flags: r.u8(),
        };
        s.validate()?;
        Ok(s)
    }
}

impl Plan {
    /// A plan without samples (t0 = 0, dt = 1 s, everything else zero): a
    /// placeholder that commands nothing.
    pub const EMPTY: Plan = Plan {
        t0: 0.0,
        dt: 1.0,
        state_seq: 0,
        cycles: 0,
        iterations: 0,
        status: 0,
        len: 0,
        thrust: [[0.0; 2]; PLAN_MAX],
    };

    /// A plan of the samples `thrust` (N, x and z) held `dt` each from `t0`.
    /// Errors if there are more than [`PLAN_MAX`] samples or a number is not
    /// finite or `dt` is not positive.
    pub fn new(t0: f64, dt: f64, thrust: &[[f64; 2]]) -> Result<Plan, LinkError> {
        let count = thrust.len();
        let len = u8::try_from(count).ok().filter(|&n| usize::from(n) <= PLAN_MAX);
        let len = len.ok_or(LinkError::TooManySamples { count, max: PLAN_MAX })?;
        let mut samples = [[0.0; 2]; PLAN_MAX];
        for (s, t) in samples.iter_mut().zip(thrust) {
            *s = *t;
        }
        let plan = Plan {
            t0,
            dt,
            state_seq: 0,
            cycles: 0,
            iterations: 0,
            status: 0,
            len,
            thrust: samples,
        };
        plan.validate()?;
        Ok(plan)
    }

    /// The thrust samples (Tx, Tz), N.
    pub fn thrust(&self) -> &[[f64; 2]] {
        self.thrust.get(..usize::from(self.len)).unwrap_or(&[])
    }

    /// Simulation time at the end of the last sample, s.
    pub fn t_end(&self) -> f64 {
        self.t0 + self.dt * f64::from(self.len)
    }

    /// The sample held at time `t` (zero-order hold); `None` before `t0` or
    /// at or after [`t_end`](Self::t_end).
    pub fn thrust_at(&self, t: f64) -> Option<[f64; 2]> {
        let started = t.partial_cmp(&self.t0).is_some_and(|o| o.is_ge());
        if !started || !dt_positive(self.dt) {
            return None;
        }
        let k = libm::floor((t - self.t0) / self.dt);
        if k < f64::from(self.len) {
            self.thrust.get(k as usize).copied()
        } else {
            None
        }
    }

    /// Checks the fields a receiver checks.
    pub fn validate(&self) -> Result<(), LinkError> {
        let count = usize::from(self.len);
        if count > PLAN_MAX {
            return Err(LinkError::TooManySamples { count, max: PLAN_MAX });
        }
        finite(self.t0, "t0")?;
        finite(self.dt, "dt")?;
        if !dt_positive(self.dt) {
            return Err(LinkError::OutOfRange { field: "dt" });
        }
        for [tx, tz] in self.thrust() {
            finite(*tx, "thrust x")?;
            finite(*tz, "thrust z")?;
        }
        Ok(())
    }

    /// Payload bytes of this plan.
    pub fn encoded_len(&self) -> usize {
        PLAN_HEAD_LEN + PLAN_SAMPLE_LEN * usize::from(self.len)
    }

    /// Writes the payload into `out`; returns [`encoded_len`](Self::encoded_len).
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        self.validate()?;
        let mut w = Writer { out, pos: 0 };
        w.f64(self.t0)?;
        w.f64(self.dt)?;
        w.bytes(&self.state_seq.to_le_bytes())?;
        w.bytes(&self.cycles.to_le_bytes())?;
        w.bytes(&self.iterations.to_le_bytes())?;
        w.bytes(&[self.status, self.len])?;
        for [tx, tz] in self.thrust() {
            w.f64(*tx)?;
            w.f64(*tz)?;
        }
        Ok(w.pos)
    }

    /// Reads and checks a payload.
    pub fn decode(payload: &[u8]) -> Result<Plan, LinkError> {
        if payload.len() < PLAN_HEAD_LEN {
            return Err(LinkError::PayloadLength {
                kind: Kind::Plan,
                got: payload.len(),
                expected: PLAN_HEAD_LEN,
            });
        }
        let mut r = Reader { bytes: payload };
        let t0 = r.f64("t0")?;
        let dt = r.f64("dt")?;
        let state_seq = r.u32();
        let cycles = r.u64();
        let iterations = r.u16();
        let status = r.u8();
        let len = r.u8();
        let count = usize::from(len);
        if count > PLAN_MAX {
            return Err(LinkError::TooManySamples { count, max: PLAN_MAX });
        }
        expect_len(Kind::Plan, payload.len(), PLAN_HEAD_LEN + PLAN_SAMPLE_LEN * count)?;
        let mut thrust = [[0.0; 2]; PLAN_MAX];
        for s in thrust.iter_mut().take(count) {
            *s = [r.f64("thrust x")?, r.f64("thrust z")?];
        }
        let plan = Plan {
            t0,
            dt,
            state_seq,
            cycles,
            iterations,
            status,
            len,
            thrust,
        };
        plan.validate()?;
        Ok(plan)
    }
}

impl Heartbeat {
    /// Writes the payload into `out`; returns [`HEARTBEAT_LEN`].
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        let mut w = Writer { out, pos: 0 };
        w.bytes(&self.uptime_us.to_le_bytes())?;
        for v in [
            self.rx_ok,
            self.rx_rejected,
            self.rx_missing,
            self.rx_timeouts,
            self.last_rx_seq,
        ] {
            w.bytes(&v.to_le_bytes())?;
        }
        Ok(w.pos)
    }

    /// Reads and checks a payload.
    pub fn decode(payload: &[u8]) -> Result<Heartbeat, LinkError> {
        expect_len(Kind::Heartbeat, payload.len(), HEARTBEAT_LEN)?;
        let mut r = Reader { bytes: payload };
        Ok(Heartbeat {
            uptime_us: r.u64(),
            rx_ok: r.u32(),
            rx_rejected: r.u32(),
            rx_missing: r.u32(),
            rx_timeouts: r.u32(),
            last_rx_seq: r.u32(),
        })
    }
}

impl Message {
    /// The frame kind that carries this message.
    pub const fn kind(&self) -> Kind {
        match self {
            Message::State(_) => Kind::State,
            Message::Plan(_) => Kind::Plan,
            Message::Heartbeat(_) => Kind::Heartbeat,
        }
    }

    /// Writes the payload into `out`; returns its length.
    pub fn encode_payload(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        match self {
            Message::State(s) => s.encode(out),
            Message::Plan(p) => p.encode(out),
            Message::Heartbeat(h) => h.encode(out),
        }
    }

    /// Encodes a whole frame with sequence number `seq` into `out` (size it
    /// with [`MAX_ENCODED`](super::MAX_ENCODED)); returns the wire length.
    pub fn encode_frame(&self, seq: u32, out: &mut [u8]) -> Result<usize, LinkError> {
        let mut payload = [0u8; MAX_PAYLOAD];
        let n = self.encode_payload(&mut payload)?;
        encode_frame(self.kind(), seq, payload.get(..n).unwrap_or(&[]), out)
    }

    /// Decodes the payload of a checked frame.
    pub fn decode(frame: &Frame<'_>) -> Result<Message, LinkError> {
        match frame.kind {
            Kind::State => State::decode(frame.payload).map(Message::State),
            Kind::Plan => Plan::decode(frame.payload).map(Message::Plan),
            Kind::Heartbeat => Heartbeat::decode(frame.payload).map(Message::Heartbeat),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> State {
        State {
            t: 12.5,
            x: -30.25,
            z: 1500.0,
            vx: 3.5,
            vz: -80.0,
            mass: 25_000.0,
            phase: 2,
            flags: 0x81,
        }
    }

    fn plan(n: usize) -> Plan {
        let mut samples = [[0.0; 2]; PLAN_MAX];
        for (k, s) in samples.iter_mut().enumerate() {
            *s = [k as f64 * 10.0 - 50.0, 4.0e5 + k as f64];
        }
        let r = Plan::new(12.5, 0.1, samples.get(..n).unwrap_or(&[]));
        assert!(r.is_ok(), "plan: {r:?}");
        let mut p = r.unwrap_or(Plan::EMPTY);
        p.state_seq = 0xFFFF_FFF0;
        p.cycles = 0x0123_4567_89AB_CDEF;
        p.iterations = 17;
        p.status = 1;
        p
    }

    #[test]
    fn state_round_trip_and_layout() {
        let mut out = [0u8; MAX_PAYLOAD];
        assert_eq!(state().encode(&mut out), Ok(STATE_LEN));
        assert_eq!(out.get(16..24), Some(&1500.0f64.to_le_bytes()[..]));
        assert_eq!(out.get(48..50), Some(&[2u8, 0x81][..]));
        assert_eq!(State::decode(out.get(..STATE_LEN).unwrap_or(&[])), Ok(state()));
        assert_eq!(
            State::decode(out.get(..STATE_LEN - 1).unwrap_or(&[])),
            Err(LinkError::PayloadLength {
                kind: Kind::State,
                got: STATE_LEN - 1,
                expected: STATE_LEN
            })
        );
    }

    #[test]
    fn nan_and_bad_mass_are_rejected() {
        let mut out = [0u8; MAX_PAYLOAD];
        assert_eq!(state().encode(&mut out), Ok(STATE_LEN));
        let mut bad = out;
        bad[24..32].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(
            State::decode(bad.get(..STATE_LEN).unwrap_or(&[])),
            Err(LinkError::NotFinite { field: "vx" })
        );
        let mut bad = out;
        bad[40..48].copy_from_slice(&(-1.0f64).to_le_bytes());
        assert_eq!(
            State::decode(bad.get(..STATE_LEN).unwrap_or(&[])),
            Err(LinkError::OutOfRange { field: "mass" })
        );
        let mut s = state();
        s.z = f64::INFINITY;
        assert_eq!(s.encode(&mut out), Err(LinkError::NotFinite { field: "z" }));
    }

    #[test]
    fn plan_round_trip_every_length() {
        let mut out = [0u8; MAX_PAYLOAD];
        for n in 0..=PLAN_MAX {
            let p = plan(n);
            let len = p.encode(&mut out);
            assert_eq!(len, Ok(PLAN_HEAD_LEN + PLAN_SAMPLE_LEN * n));
            assert_eq!(Plan::decode(out.get(..p.encoded_len()).unwrap_or(&[])), Ok(p));
        }
        assert_eq!(plan(PLAN_MAX).encoded_len(), MAX_PAYLOAD);
    }

    #[test]
    fn plan_checks() {
        let mut out = [0u8; MAX_PAYLOAD];
        assert_eq!(plan(3).encode(&mut out), Ok(PLAN_HEAD_LEN + 48));
        let good = out;
        // Sample count beyond PLAN_MAX.
        let mut bad = good;
        bad[31] = PLAN_MAX as u8 + 1;
        assert_eq!(
            Plan::decode(&bad),
            Err(LinkError::TooManySamples {
                count: PLAN_MAX + 1,
                max: PLAN_MAX
            })
        );
        // Count disagrees with the length.
        assert!(matches!(
            Plan::decode(good.get(..PLAN_HEAD_LEN + 40).unwrap_or(&[])),
            Err(LinkError::PayloadLength { .. })
        ));
        // NaN thrust, zero dt.
        let mut bad = good;
        bad[PLAN_HEAD_LEN + 24..PLAN_HEAD_LEN + 32].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(
            Plan::decode(bad.get(..PLAN_HEAD_LEN + 48).unwrap_or(&[])),
            Err(LinkError::NotFinite { field: "thrust z" })
        );
        let mut bad = good;
        bad[8..16].copy_from_slice(&0.0f64.to_le_bytes());
        assert_eq!(
            Plan::decode(bad.get(..PLAN_HEAD_LEN + 48).unwrap_or(&[])),
            Err(LinkError::OutOfRange { field: "dt" })
        );
        assert!(matches!(Plan::decode(&[0u8; 5]), Err(LinkError::PayloadLength { .. })));
        assert_eq!(
            Plan::new(0.0, 1.0, &[[0.0; 2]; PLAN_MAX + 1]),
            Err(LinkError::TooManySamples {
                count: PLAN_MAX + 1,
                max: PLAN_MAX
            })
        );
    }

    #[test]
    fn plan_zero_order_hold() {
        let p = plan(4);
        assert_eq!(p.thrust_at(12.4), None);
        assert_eq!(p.thrust_at(12.5), Some([-50.0, 4.0e5]));
        assert_eq!(p.thrust_at(12.75), Some([-30.0, 4.0e5 + 2.0]));
        assert_eq!(p.thrust_at(p.t_end()), None);
        assert_eq!(p.thrust_at(f64::NAN), None);
    }

    #[test]
    fn heartbeat_round_trip() {
        let h = Heartbeat {
            uptime_us: 1 << 40,
            rx_ok: 5,
            rx_rejected: 6,
            rx_missing: 7,
            rx_timeouts: 8,
            last_rx_seq: 9,
        };
        let mut out = [0u8; HEARTBEAT_LEN];
        assert_eq!(h.encode(&mut out), Ok(HEARTBEAT_LEN));
        assert_eq!(Heartbeat::decode(&out), Ok(h));
        assert!(matches!(
            Heartbeat::decode(&out[..3]),
            Err(LinkError::PayloadLength { .. })
        ));
        let mut short = [0u8; 3];
        assert!(matches!(h.encode(&mut short), Err(LinkError::BufferTooSmall { .. })));
    }

    #[test]
    fn message_frames_round_trip() {
        let mut wire = [0u8; super::super::MAX_ENCODED];
        for m in [
            Message::State(state()),
            Message::Plan(plan(PLAN_MAX)),
            Message::Heartbeat(Heartbeat::default()),
        ] {
            let r = m.encode_frame(77, &mut wire);
            assert!(r.is_ok(), "encode {m:?}: {r:?}");
            let n = r.unwrap_or(0);
            let mut d = super::super::Decoder::new();
            let (used, ev) = d.feed(wire.get(..n).unwrap_or(&[]));
            assert_eq!(used, n);
            assert!(matches!(ev, Some(Ok(_))), "decode {m:?}: {ev:?}");
            let Some(Ok(f)) = ev else { return };
            assert_eq!(f.seq, 77);
            assert_eq!(Message::decode(&f), Ok(m));
        }
    }
}
