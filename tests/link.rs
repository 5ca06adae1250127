//! The board link (`firmware::link`) under fault injection: thousands of
//! state, plan and heartbeat frames through a simulated serial line that
//! drops, corrupts, cuts, duplicates and reorders frames and injects garbage
//! bursts (fake delimiters and fake headers included), checked against a
//! reference model of the receiver written here. Then random bytes and random
//! mutations of valid frames (the decoder never panics and accepts only what
//! re-encodes to itself), and the plant flying the last valid plan through an
//! outage. Everything is seeded: same run, same bytes, same counts.

use std::collections::{HashMap, HashSet};

use firmware::link::frame::{self, Kind};
use firmware::link::message::STATE_LEN;
use firmware::link::{
    Decoder, Heartbeat, Hold, LinkState, LinkStats, MAX_ENCODED, Message, PLAN_MAX, Plan, PlanKeeper, Receiver, Sender,
    State,
};

/// splitmix64: small, seeded, good enough to drive a channel.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// True with probability `p`.
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
    fn f64(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn fill(&mut self, out: &mut [u8]) {
        for chunk in out.chunks_mut(8) {
            let r = self.next().to_le_bytes();
            chunk.copy_from_slice(&r[..chunk.len()]);
        }
    }
}

fn random_message(rng: &mut Rng) -> Message {
    match rng.below(10) {
        0..=3 => Message::State(State {
            t: rng.f64(0.0, 100.0),
            x: rng.f64(-1e3, 1e3),
            z: rng.f64(0.0, 5e3),
            vx: rng.f64(-50.0, 50.0),
            vz: rng.f64(-300.0, 50.0),
            mass: rng.f64(1e3, 5e5),
            phase: rng.below(3) as u8,
            flags: rng.below(256) as u8,
            plan_start: rng.f64(0.0, 200.0),
            arrival: rng.f64(0.0, 200.0),
            rx_next: rng.below(1000) as u32,
            cone_share: rng.f64(-1.0, 1.0),
        }),
        4..=8 => {
            let n = rng.below(PLAN_MAX + 1);
            let accel: Vec<[f64; 2]> = (0..n).map(|_| [rng.f64(-5.0, 5.0), rng.f64(0.0, 30.0)]).collect();
            let mut p = Plan::new(rng.f64(0.0, 100.0), rng.f64(0.01, 1.0), &accel).expect("valid plan");
            p.state_seq = rng.next() as u32;
            p.cycles = rng.next();
            p.iterations = rng.below(60) as u16;
            p.status = rng.below(10) as u8;
            Message::Plan(p)
        }
        // Mostly zero counters: frames full of zero bytes stress COBS.
        _ => Message::Heartbeat(Heartbeat {
            uptime_us: rng.next() >> 20,
            rx_ok: rng.below(3) as u32,
            ..Heartbeat::default()
        }),
    }
}

