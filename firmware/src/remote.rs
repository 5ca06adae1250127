//! The plant's side of the board link: a [`Guide`] whose guidance runs on
//! a controller at the other end of a byte stream ([`Transport`]), served
//! there by [`crate::controller::Server`].
//!
//! Each guidance step sends a [`State`] and waits for the controller's
//! acknowledging [`Heartbeat`], the plan frames and the [`Answer`]; the
//! plan is rebuilt as a [`guidance::Plan`](crate::guidance::Plan) with the
//! controller's exact `t0`, `dt` and thrust accelerations, so the plant loop
//! ([`crate::flight::fly_with`]) takes the same floating-point path as with
//! the local [`Mpc`](crate::guidance::Mpc): a fault-free remote flight is
//! bit for bit the local one.
//!
//! Faults: a corrupted frame is rejected by the link (CRC-32) and counted.
//! When no complete answer arrives — no acknowledgement within
//! [`Timing::ack_us`] (doubling per attempt), the answer rejected with plan
//! frames missing, or silence for [`Timing::silence_us`] after the
//! acknowledgement and some of the answer — the state is sent again with
//! the same content under a new sequence number; the controller answers a
//! repeated state from its last step without solving again, so a
//! retransmission never changes the flight. After [`Timing::attempts`]
//! attempts the step is given up: the plant keeps flying its last plan
//! (reported as `KeptLastPlan` with status `Unsolved`) and the next step
//! tries again. An answer without a plan (a controller that restarted and
//! has none yet) leaves the plant flying its last one. [`Faulty`] injects
//! seeded bit flips for tests.

use generated_solver::ipm::Status;

use crate::controller::{self, code_of, decision_code, state_flags};
use crate::flight::{Guide, Leg};
use crate::guidance::{Decision, Estimate, Phase, Plan, Report, STAGES, Search, Stats};
use crate::link::{self, Answer, Heartbeat, LinkStats, MAX_ENCODED, Message, PLAN_MAX, Receiver, Sender, State};

/// Why a byte stream failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransportError(pub &'static str);

/// A byte stream to the controller, with a clock.
pub trait Transport {
    /// Writes all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
    /// Reads what arrived into `buf`, waiting at most `timeout_us` for the
    /// first byte; `Ok(0)` when nothing came.
    fn recv(&mut self, buf: &mut [u8], timeout_us: u64) -> Result<usize, TransportError>;
    /// The transport's clock, µs (monotonic).
    fn now_us(&mut self) -> u64;
}

/// Retransmission timing of a [`RemoteGuide`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timing {
    /// Wait for the acknowledgement of the first attempt (doubled per
    /// attempt), µs.
    pub ack_us: u64,
    /// Silence after the acknowledgement and part of the answer that
    /// counts as a lost answer, µs.
    pub silence_us: u64,
    /// Longest wait for one step over all attempts, µs.
    pub give_up_us: u64,
    /// Attempts per step (at most [`MAX_ATTEMPTS`]).
    pub attempts: u32,
    /// Longest wait of one receive call, µs.
    pub poll_us: u64,
}

/// Most attempts of one step.
pub const MAX_ATTEMPTS: usize = 12;

impl Timing {
    /// 2 s for the acknowledgement, 1 s of silence, 8 attempts, 600 s in
    /// all: an emulated controller that solves for seconds is still waited
    /// for.
    pub const DEFAULT: Timing = Timing {
        ack_us: 2_000_000,
        silence_us: 1_000_000,
        give_up_us: 600_000_000,
        attempts: 8,
        poll_us: 20_000,
    };
}

/// What went wrong with the remote guidance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RemoteError {
    /// The byte stream failed (the controller is gone).
    Transport(TransportError),
    /// No complete answer after every attempt.
    NoAnswer {
        /// Attempts made.
        attempts: u32,
    },
    /// The controller refused a state (another phase or mission than it
    /// flies, or a state that is not finite).
    Refused,
}

