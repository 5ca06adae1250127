//! The typed messages and their payloads: explicit little-endian fields, no
//! padding, no `unsafe`. Decoding checks the length and that every float is
//! finite (and in range where a range is obvious); a message that fails is an
//! error, never a value.
//!
//! | kind | payload bytes |
//! |---|---|
//! | [`State`] | [`STATE_LEN`] = 78 |
//! | [`Plan`] | [`PLAN_HEAD_LEN`] + 16 × samples = 32 .. [`MAX_PAYLOAD`] (544) |
//! | [`Heartbeat`] | [`HEARTBEAT_LEN`] = 36 |
//! | [`Answer`] | [`ANSWER_LEN`] = 144 |

use super::error::LinkError;
use super::frame::{Frame, Kind, encode_frame};

/// Most thrust-acceleration samples one plan frame carries.
///
/// A guidance step's plan travels as consecutive plan frames of at most
/// this many samples each, after its [`Answer`] (at 1 Mbit/s a 32-sample
/// frame, ~560 bytes, takes ~5.6 ms on the line).
pub const PLAN_MAX: usize = 32;

/// Payload bytes of a [`State`].
pub const STATE_LEN: usize = 78;

/// Payload bytes of a [`Plan`] before its samples.
pub const PLAN_HEAD_LEN: usize = 32;

/// Payload bytes per plan sample (ax, az as f64).
pub const PLAN_SAMPLE_LEN: usize = 16;

/// Payload bytes of a [`Heartbeat`].
pub const HEARTBEAT_LEN: usize = 36;

/// Payload bytes of an [`Answer`].
pub const ANSWER_LEN: usize = 144;

/// Longest payload: a full plan.
pub const MAX_PAYLOAD: usize = PLAN_HEAD_LEN + PLAN_SAMPLE_LEN * PLAN_MAX;

/// Simulation board → controller: the plant state at sim time `t`.
///
/// Layout: `t` @0, `x` @8, `z` @16, `vx` @24, `vz` @32, `mass` @40 (f64),
/// `phase` @48, `flags` @49 (u8), `plan_start` @50, `arrival` @58 (f64),
/// `rx_next` @66 (u32), `cone_share` @70 (f64).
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
    /// The start of the plan the plant flies, s: after `t` while the
    /// engines are off before a free ignition (the ignition instant the
    /// controller set), for a controller that restarted; 0 when the plant
    /// flies no plan. Opaque to the link (finite).
    pub plan_start: f64,
    /// The end of the plan the plant flies, s: the arrival time the
    /// controller set (time-to-go guidance), for a controller that
    /// restarted to pick the phase up without searching again; 0 when the
    /// plant flies no plan. Opaque to the link (finite).
    pub arrival: f64,
    /// The sequence number the plant expects next from the controller (one
    /// past the newest it accepted; 0 before any): a controller that
    /// restarted, whose own count began again, numbers its frames from
    /// there ([`Sender::catch_up`](super::Sender::catch_up)), so the plant
    /// takes them as new at once.
    pub rx_next: u32,
    /// The elevation cone's share the phase plans with, as the controller
    /// last said ([`Answer::cone_share`]: a search that found no horizon
    /// shrinks it), for a controller that restarted; negative before any
    /// answer of the phase. Opaque to the link (finite).
    pub cone_share: f64,
}

/// Controller → simulation board: commanded thrust accelerations (thrust
/// over mass, m/s²: the plant multiplies them by its own current mass) held
/// from `t0`, and the solve that made them.
///
/// Layout: `t0` @0, `dt` @8 (f64), `state_seq` @16 (u32), `cycles` @20 (u64),
/// `iterations` @28 (u16), `status` @30 (u8), sample count @31 (u8), then
/// the samples `(ax, az)` as f64 pairs from @32.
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
    accel: [[f64; 2]; PLAN_MAX],
}