/// A state frame with a NaN in it, as a broken sender would write it: the
/// frame is intact, the payload must still be rejected.
fn poisoned_frame(seq: u32, rng: &mut Rng) -> Vec<u8> {
    let mut payload = [0u8; STATE_LEN];
    rng.fill(&mut payload);
    let field = rng.below(6) * 8;
    payload[field..field + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let mut wire = [0u8; MAX_ENCODED];
    let n = frame::encode_frame(Kind::State, seq, &payload, &mut wire).expect("encode");
    wire[..n].to_vec()
}

/// What the channel did, by frame instance.
#[derive(Default, Debug)]
struct ChannelLog {
    sent: usize,
    poisoned: usize,
    dropped: usize,
    flipped: usize,
    cut: usize,
    duplicated: usize,
    reordered: usize,
    garbage_bursts: usize,
    long_bursts: usize,
    garbage_bytes: usize,
    wire_bytes: usize,
}

/// One piece of the line's byte stream.
struct Piece {
    bytes: Vec<u8>,
    /// `Some(seq)` for a frame instance that crossed the line intact.
    intact: Option<u32>,
    /// Follows a garbage burst directly.
    after_garbage: bool,
}

struct Pending {
    release: usize,
    bytes: Vec<u8>,
    seq: u32,
}

/// Damages `bytes` in place (or not); true if it did.
fn damage(rng: &mut Rng, bytes: &mut Vec<u8>, log: &mut ChannelLog) -> bool {
    if rng.chance(0.01) {
        // 1 to 3 bit flips anywhere, delimiters included.
        for _ in 0..1 + rng.below(3) {
            let bit = rng.below(bytes.len() * 8);
            bytes[bit / 8] ^= 1 << (bit % 8);
        }
        log.flipped += 1;
        return true;
    }
    if rng.chance(0.01) {
        // Cut: keep the leading delimiter and part of the body; losing only
        // the closing delimiter would not damage the frame.
        let keep = 1 + rng.below(bytes.len() - 2);
        bytes.truncate(keep);
        log.cut += 1;
        return true;
    }
    false
}

fn garbage(rng: &mut Rng, log: &mut ChannelLog, sample: &[u8]) -> Vec<u8> {
    log.garbage_bursts += 1;
    let mut g = vec![0u8; 1 + rng.below(200)];
    rng.fill(&mut g);
    match rng.below(4) {
        // Fake delimiters sprinkled in.
        0 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(g.len());
                g[i] = 0;
            }
        }
        // A fake frame start: a delimiter and the head of a real frame.
        1 => {
            let head = 1 + rng.below(sample.len().min(20));
            g.splice(0..0, sample[..head].iter().copied());
        }
        // A long burst without any delimiter: overflows the decoder.
        2 if rng.chance(0.2) => {
            log.long_bursts += 1;
            g = vec![0u8; 2 * MAX_ENCODED];
            rng.fill(&mut g);
            for b in &mut g {
                *b |= 1;
            }
        }
        _ => {}
    }
    log.garbage_bytes += g.len();
    g
}

/// Builds the line: `frames` messages from a sender starting at `first_seq`.
/// What was sent, by sequence number: (payload bytes, poisoned).
type Sent = HashMap<u32, (Vec<u8>, bool)>;

fn channel(seed: u64, frames: usize, first_seq: u32) -> (Vec<Piece>, Sent, ChannelLog) {
    let mut rng = Rng(seed);
    let mut tx = Sender::new(first_seq);
    let mut log = ChannelLog::default();
    let mut sent = HashMap::new(); // seq → (payload bytes, poisoned)
    let mut pieces = Vec::new();
    let mut pending: Vec<Pending> = Vec::new();
    let mut after_garbage = false;
    let mut wire = [0u8; MAX_ENCODED];
    for i in 0..frames {
        let seq = tx.next_seq();
        let (bytes, poisoned) = if rng.chance(0.005) {
            tx = Sender::new(seq.wrapping_add(1));
            (poisoned_frame(seq, &mut rng), true)
        } else {
            let m = random_message(&mut rng);
            let n = tx.encode(&m, &mut wire).expect("encode");
            (wire[..n].to_vec(), false)
        };
        let payload = match Decoder::new().feed(&bytes).1 {
            Some(Ok(f)) => f.payload.to_vec(),
            other => panic!("own frame does not decode: {other:?}"),
        };
        sent.insert(seq, (payload, poisoned));
        log.sent += 1;
        log.poisoned += usize::from(poisoned);

        if rng.chance(0.02) {
            log.dropped += 1;
        } else {
            if rng.chance(0.02) {
                // A second copy, some frames later, damaged on its own.
                log.duplicated += 1;
                pending.push(Pending {
                    release: i + rng.below(4),
                    bytes: bytes.clone(),
                    seq,
                });
            }
            if rng.chance(0.02) {
                log.reordered += 1;
                pending.push(Pending {
                    release: i + 1 + rng.below(3),
                    bytes,
                    seq,
                });
            } else {
                pending.push(Pending { release: i, bytes, seq });
            }
        }
        // Deliver what is due, in the order it became due.
        let mut k = 0;
        while k < pending.len() {
            if pending[k].release <= i {
                let Pending { mut bytes, seq, .. } = pending.remove(k);
                let damaged = damage(&mut rng, &mut bytes, &mut log);
                log.wire_bytes += bytes.len();
                pieces.push(Piece {
                    bytes,
                    intact: (!damaged).then_some(seq),
                    after_garbage,
                });
                after_garbage = false;
            } else {
                k += 1;
            }
        }
        if rng.chance(0.02) {
            let g = garbage(&mut rng, &mut log, &wire[..16]);
            log.wire_bytes += g.len();
            pieces.push(Piece {
                bytes: g,
                intact: None,
                after_garbage: false,
            });
            after_garbage = true;
        }
    }
    (pieces, sent, log)
}