impl core::fmt::Display for TransportError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.0)
    }
}

/// For logs: what happened, in words (without `Debug`'s string escaping,
/// whose code a board image would carry for it).
impl core::fmt::Display for RemoteError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RemoteError::Transport(e) => write!(f, "the link to the controller failed: {e}"),
            RemoteError::NoAnswer { attempts } => write!(f, "no complete answer after {attempts} attempts"),
            RemoteError::Refused => {
                f.write_str("the controller refused the state (another phase or mission, or not finite)")
            }
        }
    }
}

/// The plant side's counters of the exchanges.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Exchanges {
    /// States sent for a new step.
    pub steps: u32,
    /// States sent again (same content, new sequence number).
    pub resends: u32,
    /// Steps given up after every attempt.
    pub given_up: u32,
    /// Answers that arrived with plan frames missing.
    pub incomplete: u32,
    /// Answers to an earlier state of the same step, or of an earlier step,
    /// that arrived after the step was answered (ignored).
    pub stale: u32,
    /// Heartbeats that say the controller restarted since the one before:
    /// its boot count changed, or its uptime or its count of accepted
    /// frames went back.
    pub restarts: u32,
}

/// Chunks kept while a step's answer is assembled.
const SLOTS: usize = 16;

/// The guidance on a remote controller.
pub struct RemoteGuide<T> {
    transport: T,
    timing: Timing,
    mission: u8,
    tx: Sender,
    rx: Receiver,
    phase: Phase,
    plan: Plan,
    incoming: Plan,
    have_plan: bool,
    replanning: bool,
    /// The phase flies with the thrust reserve released (the controller's
    /// last answer said so), told to the controller on every state.
    reserve: bool,
    /// The elevation cone's share the phase plans with, as the controller's
    /// last answer said (negative before one), told to it on every state.
    cone_share: f64,
    stats: Stats,
    exchanges: Exchanges,
    last: Option<Answer>,
    peer: Option<Heartbeat>,
    error: Option<RemoteError>,
    slots: [Option<(u32, link::Plan)>; SLOTS],
    next_slot: usize,
}

impl<T: Transport> RemoteGuide<T> {
    /// A guide over `transport` flying the controller's mission `mission`
    /// (0–15: the index into the controller's list of legs).
    pub fn new(transport: T, mission: u8, timing: Timing) -> Self {
        Self {
            transport,
            timing,
            mission: mission & 0x0F,
            tx: Sender::new(0),
            rx: Receiver::new(timing.give_up_us),
            phase: Phase::Coast,
            plan: Plan::EMPTY,
            incoming: Plan::EMPTY,
            have_plan: false,
            replanning: false,
            reserve: false,
            cone_share: -1.0,
            stats: Stats::default(),
            exchanges: Exchanges::default(),
            last: None,
            peer: None,
            error: None,
            slots: [None; SLOTS],
            next_slot: 0,
        }
    }

