//! Closed-loop guidance on short landings: the plant (with drag and lift)
//! flown by the MPC over the generated landing solver, for each horizon
//! policy, plus the fallback to the last feasible plan and determinism.

use firmware::flight::{self, End, FlightLog, Outcome, Scenario};
use firmware::guidance::{
    Burn, Decision, Generated, GeneratedLandingF32, Horizon, Ignition, Mpc, Phase, Plan, Planner, Problem, Report,
};
use firmware::plant::{self, State2};
use generated_solver::{landing_f32_n150, landing_n150, launch_n150};
use integration_tests::dummy_landing;

/// Counts decisions.
#[derive(Default)]
struct Count {
    kept: usize,
    replanned: usize,
    retimed: usize,
    samples: usize,
}

impl FlightLog for Count {
    fn sample(&mut self, _t: f64, _p: Phase, _s: &State2, _thrust: [f64; 2]) {
        self.samples += 1;
    }
    fn decision(&mut self, _t: f64, _p: Phase, d: &Decision) {
        match d {
            Decision::KeptLastPlan { .. } => self.kept += 1,
            Decision::Replanned { .. } => self.replanned += 1,
            Decision::Retimed { .. } => {
                self.replanned += 1;
                self.retimed += 1;
            }
            _ => {}
        }
    }
}

fn fly<P: Planner, L: FlightLog>(s: &Scenario, planner: &mut P, log: &mut L) -> Outcome {
    let leg = s.landing.unwrap_or_else(|| unreachable!());
    let mut mpc = Mpc::new(leg.config, leg.mission);
    flight::fly(s, &mut mpc, planner, log)
}

