//! The guidance on a remote controller: `firmware::remote::RemoteGuide`
//! over an in-memory byte stream to `firmware::controller::Server` (the
//! board loop the Teensy and QEMU images run) with the generated landing
//! and launch solvers, against the local MPC on the same flight — bit for
//! bit, with and without corrupted frames, for a landing and for a whole
//! launch, coast and landing; and a controller reset mid-flight (what its
//! watchdog does to a hang), after which the landing must still land.

use std::collections::VecDeque;

use firmware::cases::{self, Guidance};
use firmware::controller::{Controller, Flight, Server};
use firmware::flight::{self, FlightLog, NoLog, Outcome, Scenario};
use firmware::guidance::{
    Generated, GeneratedLanding, GeneratedLaunch, Horizon, Mpc, Phase, Plan, Planner, Problem, Report,
};
use firmware::link::{Answer, Message};
use firmware::plant::State2;
use firmware::remote::{Faulty, RemoteError, RemoteGuide, Timing, Transport, TransportError};
use generated_solver::{landing_n150, launch_n150};
use integration_tests::dummy_landing;

/// The controller board in this process: every byte sent is fed to the
/// server at once, its answer queued for `recv`. The clock moves only when
/// `recv` waits for nothing.
struct Loopback {
    server: Server,
    landing: Box<landing_n150::Solver>,
    launch: Box<launch_n150::Solver>,
    out: VecDeque<u8>,
    clock_us: u64,
    cycles: u64,
    /// The flight the board's controller flies (again, after a reset).
    flight: Flight,
    /// Writes from the plant so far.
    sends: u32,
    /// At this write the controller acknowledges the state, hangs in its
    /// guidance step and is reset by its watchdog: nothing after the
    /// acknowledgement goes out, and a fresh server (fresh solvers) boots
    /// and sends its boot heartbeat.
    reset_at: Option<u32>,
    /// The first answer of the server that booted after the reset.
    after_reset: Option<Answer>,
    /// Boots of the board's controller, counted as a board that keeps the
    /// count in memory no reset clears ([`Server::set_boots`]).
    boots: u32,
    /// Whether the board sends a heartbeat whenever the plant waits for
    /// nothing, as the Teensy controller does four times a second.
    beats: bool,
}

impl Loopback {
    /// Feeds `bytes` to the server; what it writes goes to `sent`.
    fn serve(&mut self, bytes: &[u8], sent: &mut Vec<u8>) {
        let mut planner = Generated::new(&mut self.landing, &mut self.launch);
        for &b in bytes {
            let cycles = &mut self.cycles;
            let mut clock = || {
                *cycles += 1;
                *cycles
            };
            let got = self
                .server
                .push(b, self.clock_us, &mut planner, &mut clock, &mut |w| sent.extend(w));
            if let Some(Message::Answer(a)) = got
                && self.after_reset.is_none()
                && self.reset_at.is_some_and(|at| self.sends > at)
            {
                self.after_reset = Some(a);
            }
        }
    }
}

impl Transport for Loopback {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.sends += 1;
        if self.reset_at == Some(self.sends) {
            let mut sent = Vec::new();
            self.serve(bytes, &mut sent);
            // the acknowledging heartbeat, the first frame: 0x00 .. 0x00
            let ack = sent
                .iter()
                .enumerate()
                .filter(|&(_, &b)| b == 0)
                .nth(1)
                .map_or(0, |(i, _)| i + 1);
            self.out.extend(sent.get(..ack).unwrap_or(&[]));
            let Some(controller) = Controller::with_flights(&[self.flight]) else {
                return Err(TransportError("the scenario does not fly"));
            };
            self.server = Server::new(controller, 10_000_000);
            self.boots += 1;
            self.server.set_boots(self.boots);
            *self.landing = landing_n150::Solver::new();
            *self.launch = launch_n150::Solver::new();
            let boot = self.server.heartbeat(0);
            let out = &mut self.out;
            self.server.send(&Message::Heartbeat(boot), &mut |w| out.extend(w));
            return Ok(());
        }
        let mut sent = Vec::new();
        self.serve(bytes, &mut sent);
        self.out.extend(sent);
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout_us: u64) -> Result<usize, TransportError> {
        if self.out.is_empty() {
            self.clock_us += timeout_us;
            if self.beats {
                let beat = self.server.heartbeat(self.clock_us);
                let out = &mut self.out;
                self.server.send(&Message::Heartbeat(beat), &mut |w| out.extend(w));
            }
            return Ok(0);
        }
        let n = buf.len().min(self.out.len());
        for (d, s) in buf.iter_mut().zip(self.out.drain(..n)) {
            *d = s;
        }
        Ok(n)
    }

    fn now_us(&mut self) -> u64 {
        self.clock_us
    }
}