    /// The simulation board's restart: the guide [`new`](Self::new) makes
    /// (sequence numbers from 0, no phase, no plan, counters zero) over the
    /// same transport, whose other end (the controller) keeps running. The
    /// next flight's first state is then old to the controller's window;
    /// the controller's next heartbeat names the number it expects and the
    /// guide numbers on from there.
    pub fn restart(self) -> Self {
        Self::new(self.transport, self.mission, self.timing)
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// The transport, mutably (e.g. to end the controller).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// The answer of the last step.
    pub fn last_answer(&self) -> Option<&Answer> {
        self.last.as_ref()
    }

    /// The controller's last heartbeat (its view of the link).
    pub fn peer(&self) -> Option<&Heartbeat> {
        self.peer.as_ref()
    }

    /// Counters of the controller → plant direction.
    pub fn rx_stats(&self) -> &LinkStats {
        self.rx.stats()
    }

    /// The plant side's exchange counters.
    pub fn exchanges(&self) -> &Exchanges {
        &self.exchanges
    }

    /// The first error, if any.
    pub fn error(&self) -> Option<RemoteError> {
        self.error
    }

    /// Ends the session: sends a heartbeat (this end's counters at
    /// `uptime_us`) until the controller answers with one acknowledging it
    /// (at most [`Timing::attempts`] times, [`Timing::ack_us`] each);
    /// returns the controller's, with its final view of the link.
    pub fn finish(&mut self, uptime_us: u64) -> Result<Heartbeat, RemoteError> {
        let mine = self.rx.heartbeat(uptime_us);
        let mut wire = [0u8; MAX_ENCODED];
        let mut buf = [0u8; 512];
        let attempts = self.timing.attempts.max(1);
        for _ in 0..attempts {
            let seq = self.tx.next_seq();
            let n = self
                .tx
                .encode(&Message::Heartbeat(mine), &mut wire)
                .map_err(|_| RemoteError::Refused)?;
            self.transport
                .send(wire.get(..n).unwrap_or(&[]))
                .map_err(RemoteError::Transport)?;
            let sent = self.transport.now_us();
            while self.transport.now_us().saturating_sub(sent) <= self.timing.ack_us {
                let got = self
                    .transport
                    .recv(&mut buf, self.timing.poll_us)
                    .map_err(RemoteError::Transport)?;
                let now = self.transport.now_us();
                let mut rest = buf.get(..got).unwrap_or(&[]);
                while !rest.is_empty() {
                    let (used, accepted) = self.rx.feed(rest, now);
                    rest = rest.get(used..).unwrap_or(&[]);
                    if let Some(Message::Heartbeat(h)) = accepted.map(|a| a.message) {
                        self.heard(h);
                        if h.last_rx_seq == seq {
                            return Ok(h);
                        }
                    }
                    if used == 0 {
                        break;
                    }
                }
            }
        }
        Err(RemoteError::NoAnswer { attempts })
    }

    fn state(&self, t: f64, est: &Estimate, flags: u8) -> State {
        // what a restarted controller picks the phase up from
        let (start, arrival) = if self.have_plan {
            (self.plan.t0, self.plan.t_end())
        } else {
            (0.0, 0.0)
        };
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let reserve = if self.reserve { state_flags::RESERVE } else { 0 };
        State {
            t,
            x: est.r[0],
            z: est.r[1],
            vx: est.v[0],
            vz: est.v[1],
            mass: est.m,
            phase: code_of(self.phase),
            flags: flags | reserve,
            plan_start: finite(start),
            arrival: finite(arrival),
            // numbered per attempt (`exchange`): what this end expects then
            rx_next: 0,
            // finite: every answer it came from was checked
            cone_share: self.cone_share,
        }
    }

    /// Keeps the controller's newest heartbeat, counting its restarts: its
    /// boot count changed, or its uptime or accepted frames went back. A
    /// controller that accepted frames of an earlier life of this end
    /// (the simulation board restarted, its count began again) names the
    /// number it expects next: this end numbers on from there
    /// ([`Sender::catch_up`]), as a restarted controller does from a
    /// state's `rx_next`, so its next state is new to the controller.
    fn heard(&mut self, h: Heartbeat) {
        if h.rx_ok > 0 {
            self.tx.catch_up(h.last_rx_seq.wrapping_add(1));
        }
        if self
            .peer
            .is_some_and(|p| h.boots != p.boots || h.uptime_us < p.uptime_us || h.rx_ok < p.rx_ok)
        {
            self.exchanges.restarts = self.exchanges.restarts.saturating_add(1);
        }
        self.peer = Some(h);
    }

    /// The sequence number expected next from the controller.
    fn rx_next(&self) -> u32 {
        self.rx.last_seq().map_or(0, |s| s.wrapping_add(1))
    }

    fn fail(&mut self, e: RemoteError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        if !matches!(e, RemoteError::NoAnswer { .. }) {
            // Nothing more will come: fly the last plan out.
            self.replanning = false;
        }
    }

    /// Takes the controller's answer: counters, replanning, the plan.
    fn apply(&mut self, a: &Answer) {
        self.last = Some(*a);
        self.stats = Stats {
            solves: a.total_solves,
            failures: a.total_failures,
            max_iterations: a.max_iterations,
            iterations: a.total_iterations,
        };
        if a.decision == decision_code::REFUSED {
            self.fail(RemoteError::Refused);
            return;
        }
        self.replanning = a.flags & Answer::FLAG_REPLANNING != 0;
        self.reserve = a.flags & Answer::FLAG_RESERVE != 0;
        self.cone_share = a.cone_share;
        // An answer without a plan leaves the plant's: within a phase the
        // controller's plan only ever changes to a new one, so this is a
        // controller that restarted and has none yet.
        if a.flags & Answer::FLAG_PLAN != 0 {
            self.plan = self.incoming;
            self.have_plan = true;
        }
    }

    /// Files a plan frame of the step in a free slot.
    fn keep(&mut self, seq: u32, p: link::Plan) {
        if let Some(slot) = self.slots.get_mut(self.next_slot % SLOTS) {
            *slot = Some((seq, p));
        }
        self.next_slot = (self.next_slot + 1) % SLOTS;
    }

    /// Rebuilds the plan of answer `a` (frame `seq`) into `incoming` from
    /// the kept frames; false when one is missing or does not fit.
    fn assemble(&mut self, a: &Answer, seq: u32) -> bool {
        let mut plan = Plan::EMPTY;
        plan.phase = self.phase;
        plan.t0 = a.t0;
        plan.dt = a.dt;
        let chunks = a.chunks();
        for c in 0..chunks {
            let want = seq.wrapping_sub(chunks - c);
            let found = self
                .slots
                .iter()
                .flatten()
                .find(|(s, p)| *s == want && p.state_seq == a.state_seq);
            let Some((_, p)) = found else { return false };
            let k0 = usize::from(a.first) + PLAN_MAX * c as usize;
            let end = (usize::from(a.first) + usize::from(a.stages)).min(STAGES);
            let n = end.saturating_sub(k0).min(PLAN_MAX);
            let same_start = p.t0.to_bits() == controller::chunk_t0(a.t0, a.dt, k0).to_bits();
            if p.accel().len() != n || !same_start || p.dt.to_bits() != a.dt.to_bits() {
                return false;
            }
            for (dst, src) in plan.accel.iter_mut().skip(k0).zip(p.accel()) {
                *dst = *src;
            }
        }
        self.incoming = plan;
        true
    }

    /// Sends `state` until a complete answer arrives (see the module docs).
    fn exchange(&mut self, state: &State) -> Result<Answer, RemoteError> {
        self.exchanges.steps = self.exchanges.steps.saturating_add(1);
        self.slots = [None; SLOTS];
        let start = self.transport.now_us();
        let mut seqs = [0u32; MAX_ATTEMPTS];
        let attempts = (self.timing.attempts as usize).clamp(1, MAX_ATTEMPTS);
        let mut wait = self.timing.ack_us;
        let mut wire = [0u8; MAX_ENCODED];
        let mut buf = [0u8; 512];
        for attempt in 0..attempts {
            if attempt > 0 {
                self.exchanges.resends = self.exchanges.resends.saturating_add(1);
            }
            let seq = self.tx.next_seq();
            // the same state, with what this end expects now (a restarted
            // controller numbers on from there)
            let state = State {
                rx_next: self.rx_next(),
                ..*state
            };
            let n = self
                .tx
                .encode(&Message::State(state), &mut wire)
                .map_err(|_| RemoteError::Refused)?;
            self.transport
                .send(wire.get(..n).unwrap_or(&[]))
                .map_err(RemoteError::Transport)?;
            if let Some(s) = seqs.get_mut(attempt) {
                *s = seq;
            }
            let mine = seqs.get(..=attempt).unwrap_or(&[]);
            let sent = self.transport.now_us();
            let (mut acked, mut after_ack, mut last_byte) = (false, false, sent);
            loop {
                let got = self
                    .transport
                    .recv(&mut buf, self.timing.poll_us)
                    .map_err(RemoteError::Transport)?;
                let now = self.transport.now_us();
                if got > 0 {
                    last_byte = now;
                    after_ack |= acked;
                }
                let mut rest = buf.get(..got).unwrap_or(&[]);
                let mut again = false;
                while !rest.is_empty() {
                    let (used, accepted) = self.rx.feed(rest, now);
                    rest = rest.get(used..).unwrap_or(&[]);
                    if used == 0 {
                        break;
                    }
                    let Some(accepted) = accepted else { continue };
                    match accepted.message {
                        Message::Heartbeat(h) => {
                            self.heard(h);
                            if mine.contains(&h.last_rx_seq) {
                                acked = true;
                            }
                        }
                        Message::Plan(p) if mine.contains(&p.state_seq) => self.keep(accepted.seq, p),
                        Message::Answer(a) if mine.contains(&a.state_seq) => {
                            if self.assemble(&a, accepted.seq) {
                                return Ok(a);
                            }
                            self.exchanges.incomplete = self.exchanges.incomplete.saturating_add(1);
                            again = true;
                        }
                        Message::Answer(_) => self.exchanges.stale = self.exchanges.stale.saturating_add(1),
                        _ => {}
                    }
                    after_ack |= acked && !rest.is_empty();
                }
                if again
                    || (!acked && now.saturating_sub(sent) > wait)
                    || (acked && after_ack && now.saturating_sub(last_byte) > self.timing.silence_us)
                {
                    break;
                }
                if now.saturating_sub(start) > self.timing.give_up_us {
                    return Err(RemoteError::NoAnswer {
                        attempts: attempt as u32 + 1,
                    });
                }
            }
            wait = wait.saturating_mul(2);
        }
        Err(RemoteError::NoAnswer {
            attempts: attempts as u32,
        })
    }
}

/// What a step whose answer never came reports: the last plan is flown.
fn lost() -> Decision {
    Decision::KeptLastPlan {
        horizon: f64::NAN,
        report: Report::rejected(Status::Unsolved),
    }
}

impl<T: Transport> Guide for RemoteGuide<T> {
    fn begin(&mut self, phase: Phase, _leg: &Leg, t: f64, est: &Estimate) -> Option<Search> {
        self.phase = phase;
        self.have_plan = false;
        self.reserve = false;
        self.cone_share = -1.0;
        self.replanning = phase != Phase::Coast;
        if phase == Phase::Coast || self.error.is_some_and(|e| !matches!(e, RemoteError::NoAnswer { .. })) {
            return None;
        }
        let flags = state_flags::BEGIN | self.mission << state_flags::MISSION_SHIFT;
        let state = self.state(t, est, flags);
        match self.exchange(&state) {
            Ok(a) => {
                self.apply(&a);
                controller::search_of(&a)
            }
            Err(e) => {
                self.exchanges.given_up = self.exchanges.given_up.saturating_add(1);
                self.fail(e);
                None
            }
        }
    }