/// The receiver as this test understands it: frame-level checks are
/// perfect (the channel knows which instances are intact), then payload,
/// then serial-number order with a 64-deep duplicate memory.
#[derive(Default)]
struct Reference {
    last: Option<u32>,
    seen: HashSet<u32>,
    accepted: Vec<u32>,
    duplicates: u32,
    late: u32,
    missing: u32,
    bad_payload: u32,
}

impl Reference {
    fn deliver(&mut self, seq: u32, poisoned: bool) {
        if poisoned {
            self.bad_payload += 1;
            return;
        }
        match self.last {
            Some(last) if seq.wrapping_sub(last) == 0 || seq.wrapping_sub(last) >= 1 << 31 => {
                if last.wrapping_sub(seq) < 64 && self.seen.contains(&seq) {
                    self.duplicates += 1;
                } else {
                    self.late += 1;
                }
            }
            _ => {
                if let Some(last) = self.last {
                    self.missing += seq.wrapping_sub(last) - 1;
                }
                self.last = Some(seq);
                self.seen.insert(seq);
                self.accepted.push(seq);
            }
        }
    }
}

fn campaign(seed: u64, frames: usize, first_seq: u32) -> (ChannelLog, LinkStats) {
    let (pieces, sent, log) = channel(seed, frames, first_seq);
    let mut rx = Receiver::new(1_000_000);
    let mut reference = Reference::default();
    let mut accepted = Vec::new();
    let mut resynced_after_garbage = 0;
    for (i, piece) in pieces.iter().enumerate() {
        let before = *rx.stats();
        let mut bytes = &piece.bytes[..];
        // Alternate slice feeding and byte-at-a-time pushing.
        if i % 2 == 0 {
            while !bytes.is_empty() {
                let (n, got) = rx.feed(bytes, i as u64);
                bytes = &bytes[n..];
                accepted.extend(got);
            }
        } else {
            accepted.extend(bytes.iter().filter_map(|&b| rx.push(b, i as u64)));
        }
        let valid = rx.stats().valid_frames() - before.valid_frames();
        match piece.intact {
            Some(seq) => {
                let (_, poisoned) = sent[&seq];
                reference.deliver(seq, poisoned);
                assert_eq!(valid, 1, "piece {i}: intact frame {seq} not seen as valid");
                resynced_after_garbage += usize::from(piece.after_garbage);
            }
            None => assert_eq!(valid, 0, "piece {i}: damaged frame or garbage passed the frame checks"),
        }
    }
    // Every accepted frame is one that was sent, bit for bit, in order.
    let seqs: Vec<u32> = accepted.iter().map(|a| a.seq).collect();
    assert_eq!(
        seqs, reference.accepted,
        "accepted sequence differs from the reference model"
    );
    for pair in seqs.windows(2) {
        assert!(
            firmware::link::seq::seq_newer(pair[1], pair[0]),
            "out of order: {pair:?}"
        );
    }
    for a in &accepted {
        let mut payload = [0u8; firmware::link::MAX_PAYLOAD];
        let n = a.message.encode_payload(&mut payload).expect("re-encode");
        let (sent_payload, poisoned) = &sent[&a.seq];
        assert!(!poisoned, "a NaN frame was applied");
        assert_eq!(
            &payload[..n],
            &sent_payload[..],
            "frame {} differs from what was sent",
            a.seq
        );
    }
    let s = *rx.stats();
    assert_eq!(s.accepted as usize, reference.accepted.len());
    assert_eq!(s.duplicates, reference.duplicates);
    assert_eq!(s.late, reference.late);
    assert_eq!(s.missing, reference.missing);
    assert_eq!(s.bad_payload, reference.bad_payload);
    assert_eq!(s.resyncs, 0);
    assert!(s.bad_version + s.unknown_kind + s.bad_length == 0, "{s:?}");
    // Conservation over sequence numbers: each sent one is accepted, or
    // missing (lost, damaged, poisoned, late) between the first and last
    // accepted, or outside that range.
    let first = *seqs.first().expect("something accepted");
    let last = *seqs.last().expect("something accepted");
    let span = last.wrapping_sub(first) as usize + 1;
    assert_eq!(span, s.accepted as usize + s.missing as usize);
    assert!(span <= log.sent);
    // Damage was seen: every damaged instance and garbage burst ends up in
    // a rejection counter (chunks can merge or split, so not one-to-one).
    let damaged = log.flipped + log.cut;
    assert!(s.checksum + s.truncated + s.too_long > 0);
    assert!(
        (s.rejected() - s.bad_payload) as usize >= damaged / 2,
        "{s:?} vs {log:?}"
    );
    assert!(s.too_long as usize >= log.long_bursts);
    assert!((s.garbage_bytes as usize) < log.wire_bytes);
    assert!(resynced_after_garbage > 0, "no intact frame right after garbage");
    println!(
        "seed {seed:#x}, first seq {first_seq:#x}: {log:?}\n  {s:?}\n  intact frames right after garbage, all decoded: \
         {resynced_after_garbage}"
    );
    (log, s)
}