fn loopback(s: &Scenario) -> Loopback {
    let flight = Flight::of(s);
    let controller = Controller::with_flights(&[flight]).unwrap_or_else(|| unreachable!("the scenario flies"));
    let mut server = Server::new(controller, 10_000_000);
    server.set_boots(1);
    Loopback {
        server,
        landing: Box::new(landing_n150::Solver::new()),
        launch: Box::new(launch_n150::Solver::new()),
        out: VecDeque::new(),
        clock_us: 0,
        cycles: 0,
        flight,
        sends: 0,
        reset_at: None,
        after_reset: None,
        boots: 1,
        beats: false,
    }
}

/// Every plant step as bits, and the phases flown in order.
#[derive(Default, PartialEq, Debug)]
struct Trace {
    steps: Vec<[u64; 8]>,
    phases: Vec<Phase>,
}

impl FlightLog for Trace {
    fn sample(&mut self, t: f64, p: Phase, s: &State2, thrust: [f64; 2]) {
        let v = [t, s.x, s.z, s.vx, s.vz, s.m, thrust[0], thrust[1]];
        self.steps.push(v.map(f64::to_bits));
        if self.phases.last() != Some(&p) {
            self.phases.push(p);
        }
    }
}

fn local(s: &Scenario) -> (Outcome, Trace) {
    let leg = s
        .launch
        .or(s.landing)
        .unwrap_or_else(|| unreachable!("the scenario flies"));
    let mut mpc = Mpc::new(leg.config, leg.mission);
    let mut landing = Box::new(landing_n150::Solver::new());
    let mut launch = Box::new(launch_n150::Solver::new());
    let mut planner = Generated::new(&mut landing, &mut launch);
    let mut trace = Trace::default();
    let o = flight::fly(s, &mut mpc, &mut planner, &mut trace);
    (o, trace)
}

fn bits(o: &Outcome) -> [u64; 6] {
    let s = o.last.state;
    [o.last.t, s.x, s.z, s.vx, s.vz, s.m].map(f64::to_bits)
}