    fn update(&mut self, t: f64, est: &Estimate) -> Decision {
        if self.phase == Phase::Coast || !self.replanning {
            return Decision::Holding;
        }
        // the mission on every state: a controller that restarted begins
        // the phase again from it
        let state = self.state(t, est, self.mission << state_flags::MISSION_SHIFT);
        match self.exchange(&state) {
            Ok(a) => {
                self.apply(&a);
                match controller::decision_of(&a) {
                    // a restarted controller without a plan yet: the
                    // plant flies its last one
                    Some(Decision::NoPlan { horizon, report }) if self.have_plan => {
                        Decision::KeptLastPlan { horizon, report }
                    }
                    d => d.unwrap_or_else(lost),
                }
            }
            Err(e) => {
                self.exchanges.given_up = self.exchanges.given_up.saturating_add(1);
                self.fail(e);
                lost()
            }
        }
    }

    fn replanning(&self) -> bool {
        self.replanning
    }

    fn hold(&mut self) {
        self.replanning = false;
    }

    fn plan(&self) -> Option<&Plan> {
        self.have_plan.then_some(&self.plan)
    }

    fn accel(&self, t: f64) -> [f64; 2] {
        if self.have_plan {
            self.plan.accel_at(t)
        } else {
            [0.0; 2]
        }
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

/// Seeded bit flips in a fraction of the frames of one byte stream: at the
/// start of each frame (after a `0x00` delimiter) the frame is picked with
/// probability `p`, and one bit of one of its first 40 bytes (every frame
/// of the link is longer) is flipped. Delimiters are never touched (a flip
/// may turn a byte into `0x00`, which cuts the frame). The same seed and
/// the same bytes give the same flips.
#[derive(Clone, Copy, Debug)]
pub struct Flipper {
    threshold: u64,
    rng: u64,
    target: Option<(usize, u8)>,
    pos: usize,
    in_frame: bool,
    /// Frames seen (ended by a delimiter).
    pub frames: u32,
    /// Frames with a flipped bit.
    pub corrupted: u32,
}

impl Flipper {
    /// Flips in a fraction `p` (0–1) of the frames, seeded with `seed`.
    pub fn new(p: f64, seed: u64) -> Self {
        let p = if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) };
        Self {
            threshold: (p * 4_294_967_296.0) as u64,
            rng: seed ^ 0x9E37_79B9_7F4A_7C15,
            target: None,
            pos: 0,
            in_frame: false,
            frames: 0,
            corrupted: 0,
        }
    }