/// Either way: liveness and the sender's view of the link.
///
/// Layout: `uptime_us` @0 (u64), `rx_ok` @8, `rx_rejected` @12, `rx_missing`
/// @16, `rx_timeouts` @20, `last_rx_seq` @24, `stack_peak` @28, `boots`
/// @32 (u32).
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
    /// Deepest the sender's stack has been since boot, bytes (a board that
    /// paints its stack at boot; 0: not measured).
    pub stack_peak: u32,
    /// The sender's boots since power-on, this one included, counted in
    /// memory no reset clears: 2 and up after a watchdog reset (0: the
    /// board does not count them). A receiver that sees it change knows
    /// its peer restarted even when nothing else tells (a reset before
    /// the peer's first answer, whose boot heartbeat is dropped as old).
    pub boots: u32,
}

/// Controller → simulation board: what one guidance step did, sent after
/// the plan frames that carry its plan's stages `first ..` (the frame
/// sequence numbers of those frames are the answer's minus
/// [`chunks`](Self::chunks) .. minus 1, in stage order).
///
/// Layout: `state_seq` @0 (u32); `decision` @4, `flags` @5, `status` @6,
/// `failed_status` @7 (u8); `iterations` @8, `failed_iterations` @12
/// (u32); `horizon` @16, `cost` @24, `failed_cost` @32, `t0` @40, `dt` @48
/// (f64); `first` @56, `stages` @58 (u16); `cycles` @60 (u64); `solves`
/// @68 (u32); `solve_min` @72, `solve_max` @80, `solve_total` @88 (u64);
/// `total_solves` @96, `total_failures` @100, `max_iterations` @104 (u32);
/// `total_iterations` @108 (u64); `search_horizon` @116,
/// `search_propellant` @124 (f64); `search_solves` @132 (u32);
/// `cone_share` @136 (f64).
///
/// `cost` and `failed_cost` travel as raw bits (a failed solve's cost is
/// NaN); every other float must be finite, and `dt` positive when
/// [`FLAG_PLAN`](Answer::FLAG_PLAN) is set.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Answer {
    /// Sequence number of the [`State`] frame this answers.
    pub state_seq: u32,
    /// What the step decided (codes agreed by the boards:
    /// `firmware::controller::decision_code`).
    pub decision: u8,
    /// [`FLAG_REPLANNING`](Self::FLAG_REPLANNING) | [`FLAG_PLAN`](Self::FLAG_PLAN)
    /// | [`FLAG_SEARCH`](Self::FLAG_SEARCH) | [`FLAG_RESERVE`](Self::FLAG_RESERVE).
    pub flags: u8,
    /// Solver status code of the step's solve (opaque to the link).
    pub status: u8,
    /// Status code of the solve that failed before a retime.
    pub failed_status: u8,
    /// Interior-point iterations of the step's solve.
    pub iterations: u32,
    /// Iterations of the failed solve before a retime.
    pub failed_iterations: u32,
    /// Horizon of the step's solve, s (0 without one).
    pub horizon: f64,
    /// Objective of the step's solve (raw bits).
    pub cost: f64,
    /// Objective of the failed solve before a retime (raw bits).
    pub failed_cost: f64,
    /// The plan's stage-0 time, s (exactly the controller's).
    pub t0: f64,
    /// The plan's step, s.
    pub dt: f64,
    /// First stage the plan frames carry.
    pub first: u16,
    /// Stages the plan frames carry (`first .. first + stages`).
    pub stages: u16,
    /// Cycles of the whole step (on QEMU: instructions).
    pub cycles: u64,
    /// Solves in the step.
    pub solves: u32,
    /// Cycles of the step's shortest solve.
    pub solve_min: u64,
    /// Cycles of the step's longest solve.
    pub solve_max: u64,
    /// Cycles of all the step's solves.
    pub solve_total: u64,
    /// The controller's solves so far (searches included).
    pub total_solves: u32,
    /// Of them, solves without a usable plan.
    pub total_failures: u32,
    /// Most iterations of one solve so far.
    pub max_iterations: u32,
    /// Iterations of all solves so far.
    pub total_iterations: u64,
    /// Time-to-go search: the optimal time to the target, s.
    pub search_horizon: f64,
    /// Time-to-go search: propellant of that plan, kg.
    pub search_propellant: f64,
    /// Time-to-go search: solves spent.
    pub search_solves: u32,
    /// The share of the elevation cone the phase plans with
    /// (`Limits::glide_slope_share` of the controller's mission: the
    /// leg's, or less once a search that found no horizon shrank it); the
    /// plant puts it on its states ([`State::cone_share`]).
    pub cone_share: f64,
}