/// Runs `f` on a thread with room for the solvers and plans.
fn big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(f)
        .and_then(|h| h.join().map_err(|_| std::io::Error::other("test thread panicked")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Flies `s` through the loopback controller and checks it against the
/// local flight bit for bit (end, state, counters, every plant step);
/// returns the remote flight, its guide and its trace.
fn remote_as_local(s: &Scenario) -> (Outcome, RemoteGuide<Loopback>, Trace) {
    let (want, want_trace) = local(s);
    assert_eq!(want.end, flight::End::Touchdown);
    let mut guide = RemoteGuide::new(loopback(s), 0, Timing::DEFAULT);
    let mut trace = Trace::default();
    let got = flight::fly_with(s, &mut guide, &mut trace);
    assert_eq!(guide.error(), None);
    assert_eq!(bits(&got), bits(&want));
    assert_eq!(got.stats, want.stats);
    assert_eq!(got.end, want.end);
    assert!(trace == want_trace, "the trajectories differ");
    (got, guide, trace)
}

#[test]
fn the_remote_guide_flies_the_local_landing_bit_for_bit() {
    big_stack(|| {
        let s = dummy_landing(Horizon::TimeToGo);
        let (got, guide, _) = remote_as_local(&s);
        let ex = guide.exchanges();
        assert_eq!((ex.resends, ex.given_up, ex.incomplete), (0, 0, 0));
        assert_eq!(guide.rx_stats().rejected(), 0);
        println!(
            "{} guidance steps, {} solves, {} frames from the controller",
            ex.steps,
            got.stats.solves,
            guide.rx_stats().accepted
        );
    });
}

#[test]
fn the_remote_guide_flies_a_whole_launch_and_landing_bit_for_bit() {
    big_stack(|| {
        let s = case_e();
        assert!(s.launch.is_some() && s.landing.is_some());
        let (got, guide, trace) = remote_as_local(&s);
        assert_eq!(guide.rx_stats().rejected(), 0);
        assert_eq!(trace.phases, [Phase::Launch, Phase::Coast, Phase::Landing]);
        println!(
            "case e remote: {} guidance steps, {} solves, touchdown at {:.2} s",
            guide.exchanges().steps,
            got.stats.solves,
            got.last.t
        );
    });
}

/// The whole-flight Teensy controller's planner without its shared region:
/// the one-phase back ends, picked by the problem's phase.
struct ByPhase {
    landing: Box<landing_n150::Solver>,
    launch: Box<launch_n150::Solver>,
}

impl Planner for ByPhase {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        match problem.phase {
            Phase::Landing => GeneratedLanding::new(&mut self.landing).solve(problem, t0, plan),
            _ => GeneratedLaunch::new(&mut self.launch).solve(problem, t0, plan),
        }
    }
}

#[test]
fn the_one_phase_back_ends_fly_a_whole_flight_as_the_two_solver_one() {
    big_stack(|| {
        let s = case_e();
        let (want, want_trace) = local(&s);
        let leg = s.launch.unwrap_or_else(|| unreachable!("case e launches"));
        let mut mpc = Mpc::new(leg.config, leg.mission);
        let mut planner = ByPhase {
            landing: Box::new(landing_n150::Solver::new()),
            launch: Box::new(launch_n150::Solver::new()),
        };
        let mut trace = Trace::default();
        let got = flight::fly(&s, &mut mpc, &mut planner, &mut trace);
        assert_eq!(bits(&got), bits(&want));
        assert_eq!(got.stats, want.stats);
        assert!(trace == want_trace, "the trajectories differ");
    });
}

/// Case E with the thesis's guidance: the Dummy Rocket launches on Mars,
/// coasts and lands.
fn case_e() -> Scenario {
    cases::find("e")
        .map(|c| c.scenario(&Guidance::DEFAULT, true))
        .unwrap_or_else(|| unreachable!("case e is compiled in"))
}

#[test]
fn corrupted_frames_are_sent_again_and_the_landing_does_not_change() {
    big_stack(|| {
        let s = dummy_landing(Horizon::TimeToGo);
        let (want, _) = local(&s);
        let link = Faulty::new(loopback(&s), 0.05, 7);
        let mut guide = RemoteGuide::new(link, 0, Timing::DEFAULT);
        let got = flight::fly_with(&s, &mut guide, &mut NoLog);
        assert_eq!(guide.error(), None);
        let (up, down) = (guide.transport().up, guide.transport().down);
        assert!(
            up.corrupted > 0 && down.corrupted > 0,
            "no faults injected: {up:?} {down:?}"
        );
        let ex = *guide.exchanges();
        assert!(ex.resends > 0, "{ex:?}");
        assert_eq!(ex.given_up, 0);
        assert!(guide.rx_stats().checksum > 0);
        // A resent state is answered from the controller's last step: the
        // flight is the fault-free one.
        assert_eq!(bits(&got), bits(&want));
        assert_eq!(got.stats, want.stats);
        let (steps, repeats) = guide.transport().inner.server.steps();
        assert_eq!(steps, ex.steps, "each step solved once");
        assert_eq!(ex.restarts, 0, "{ex:?}");
        println!(
            "faults: {} of {} frames up, {} of {} down; {} resends, {} repeated answers, {} incomplete",
            up.corrupted, up.frames, down.corrupted, down.frames, ex.resends, repeats, ex.incomplete
        );
    });
}

/// Flies `s` with the loopback controller reset at its `at`-th write from
/// the plant; checks that the plant took the restarted controller's frames
/// at once, that the rebooted controller resumed the phase without a
/// search, and that the flight still landed within 0.5 m and 0.5 m/s;
/// returns the flight and its guide.
fn reset_at(s: &Scenario, at: u32) -> (Outcome, RemoteGuide<Loopback>) {
    let mut board = loopback(s);
    board.reset_at = Some(at);
    let mut guide = RemoteGuide::new(board, 0, Timing::DEFAULT);
    let got = flight::fly_with(s, &mut guide, &mut NoLog);
    assert_eq!(guide.error(), None);
    assert_eq!(got.end, flight::End::Touchdown);
    let (d, v) = got.miss();
    assert!(d <= 0.5 && v <= 0.5, "landed {d} m from the pad at {v} m/s");
    // the state lost with the hang is sent once more; the rebooted
    // controller numbers on from what the plant expects (`State::rx_next`),
    // so only its boot heartbeat is old to the plant and no resync is needed
    let rs = *guide.rx_stats();
    assert_eq!((rs.resyncs, rs.late + rs.duplicates), (0, 1), "{rs:?}");
    let ex = *guide.exchanges();
    assert_eq!((ex.resends, ex.given_up), (1, 0), "{ex:?}");
    // its heartbeats say it restarted, once
    assert_eq!(ex.restarts, 1, "{ex:?}");
    // the rebooted controller picked the phase up at the arrival the plant
    // flew: a fresh start's two solves, or a failed one and at most six
    // retimes of two, never a search (its grid alone is 12 horizons of two
    // solves each)
    let first = guide.transport().after_reset;
    assert!(
        first.is_some_and(|a| a.flags & Answer::FLAG_SEARCH == 0 && (1..=13).contains(&a.solves)),
        "{first:?}"
    );
    println!(
        "reset at write {at}: {} resend, {} late and {} repeated frames; the rebooted controller's first \
         step {} solves (decision {}); landed {d:.6} m from the pad at {v:.6} m/s ({} solves)",
        ex.resends,
        rs.late,
        rs.duplicates,
        first.map_or(0, |a| a.solves),
        first.map_or(0, |a| a.decision),
        got.stats.solves
    );
    (got, guide)
}

#[test]
fn a_controller_reset_mid_landing_is_followed_and_the_landing_still_lands() {
    big_stack(|| {
        let s = dummy_landing(Horizon::TimeToGo);
        let (want, _) = local(&s);
        // some way into the landing's guidance steps (a write per state)
        let (got, guide) = reset_at(&s, want.stats.solves / 4);
        println!("without the reset: {} solves", want.stats.solves);
        assert!(guide.transport().after_reset.is_some());
        assert_ne!(bits(&got), bits(&want), "the reset changed nothing");
    });
}

#[test]
fn a_controller_reset_before_its_first_answer_is_seen_by_its_boot_count() {
    big_stack(|| {
        // The hang comes in the phase's first step (its arrival-time
        // search), after the acknowledgement: of the controller before the
        // reset the plant heard only that heartbeat, whose uptime and
        // counts the rebooted controller's next one matches (its boot
        // heartbeat repeats a sequence number and is dropped); only the
        // boot count tells.
        let s = dummy_landing(Horizon::TimeToGo);
        let (want, _) = local(&s);
        let mut board = loopback(&s);
        board.reset_at = Some(1);
        let mut guide = RemoteGuide::new(board, 0, Timing::DEFAULT);
        let got = flight::fly_with(&s, &mut guide, &mut NoLog);
        assert_eq!(guide.error(), None);
        let ex = *guide.exchanges();
        assert_eq!((ex.restarts, ex.resends), (1, 1), "{ex:?}");
        assert_eq!(guide.transport().boots, 2);
        // the rebooted controller began the phase again (nothing was
        // flown yet): the flight is the fault-free one
        let first = guide.transport().after_reset;
        assert!(first.is_some_and(|a| a.flags & Answer::FLAG_SEARCH != 0), "{first:?}");
        assert_eq!(bits(&got), bits(&want));
    });
}

#[test]
fn a_restarted_plant_numbers_on_from_the_controllers_heartbeat_and_flies_again() {
    big_stack(|| {
        // One flight, then the simulation board restarts (a fresh guide,
        // its sequence numbers from 0) and flies again against the same
        // controller, which beats as the Teensy does: the first state is
        // old to the controller and dropped, its heartbeat names the
        // number it expects, and the plant numbers on from there. The
        // second flight begins the phase anew: the fault-free flight.
        let s = dummy_landing(Horizon::TimeToGo);
        let (want, _) = local(&s);
        let mut first = RemoteGuide::new(loopback(&s), 0, Timing::DEFAULT);
        let got = flight::fly_with(&s, &mut first, &mut NoLog);
        assert_eq!(bits(&got), bits(&want));
        let mut board = std::mem::replace(first.transport_mut(), loopback(&s));
        board.beats = true;
        let accepted = board.server.rx_stats().accepted;
        let mut again = RemoteGuide::new(board, 0, Timing::DEFAULT);
        let got = flight::fly_with(&s, &mut again, &mut NoLog);
        assert_eq!(again.error(), None);
        let ex = *again.exchanges();
        assert_eq!((ex.resends, ex.given_up, ex.restarts), (1, 0, 0), "{ex:?}");
        // the controller dropped the one state numbered from 0 (a number
        // its window saw accepted), and never had to follow the new count
        let rx = *again.transport().server.rx_stats();
        assert_eq!((rx.late + rx.duplicates, rx.resyncs), (1, 0), "{rx:?}");
        assert!(rx.accepted > accepted);
        assert_eq!(bits(&got), bits(&want));
        // and the controller counts the new flight's solves from zero
        assert_eq!(got.stats, want.stats);
    });
}

#[test]
fn a_controller_reset_mid_launch_picks_the_launch_up_and_the_flight_lands() {
    big_stack(|| {
        // case E's launch: the rebooted controller gets a guidance step's
        // state, with the mission in its flags and the arrival time of the
        // plan flown, and picks the launch up from it. Its boot heartbeat
        // repeats a number the plant's window accepted at the 10th write
        // and is late at the 20th. At the 39th (t = 38 s) the launch is
        // replanning against failed solves, and the rebooted controller
        // finds no plan for the first state it gets: the plant flies its
        // own (this once gave up the step: eight answers of two old frames
        // each never added up to a resync).
        let s = case_e();
        for at in [10, 20, 39] {
            let (got, guide) = reset_at(&s, at);
            assert!(got.launch_end.is_some() && got.landing_start.is_some());
            let first = guide.transport().after_reset;
            let planless = first.is_some_and(|a| a.flags & Answer::FLAG_PLAN == 0);
            assert_eq!(planless, at == 39, "{first:?}");
        }
    });
}

#[test]
fn remote_errors_read_as_words() {
    // the simulation board logs them with `Display` (`Debug` of a string
    // would bring core's escaping, and its recursion, into the image)
    assert_eq!(
        RemoteError::Transport(TransportError("the emulator exited")).to_string(),
        "the link to the controller failed: the emulator exited"
    );
    assert_eq!(
        RemoteError::NoAnswer { attempts: 8 }.to_string(),
        "no complete answer after 8 attempts"
    );
    assert!(
        RemoteError::Refused
            .to_string()
            .starts_with("the controller refused the state")
    );
}