#[test]
fn fault_injection_campaign() {
    let (log, s) = campaign(0x5EED_0001, 20_000, 0);
    assert_eq!(log.sent, 20_000);
    assert!(log.flipped > 100 && log.cut > 100 && log.dropped > 300 && log.garbage_bursts > 300);
    assert!(s.duplicates > 0 && s.late > 0 && s.missing > 0);
}

#[test]
fn fault_injection_across_the_sequence_wrap() {
    // Starts 5000 frames before u32::MAX: wrap-around must not look like
    // reordering (the reference model and the receiver agree on every frame).
    let (_, s) = campaign(0x5EED_0002, 10_000, u32::MAX - 5_000);
    assert!(s.accepted > 9_000);
}

/// Feeds `bytes` to a decoder; any frame it accepts must re-encode to the
/// same bytes, and any message it decodes must re-encode to its payload.
fn check_accepted(d: &mut Decoder, bytes: &[u8]) -> usize {
    let mut ok = 0;
    let mut rest = bytes;
    while !rest.is_empty() {
        let (n, ev) = d.feed(rest);
        rest = &rest[n..];
        if let Some(Ok(f)) = ev {
            ok += 1;
            let mut wire = [0u8; MAX_ENCODED];
            let m = frame::encode_frame(f.kind, f.seq, f.payload, &mut wire).expect("re-encode");
            let mut again = Decoder::new();
            match again.feed(&wire[..m]).1 {
                Some(Ok(g)) => assert_eq!((g.kind, g.seq, g.payload), (f.kind, f.seq, f.payload)),
                other => panic!("re-encoded frame does not decode: {other:?}"),
            }
            if let Ok(msg) = Message::decode(&f) {
                let mut payload = [0u8; firmware::link::MAX_PAYLOAD];
                let k = msg.encode_payload(&mut payload).expect("re-encode message");
                assert_eq!(&payload[..k], f.payload);
            }
        }
    }
    ok
}

#[test]
fn random_bytes_and_mutations_never_panic() {
    let mut rng = Rng(0xF022);
    let mut d = Decoder::new();
    let mut rx = Receiver::new(10);
    let (mut random_ok, mut mutated_ok, mut mutated) = (0, 0, 0);
    let mut buf = vec![0u8; 3 * MAX_ENCODED];
    for i in 0..50_000u64 {
        // Random strings, zero-heavy half the time.
        let len = rng.below(buf.len());
        let s = &mut buf[..len];
        rng.fill(s);
        if i % 2 == 0 {
            for b in s.iter_mut() {
                if *b < 64 {
                    *b = 0;
                }
            }
        }
        random_ok += check_accepted(&mut d, s);
        let (_, _) = rx.feed(s, i);
        let _ = rx.poll(i);
    }
    let mut wire = [0u8; MAX_ENCODED];
    let mut tx = Sender::new(rng.next() as u32);
    for _ in 0..50_000 {
        let m = random_message(&mut rng);
        let n = tx.encode(&m, &mut wire).expect("encode");
        let mut v = wire[..n].to_vec();
        for _ in 0..1 + rng.below(4) {
            match rng.below(6) {
                _ if v.is_empty() => v.push(rng.next() as u8),
                0 => {
                    let bit = rng.below(v.len() * 8);
                    v[bit / 8] ^= 1 << (bit % 8);
                }
                1 => v.truncate(rng.below(v.len() + 1)),
                2 => {
                    v.remove(rng.below(v.len()));
                }
                3 => v.insert(rng.below(v.len() + 1), rng.next() as u8),
                4 => {
                    let i = rng.below(v.len() + 1);
                    v.splice(i..i, wire[..n].iter().copied().take(rng.below(n)));
                }
                _ => {
                    let i = rng.below(v.len() + 1);
                    v.insert(i, 0);
                }
            }
        }
        mutated += 1;
        mutated_ok += check_accepted(&mut d, &v);
        let _ = rx.feed(&v, 0);
    }
    println!(
        "100000 inputs: {random_ok} random strings and {mutated_ok} of {mutated} mutated frames decoded as frames; \
         receiver {:?}",
        rx.stats()
    );
    assert_eq!(random_ok, 0, "random bytes passed a CRC-32");
}