    /// xorshift64*.
    fn next(&mut self) -> u64 {
        if self.rng == 0 {
            self.rng = 0x2545_F491_4F6C_DD1D;
        }
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// The byte `b` as the line delivers it.
    pub fn byte(&mut self, b: u8) -> u8 {
        if b == 0 {
            if self.in_frame {
                self.frames = self.frames.saturating_add(1);
                self.in_frame = false;
            }
            self.pos = 0;
            let r = self.next();
            self.target =
                ((r & 0xFFFF_FFFF) < self.threshold).then_some((((r >> 32) % 40) as usize, ((r >> 40) % 8) as u8));
            return 0;
        }
        self.in_frame = true;
        let out = match self.target {
            Some((at, bit)) if at == self.pos => {
                self.corrupted = self.corrupted.saturating_add(1);
                b ^ (1 << bit)
            }
            _ => b,
        };
        self.pos += 1;
        out
    }
}

/// A transport whose two directions go through [`Flipper`]s.
pub struct Faulty<T> {
    /// The transport.
    pub inner: T,
    /// Plant → controller.
    pub up: Flipper,
    /// Controller → plant.
    pub down: Flipper,
}

impl<T> Faulty<T> {
    /// `inner` with a fraction `p` of the frames corrupted each way,
    /// seeded with `seed`.
    pub fn new(inner: T, p: f64, seed: u64) -> Self {
        Self {
            inner,
            up: Flipper::new(p, seed),
            down: Flipper::new(p, seed.wrapping_add(0x5851_F42D_4C95_7F2D)),
        }
    }
}

impl<T: Transport> Transport for Faulty<T> {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let mut out = [0u8; 256];
        for chunk in bytes.chunks(out.len()) {
            for (o, b) in out.iter_mut().zip(chunk) {
                *o = self.up.byte(*b);
            }
            self.inner.send(out.get(..chunk.len()).unwrap_or(&[]))?;
        }
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout_us: u64) -> Result<usize, TransportError> {
        let n = self.inner.recv(buf, timeout_us)?;
        for b in buf.iter_mut().take(n) {
            *b = self.down.byte(*b);
        }
        Ok(n)
    }

    fn now_us(&mut self) -> u64 {
        self.inner.now_us()
    }
}