impl Answer {
    /// The controller still solves.
    pub const FLAG_REPLANNING: u8 = 1;
    /// The controller has a plan (`t0`, `dt`, and stages in plan frames).
    pub const FLAG_PLAN: u8 = 2;
    /// This step began the phase and its search found a time (`search_*`).
    pub const FLAG_SEARCH: u8 = 4;
    /// The phase flies with the thrust reserve released (its search
    /// needed it); on every answer from then on.
    pub const FLAG_RESERVE: u8 = 8;

    /// Plan frames that precede this answer.
    pub const fn chunks(&self) -> u32 {
        (self.stages as u32).div_ceil(PLAN_MAX as u32)
    }

    /// Checks the fields a receiver checks.
    pub fn validate(&self) -> Result<(), LinkError> {
        finite(self.horizon, "horizon")?;
        finite(self.t0, "t0")?;
        finite(self.dt, "dt")?;
        finite(self.search_horizon, "search horizon")?;
        finite(self.search_propellant, "search propellant")?;
        finite(self.cone_share, "cone share")?;
        if self.flags & Self::FLAG_PLAN != 0 && !dt_positive(self.dt) {
            return Err(LinkError::OutOfRange { field: "dt" });
        }
        if usize::from(self.first) + usize::from(self.stages) > u16::MAX as usize {
            return Err(LinkError::OutOfRange { field: "stages" });
        }
        Ok(())
    }