#[test]
fn plant_keeps_flying_the_last_valid_plan() {
    // Controller → plant: a plan every 100 ms, each 5 samples of 60 ms
    // (300 ms of thrust); 10% of plan frames corrupted; a 1 s outage. The
    // link times out after 350 ms without a frame (3 plans lost in a row).
    let mut rng = Rng(0x0DD);
    let mut tx = Sender::new(0);
    let mut rx = Receiver::new(350_000);
    let mut keeper = PlanKeeper::new(350_000);
    let mut sent: HashMap<u32, Plan> = HashMap::new();
    let mut wire = [0u8; MAX_ENCODED];
    let (mut commands, mut past_end, mut max_age) = (0, 0, 0);
    let mut states = Vec::new();
    for step in 0..3000u64 {
        let now_us = step * 10_000; // 10 ms plant steps
        let t = now_us as f64 * 1e-6;
        let outage = (1_000_000..2_000_000).contains(&now_us);
        if step % 10 == 0 {
            let accel: Vec<[f64; 2]> = (0..5).map(|k| [step as f64, k as f64]).collect();
            let plan = Plan::new(t, 0.06, &accel).expect("plan");
            let seq = tx.next_seq();
            let n = tx.encode(&Message::Plan(plan), &mut wire).expect("encode");
            sent.insert(seq, plan);
            let mut bytes = wire[..n].to_vec();
            if rng.chance(0.1) {
                let bit = 8 + rng.below((n - 2) * 8);
                bytes[bit / 8] ^= 1 << (bit % 8);
            }
            if !outage {
                for a in bytes.iter().filter_map(|&b| rx.push(b, now_us)).collect::<Vec<_>>() {
                    let Message::Plan(p) = a.message else {
                        panic!("not a plan")
                    };
                    assert_eq!(sent.get(&a.seq), Some(&p), "applied plan differs from the one sent");
                    keeper.offer(p, now_us);
                }
            }
        }
        let state = rx.poll(now_us);
        if (1_360_000..2_000_000).contains(&now_us) {
            assert_eq!(state, LinkState::TimedOut, "at {now_us} µs");
            assert!(keeper.is_stale(now_us));
        }
        states.push(state);
        let cmd = keeper.command(t);
        if step >= 10 {
            // Always a sample of an intact plan that was sent.
            let plan = keeper.plan().expect("a plan by now");
            assert!(plan.accel().contains(&cmd.accel));
            assert!(sent.values().any(|p| p == plan));
            commands += 1;
            past_end += usize::from(cmd.hold == Hold::PastEnd);
            max_age = max_age.max(keeper.age_us(now_us).unwrap_or(0));
        }
    }
    let s = *rx.stats();
    assert!(s.checksum > 0, "{s:?}");
    assert_eq!(s.timeouts, 1, "the outage is one timeout: {s:?}");
    assert!(states.contains(&LinkState::TimedOut));
    assert_eq!(states.last(), Some(&LinkState::Up));
    assert!(max_age >= 1_000_000, "the plan aged through the outage: {max_age}");
    assert!(past_end > 50, "the outage outlasted the plan: {past_end}");
    assert!(!keeper.is_stale(2_999 * 10_000));
    println!("plant: {commands} commands, {past_end} past the plan's end, max plan age {max_age} µs, {s:?}");
}