fn with_generated<T>(f: impl FnOnce(&mut Generated<'_>) -> T) -> T {
    let mut landing = Box::new(landing_n150::Solver::new());
    let mut launch = Box::new(launch_n150::Solver::new());
    let mut g = Generated::new(&mut landing, &mut launch);
    f(&mut g)
}

/// Runs `f` on a thread with room for the solvers built on the stack.
fn big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(f)
        .and_then(|h| h.join().map_err(|_| std::io::Error::other("test thread panicked")))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn touchdown(o: &Outcome) -> (f64, f64) {
    let s = o.last.state;
    (s.x.hypot(s.z), s.vx.hypot(s.vz))
}

/// The burn of every plan flown, measured over the guidance period it was
/// flown for.
struct Burns {
    isp: f64,
    period: f64,
    replans: usize,
    flown: Vec<Burn>,
}

impl FlightLog for Burns {
    fn decision(&mut self, _t: f64, _p: Phase, d: &Decision) {
        if matches!(d, Decision::Replanned { .. } | Decision::Retimed { .. }) {
            self.replans += 1;
        }
    }
    fn plan(&mut self, t: f64, _p: Phase, plan: &Plan) {
        self.flown.push(plan.burn(self.isp, t + self.period));
    }
}

#[test]
fn in_vacuum_the_flown_plans_burn_only_for_thrust() {
    let (o, log) = big_stack(|| {
        let mut s = dummy_landing(Horizon::TimeToGo);
        s.plant.aero = false;
        let leg = s.landing.unwrap_or_else(|| unreachable!());
        let mut log = Burns {
            isp: s.plant.vehicle.isp,
            period: leg.config.period,
            replans: 0,
            flown: Vec::new(),
        };
        let o = with_generated(|g| fly(&s, g, &mut log));
        (o, log)
    });
    assert_eq!(o.end, End::Touchdown, "{o:?}");
    assert_eq!(log.flown.len(), log.replans, "every plan flown is logged once");
    let burned: f64 = log.flown.iter().map(|b| b.burned).sum();
    let beyond: f64 = log.flown.iter().map(|b| b.unthrusted).sum();
    // lossless convexification: the slack is tight wherever the plans burn
    assert!(burned > 100.0, "the plans burn {burned} kg");
    assert!(
        beyond <= 1e-3 * burned,
        "{beyond} of {burned} kg burned beyond the thrust"
    );
}

#[test]
fn time_to_go_lands_on_the_pad_gently() {
    let (o, log) = big_stack(|| {
        let mut log = Count::default();
        let o = with_generated(|g| fly(&dummy_landing(Horizon::TimeToGo), g, &mut log));
        (o, log)
    });
    let (d, v) = touchdown(&o);
    assert_eq!(o.end, End::Touchdown, "{o:?}");
    assert!(d <= 0.5 && v <= 0.5, "touchdown {d} m from the pad at {v} m/s");
    assert!(o.stats.failures == 0 || log.replanned > 0);
    assert!(log.samples > 100);
    // The plan ends just off the ground (drag is not in the guidance model)
    // and the terminal descent sets the vehicle down at its sink rate.
    let handover = o
        .terminal_descent
        .unwrap_or_else(|| panic!("no terminal descent: {o:?}"));
    assert!(handover.state.z <= flight::TERMINAL_HEIGHT, "{handover:?}");
    assert!(v <= flight::TERMINAL_RATE + 0.05, "touchdown at {v} m/s");
}

/// The f32 landing solver (`spec/landing_f32_n150.toml`, what the emulated
/// controller `qemu-controller-f32` flies) lands the Dummy Rocket as the
/// f64 one does, and its plans are used: no solve of the flight is left
/// unusable for want of precision beyond those the f64 solver also fails.
#[test]
fn the_f32_landing_solver_lands_on_the_pad_gently() {
    let ((o32, log32), o64) = big_stack(|| {
        let s = dummy_landing(Horizon::TimeToGo);
        let mut solver = Box::new(landing_f32_n150::Solver::new());
        let mut log = Count::default();
        let o32 = fly(&s, &mut GeneratedLandingF32::new(&mut solver), &mut log);
        let o64 = with_generated(|g| fly(&s, g, &mut Count::default()));
        ((o32, log), o64)
    });
    let (d, v) = touchdown(&o32);
    assert_eq!(o32.end, End::Touchdown, "{o32:?}");
    assert!(
        d <= 0.5 && v <= flight::TERMINAL_RATE + 0.05,
        "touchdown {d} m from the pad at {v} m/s"
    );
    assert!(log32.replanned > 0);
    assert!(
        o32.stats.failures <= o64.stats.failures,
        "f32: {:?}, f64: {:?}",
        o32.stats,
        o64.stats
    );
}

/// The decreasing horizon (TPUF, thesis §3.4.2) lands the Dummy Rocket
/// for factors from 0.1 to 0.5, each from the nominal start and two around
/// it. Flown to the letter, the schedule shrinks the horizon below what the
/// vehicle can still fly at most of these factors (with 0.2 a solve at
/// t = 12 s comes out infeasible, every later one too, and the vehicle hits
/// the ground 141 m out at 161 m/s); the controller falls back to time to
/// go after two failed solves in a row (`Config::tpuf_fallback`), so a
/// fallback shows as a retime. At 0.1 the schedule flies without one.
#[test]
fn decreasing_horizon_lands_within_the_thesis_margins() {
    for factor in [0.1, 0.2, 0.3, 0.5] {
        for (dx, dvz) in [(0.0, 0.0), (20.0, 0.0), (-20.0, 2.0)] {
            let (o, log) = big_stack(move || {
                let mut log = Count::default();
                let o = with_generated(|g| {
                    let mut s = dummy_landing(Horizon::Tpuf(factor));
                    s.initial.x += dx;
                    s.initial.vz += dvz;
                    fly(&s, g, &mut log)
                });
                (o, log)
            });
            let (d, v) = touchdown(&o);
            let at = format!("TPUF {factor}, start x + {dx} m, vz + {dvz} m/s");
            assert_eq!(o.end, End::Touchdown, "{at}: {o:?}");
            // The margin, inside the thesis's (2 m, 2 m/s).
            assert!(d <= 0.5 && v <= 0.5, "{at}: touchdown {d} m from the pad at {v} m/s");
            if factor == 0.1 {
                assert_eq!(log.retimed, 0, "{at}: fell back to time to go");
            } else {
                assert!(log.retimed > 0, "{at}: no fallback to time to go");
            }
        }
    }
}

#[test]
fn receding_horizon_never_lands() {
    let (o, log) = big_stack(|| {
        let mut log = Count::default();
        let o = with_generated(|g| fly(&dummy_landing(Horizon::Receding), g, &mut log));
        (o, log)
    });
    // The target recedes with the vehicle: the window runs out in the air.
    assert_eq!(o.end, End::Timeout, "{o:?}");
    assert!(o.last.state.z > 1.0, "still in the air: z = {}", o.last.state.z);
    assert!(log.replanned >= 50, "it kept solving ({} solves)", log.replanned);
}

/// Fails every solve between 5 s and 10 s of flight, as a solver in
/// trouble would.
struct Flaky<'a, 'b> {
    inner: &'a mut Generated<'b>,
}

impl Planner for Flaky<'_, '_> {
    fn solve(&mut self, problem: &Problem, t0: f64, plan: &mut Plan) -> Report {
        if (5.0..10.0).contains(&t0) {
            return Report::rejected(generated_solver::ipm::Status::NumericalError);
        }
        self.inner.solve(problem, t0, plan)
    }
}

#[test]
fn failed_solves_fly_the_last_feasible_plan() {
    let (o, log) = big_stack(|| {
        let mut log = Count::default();
        let o = with_generated(|g| {
            let mut flaky = Flaky { inner: g };
            fly(&dummy_landing(Horizon::TimeToGo), &mut flaky, &mut log)
        });
        (o, log)
    });
    assert_eq!(log.kept, 5, "the five failed guidance steps flew the last plan");
    let (d, v) = touchdown(&o);
    assert_eq!(o.end, End::Touchdown);
    assert!(d <= 0.5 && v <= 0.5, "touchdown {d} m from the pad at {v} m/s");
}

#[test]
fn flights_are_deterministic() {
    let (a, b) = big_stack(|| {
        let a = with_generated(|g| fly(&dummy_landing(Horizon::TimeToGo), g, &mut Count::default()));
        let b = with_generated(|g| fly(&dummy_landing(Horizon::TimeToGo), g, &mut Count::default()));
        (a, b)
    });
    assert_eq!(a.last.t.to_bits(), b.last.t.to_bits());
    assert_eq!(a.last.state, b.last.state);
    assert_eq!(a.stats, b.stats);
}

/// The Dummy Rocket falling on Mars from 5 km with a throttle floor of 30 %:
/// lit, its engine pushes at least 4.7 times its weight, so it cannot hover,
/// and every second it burns before the final braking is wasted.
fn floored_mars_landing(ignition: Ignition) -> Scenario {
    let mut s = dummy_landing(Horizon::TimeToGo);
    s.plant.vehicle.min_throttle = 0.3;
    s.plant.planet = plant::MARS;
    s.initial = State2 {
        x: 600.0,
        z: 5000.0,
        vx: -20.0,
        vz: 0.0,
        m: 14_500.0,
    };
    if let Some(leg) = s.landing.as_mut() {
        leg.mission.model.g = plant::MARS.g;
        leg.mission.model.t_min = s.plant.vehicle.t_min();
        leg.config.ignition = ignition;
    }
    s
}

/// When the engine first produced thrust.
#[derive(Default)]
struct FirstBurn(Option<f64>);

impl FlightLog for FirstBurn {
    fn sample(&mut self, t: f64, _p: Phase, _s: &State2, thrust: [f64; 2]) {
        if self.0.is_none() && thrust != [0.0; 2] {
            self.0 = Some(t);
        }
    }
}

#[test]
fn free_ignition_lands_a_vehicle_that_cannot_hover() {
    let [(now, _, _), (free, ignition, burn)] = big_stack(|| {
        [Ignition::Now, Ignition::Free].map(|i| {
            let s = floored_mars_landing(i);
            let leg = s.landing.unwrap_or_else(|| unreachable!());
            let mut mpc = Mpc::new(leg.config, leg.mission);
            let mut log = FirstBurn::default();
            let o = with_generated(|g| flight::fly(&s, &mut mpc, g, &mut log));
            (o, mpc.ignition(), log.0)
        })
    });
    // both land; lit at once the floor burns four times the propellant
    let burnt = |o: &Outcome| o.landing_start.map_or(f64::NAN, |m| m.state.m) - o.last.state.m;
    for (name, o) in [("now", &now), ("free", &free)] {
        let (d, v) = touchdown(o);
        let h = o.terminal_descent.map_or(f64::NAN, |m| m.state.z);
        eprintln!(
            "ignition {name}: {d:.3} m from the pad at {v:.3} m/s, {:.0} kg burnt, terminal descent from {h:.3} m",
            burnt(o)
        );
    }
    for o in [&now, &free] {
        let (d, v) = touchdown(o);
        assert_eq!(o.end, End::Touchdown, "{o:?}");
        // the engine cannot hover, so the terminal descent cuts it and the
        // vehicle drops its last centimetres (1.1 m/s from 17 cm on Mars)
        assert!(d <= 0.5 && v <= 1.5, "touchdown {d} m from the pad at {v} m/s");
    }
    assert!(
        burnt(&free) < 0.25 * burnt(&now),
        "{} kg vs {} kg",
        burnt(&free),
        burnt(&now)
    );
    // lit 45 s into the 5 km fall, the engine off until then: the first
    // thrust is in the plant step after the ignition
    let t = ignition.unwrap_or(f64::NAN);
    eprintln!("ignition free: lit at {t:.2} s");
    assert!(t > 10.0, "lit at {t} s");
    let first = burn.unwrap_or(f64::NAN);
    assert!(
        first > t && first <= t + 0.05 + 1e-9,
        "first thrust at {first} s, ignition at {t} s"
    );
}