    /// Writes the payload into `out`; returns [`ANSWER_LEN`].
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        self.validate()?;
        let mut w = Writer { out, pos: 0 };
        w.bytes(&self.state_seq.to_le_bytes())?;
        w.bytes(&[self.decision, self.flags, self.status, self.failed_status])?;
        w.bytes(&self.iterations.to_le_bytes())?;
        w.bytes(&self.failed_iterations.to_le_bytes())?;
        w.f64(self.horizon)?;
        w.bytes(&self.cost.to_bits().to_le_bytes())?;
        w.bytes(&self.failed_cost.to_bits().to_le_bytes())?;
        w.f64(self.t0)?;
        w.f64(self.dt)?;
        w.bytes(&self.first.to_le_bytes())?;
        w.bytes(&self.stages.to_le_bytes())?;
        w.bytes(&self.cycles.to_le_bytes())?;
        w.bytes(&self.solves.to_le_bytes())?;
        for v in [self.solve_min, self.solve_max, self.solve_total] {
            w.bytes(&v.to_le_bytes())?;
        }
        for v in [self.total_solves, self.total_failures, self.max_iterations] {
            w.bytes(&v.to_le_bytes())?;
        }
        w.bytes(&self.total_iterations.to_le_bytes())?;
        w.f64(self.search_horizon)?;
        w.f64(self.search_propellant)?;
        w.bytes(&self.search_solves.to_le_bytes())?;
        w.f64(self.cone_share)?;
        Ok(w.pos)
    }

    /// Reads and checks a payload.
    pub fn decode(payload: &[u8]) -> Result<Answer, LinkError> {
        expect_len(Kind::Answer, payload.len(), ANSWER_LEN)?;
        let mut r = Reader { bytes: payload };
        let a = Answer {
            state_seq: r.u32(),
            decision: r.u8(),
            flags: r.u8(),
            status: r.u8(),
            failed_status: r.u8(),
            iterations: r.u32(),
            failed_iterations: r.u32(),
            horizon: r.f64("horizon")?,
            cost: f64::from_bits(r.u64()),
            failed_cost: f64::from_bits(r.u64()),
            t0: r.f64("t0")?,
            dt: r.f64("dt")?,
            first: r.u16(),
            stages: r.u16(),
            cycles: r.u64(),
            solves: r.u32(),
            solve_min: r.u64(),
            solve_max: r.u64(),
            solve_total: r.u64(),
            total_solves: r.u32(),
            total_failures: r.u32(),
            max_iterations: r.u32(),
            total_iterations: r.u64(),
            search_horizon: r.f64("search horizon")?,
            search_propellant: r.f64("search propellant")?,
            search_solves: r.u32(),
            cone_share: r.f64("cone share")?,
        };
        a.validate()?;
        Ok(a)
    }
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
    /// A guidance step's answer.
    Answer(Answer),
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
        finite(self.plan_start, "plan_start")?;
        finite(self.arrival, "arrival")?;
        finite(self.cone_share, "cone_share")?;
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
        w.f64(self.plan_start)?;
        w.f64(self.arrival)?;
        w.bytes(&self.rx_next.to_le_bytes())?;
        w.f64(self.cone_share)?;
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
            plan_start: r.f64("plan_start")?,
            arrival: r.f64("arrival")?,
            rx_next: r.u32(),
            cone_share: r.f64("cone_share")?,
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
        accel: [[0.0; 2]; PLAN_MAX],
    };

    /// A plan of the thrust-acceleration samples `accel` (m/s², x and z)
    /// held `dt` each from `t0`. Errors if there are more than [`PLAN_MAX`]
    /// samples or a number is not finite or `dt` is not positive.
    pub fn new(t0: f64, dt: f64, accel: &[[f64; 2]]) -> Result<Plan, LinkError> {
        let count = accel.len();
        let len = u8::try_from(count).ok().filter(|&n| usize::from(n) <= PLAN_MAX);
        let len = len.ok_or(LinkError::TooManySamples { count, max: PLAN_MAX })?;
        let mut samples = [[0.0; 2]; PLAN_MAX];
        for (s, a) in samples.iter_mut().zip(accel) {
            *s = *a;
        }
        let plan = Plan {
            t0,
            dt,
            state_seq: 0,
            cycles: 0,
            iterations: 0,
            status: 0,
            len,
            accel: samples,
        };
        plan.validate()?;
        Ok(plan)
    }

    /// The thrust-acceleration samples (ax, az), m/s².
    pub fn accel(&self) -> &[[f64; 2]] {
        self.accel.get(..usize::from(self.len)).unwrap_or(&[])
    }

    /// Simulation time at the end of the last sample, s.
    pub fn t_end(&self) -> f64 {
        self.t0 + self.dt * f64::from(self.len)
    }

    /// The sample held at time `t` (zero-order hold); `None` before `t0` or
    /// at or after [`t_end`](Self::t_end).
    pub fn accel_at(&self, t: f64) -> Option<[f64; 2]> {
        let started = t.partial_cmp(&self.t0).is_some_and(|o| o.is_ge());
        if !started || !dt_positive(self.dt) {
            return None;
        }
        let k = libm::floor((t - self.t0) / self.dt);
        if k < f64::from(self.len) {
            self.accel.get(k as usize).copied()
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
        for [ax, az] in self.accel() {
            finite(*ax, "accel x")?;
            finite(*az, "accel z")?;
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
        for [ax, az] in self.accel() {
            w.f64(*ax)?;
            w.f64(*az)?;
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
        let mut accel = [[0.0; 2]; PLAN_MAX];
        for s in accel.iter_mut().take(count) {
            *s = [r.f64("accel x")?, r.f64("accel z")?];
        }
        let plan = Plan {
            t0,
            dt,
            state_seq,
            cycles,
            iterations,
            status,
            len,
            accel,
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
            self.stack_peak,
            self.boots,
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
            stack_peak: r.u32(),
            boots: r.u32(),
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
            Message::Answer(_) => Kind::Answer,
        }
    }

    /// Writes the payload into `out`; returns its length.
    pub fn encode_payload(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        match self {
            Message::State(s) => s.encode(out),
            Message::Plan(p) => p.encode(out),
            Message::Heartbeat(h) => h.encode(out),
            Message::Answer(a) => a.encode(out),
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
            Kind::Answer => Answer::decode(frame.payload).map(Message::Answer),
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
            plan_start: 12.5,
            arrival: 40.75,
            rx_next: 0x0102_0304,
            cone_share: 0.125,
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
        assert_eq!(out.get(50..58), Some(&12.5f64.to_le_bytes()[..]));
        assert_eq!(out.get(58..66), Some(&40.75f64.to_le_bytes()[..]));
        assert_eq!(out.get(66..70), Some(&[4u8, 3, 2, 1][..]));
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
        let mut bad = out;
        bad[58..66].copy_from_slice(&f64::INFINITY.to_le_bytes());
        assert_eq!(
            State::decode(bad.get(..STATE_LEN).unwrap_or(&[])),
            Err(LinkError::NotFinite { field: "arrival" })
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
            Err(LinkError::NotFinite { field: "accel z" })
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
        assert_eq!(p.accel_at(12.4), None);
        assert_eq!(p.accel_at(12.5), Some([-50.0, 4.0e5]));
        assert_eq!(p.accel_at(12.75), Some([-30.0, 4.0e5 + 2.0]));
        assert_eq!(p.accel_at(p.t_end()), None);
        assert_eq!(p.accel_at(f64::NAN), None);
    }

    fn answer() -> Answer {
        Answer {
            state_seq: 41,
            decision: 4,
            flags: Answer::FLAG_REPLANNING | Answer::FLAG_PLAN,
            status: 1,
            failed_status: 3,
            iterations: 22,
            failed_iterations: 14,
            horizon: 52.74,
            cost: 1.5e5,
            failed_cost: f64::from_bits(0x7FF8_0000_0000_0001),
            t0: 37.0,
            dt: 52.74 / 150.0,
            first: 0,
            stages: 150,
            cycles: 1 << 33,
            solves: 2,
            solve_min: 1000,
            solve_max: 2000,
            solve_total: 3000,
            total_solves: 90,
            total_failures: 7,
            max_iterations: 46,
            total_iterations: 2100,
            search_horizon: 0.0,
            search_propellant: 0.0,
            search_solves: 0,
            cone_share: 0.25,
        }
    }

    #[test]
    fn answer_round_trip_keeps_nan_bits_and_checks_dt() {
        let mut out = [0u8; MAX_PAYLOAD];
        let a = answer();
        assert_eq!(a.encode(&mut out), Ok(ANSWER_LEN));
        let back = Answer::decode(out.get(..ANSWER_LEN).unwrap_or(&[]));
        assert!(matches!(back, Ok(b) if b.failed_cost.to_bits() == a.failed_cost.to_bits() && b.t0 == 37.0));
        assert_eq!(a.chunks(), 5);
        let mut bad = out;
        bad[48..56].copy_from_slice(&0.0f64.to_le_bytes());
        assert_eq!(
            Answer::decode(bad.get(..ANSWER_LEN).unwrap_or(&[])),
            Err(LinkError::OutOfRange { field: "dt" })
        );
        let mut bad = out;
        bad[16..24].copy_from_slice(&f64::INFINITY.to_le_bytes());
        assert_eq!(
            Answer::decode(bad.get(..ANSWER_LEN).unwrap_or(&[])),
            Err(LinkError::NotFinite { field: "horizon" })
        );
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
            stack_peak: 70_000,
            boots: 3,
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
            Message::Answer(answer()),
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
            // NaN != NaN: compare the re-encoded payloads.
            let (mut a, mut b) = ([0u8; MAX_PAYLOAD], [0u8; MAX_PAYLOAD]);
            let back = Message::decode(&f);
            assert!(back.is_ok(), "decode {m:?}: {back:?}");
            let Ok(back) = back else { return };
            assert_eq!(back.kind(), m.kind());
            assert_eq!(m.encode_payload(&mut a), back.encode_payload(&mut b));
            assert_eq!(a, b);
        }
    }
}