/// One frame of `message` with sequence number `seq`, as it goes on the wire.
fn wire(message: &Message, seq: u32) -> Vec<u8> {
    let mut out = [0u8; MAX_ENCODED];
    let n = message.encode_frame(seq, &mut out).expect("a seed message frames");
    out[..n].to_vec()
}

/// The fuzz target's seeds (`firmware/fuzz/seeds/decode/`), made here from
/// the link's own encoder: a state, a plan, a heartbeat, an answer after
/// its plan frame, and a stream with garbage, a duplicate and a late frame.
fn fuzz_seeds() -> Vec<(&'static str, Vec<u8>, usize)> {
    // case B at t = 0: 10 km out, 20 km up, at rest, the Falcon 9 stage
    let state = Message::State(State {
        t: 0.0,
        x: 10_000.0,
        z: 20_000.0,
        vx: 0.0,
        vz: 0.0,
        mass: 395_700.0,
        phase: 2,
        flags: 0,
        plan_start: 0.0,
        arrival: 0.0,
        rx_next: 0,
        cone_share: -1.0,
    });
    let samples: Vec<[f64; 2]> = (0..8).map(|k| [0.5 * k as f64 - 2.0, 9.0 + 0.25 * k as f64]).collect();
    let mut plan = Plan::new(0.0, 100.0 / 150.0, &samples).expect("a seed plan");
    plan.state_seq = 7;
    plan.cycles = 40_000_000;
    plan.iterations = 24;
    plan.status = 1;
    let plan = Message::Plan(plan);
    let heartbeat = Message::Heartbeat(Heartbeat {
        uptime_us: 2_500_000,
        rx_ok: 30,
        rx_rejected: 1,
        rx_missing: 2,
        rx_timeouts: 0,
        last_rx_seq: 29,
        stack_peak: 72_000,
        boots: 2,
    });
    let answer = Message::Answer(firmware::link::Answer {
        state_seq: 7,
        decision: 1,
        flags: firmware::link::Answer::FLAG_REPLANNING | firmware::link::Answer::FLAG_PLAN,
        status: 1,
        iterations: 24,
        horizon: 100.0,
        cost: 1055.9,
        t0: 0.0,
        dt: 100.0 / 150.0,
        stages: 8,
        cycles: 40_000_000,
        solves: 1,
        ..Default::default()
    });
    let mut answer_after_plan = wire(&plan, 8);
    answer_after_plan.extend(wire(&answer, 9));
    let mut stream = vec![0x00, 0x13, 0x37, 0x00, 0xFF, 0x02, 0x00];
    stream.extend(wire(&state, 10));
    stream.extend(wire(&state, 10));
    stream.extend(wire(&heartbeat, 11));
    stream.extend(wire(&state, 9));
    // (file, bytes, frames the decoder accepts in them)
    vec![
        ("state.bin", wire(&state, 1), 1),
        ("plan.bin", wire(&plan, 2), 1),
        ("heartbeat.bin", wire(&heartbeat, 3), 1),
        ("answer.bin", answer_after_plan, 2),
        ("stream.bin", stream, 4),
    ]
}

/// The committed fuzz seeds are frames of this protocol version (after a
/// layout change or a version bump they would stop the fuzzer at the
/// version check): `UPDATE_FUZZ_SEEDS=1 cargo test -p integration-tests
/// --test link fuzz_seeds` writes them anew.
#[test]
fn fuzz_seeds_are_frames_of_this_protocol() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware/fuzz/seeds/decode");
    let update = std::env::var_os("UPDATE_FUZZ_SEEDS").is_some();
    for (name, bytes, frames) in fuzz_seeds() {
        let path = dir.join(name);
        // the decoder takes only frames of this protocol version
        assert_eq!(check_accepted(&mut Decoder::new(), &bytes), frames, "{name}");
        if update {
            std::fs::write(&path, &bytes).expect("write a fuzz seed");
            continue;
        }
        let committed = std::fs::read(&path).unwrap_or_default();
        assert!(
            committed == bytes,
            "{} is not the frame this protocol makes: run `UPDATE_FUZZ_SEEDS=1 cargo test -p integration-tests --test link fuzz_seeds`",
            path.display()
        );
    }
}
