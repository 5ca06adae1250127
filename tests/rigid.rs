//! Case B (Falcon 9 first stage, Earth, from (10 km, 20 km) at rest) flown
//! by the 2-D rigid body, as `cargo xtask sim b-rigid` flies it: plans of
//! `spec/landing_limits_n150.toml` (thrust within 60° of vertical, turning
//! at most 0.1 rad/s), the attitude controller on the side thrusters, an
//! approach gate 200 m above the pad and a terminal leg within 5° of
//! vertical, with velocity feedback on the plan between solves. With side
//! thrusters of one engine's thrust (845 kN), and of a tenth of it, it
//! lands on the pad, slowly, upright and not turning.

use firmware::attitude::AttitudeGains;
use firmware::flight::{End, Leg};
use firmware::guidance::{Config, GeneratedLimits, Horizon, Limits, Mission, Model, Mpc, Target};
use firmware::plant::{self, RigidBody2, RigidState2};
use firmware::rigid_flight::{self, Gate, NoRigidLog, RigidOutcome, RigidScenario, Steering};
use generated_solver::landing_limits_n150;

use core::f64::consts::FRAC_PI_2;

/// Case B with side thrusters of `side` N each.
fn scenario(side: f64) -> RigidScenario {
    let mut vehicle = plant::FALCON9;
    vehicle.side_thrust_max = side;
    let planet = plant::EARTH;
    // As `cargo xtask sim b`: time to go, one solve per second, planning
    // with 95 % of the thrust, in vacuum; the rigid body's window is 300 s.
    let mut config = Config::thesis(100.0, 300.0);
    config.policy = Horizon::TimeToGo;
    config.period = 1.0;
    config.min_horizon = 1.0;
    config.horizon = 300.0;
    config.retime_share = 1.0;
    let limits = Limits {
        tilt_max: 60f64.to_radians(),
        ..Limits::DEFAULT
    };
    let mission = Mission {
        target: Target {
            r: [0.0; 2],
            v: [0.0; 2],
        },
        model: Model {
            g: planet.g,
            isp: vehicle.isp,
            t_max: 0.95 * vehicle.t_max(),
            t_reserve: 0.0,
            t_min: vehicle.t_min(),
            m_dry: vehicle.dry_mass,
            drag: None,
        },
        limits,
    };
    let mut terminal = config;
    terminal.search_min = 1.0;
    terminal.horizon = 30.0;
    terminal.max_time = 60.0;
    RigidScenario {
        plant: RigidBody2::new(vehicle, planet),
        initial: RigidState2 {
            x: 10_000.0,
            z: 20_000.0,
            vx: 0.0,
            vz: 0.0,
            theta: FRAC_PI_2,
            omega: 0.0,
            m: vehicle.wet_mass,
        },
        landing: Leg { config, mission },
        gains: AttitudeGains::DEFAULT,
        steering: Steering {
            blend_time: 0.0,
            track_gain: 0.5,
            ..Steering::DEFAULT
        },
        gate: Some(Gate {
            height: 200.0,
            speed: 5.0,
            config: terminal,
            limits: Limits {
                tilt_max: 5f64.to_radians(),
                ..limits
            },
            steering: Steering {
                blend_time: 2.0,
                tilt_max: 5f64.to_radians(),
                track_gain: 0.5,
                ..Steering::DEFAULT
            },
        }),
        control_period: 0.02,
        max_step: 0.02,
    }
}

fn fly(s: &RigidScenario) -> RigidOutcome {
    let mut landing = Box::new(landing_limits_n150::Solver::new());
    let mut planner = GeneratedLimits::new(&mut landing);
    let mut mpc = Mpc::new(s.landing.config, s.landing.mission);
    rigid_flight::fly(s, &mut mpc, &mut planner, &mut NoRigidLog)
}

/// Runs `f` on a thread with room for the solver's stack frames.
fn big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(f)
        .and_then(|h| h.join().map_err(|_| std::io::Error::other("test thread panicked")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Asserts that `o` touched down within 0.5 m and 0.5 m/s of the pad at
/// rest, within 2° of vertical and turning at most 0.5°/s, through the gate.
fn assert_landed_upright(o: &RigidOutcome) {
    let s = o.last.state;
    let (d, v) = (s.x.hypot(s.z), s.vx.hypot(s.vz));
    let tilt = firmware::attitude::wrap(s.theta - FRAC_PI_2);
    assert_eq!(o.end, End::Touchdown, "{o:?}");
    assert!(d <= 0.5 && v <= 0.5, "touchdown {d} m from the pad at {v} m/s");
    assert!(tilt.abs() <= 2f64.to_radians(), "tilt {}°", tilt.to_degrees());
    assert!(s.omega.abs() <= 0.5f64.to_radians(), "ω {}°/s", s.omega.to_degrees());
    // It came down through the gate, upright and slow.
    let g = o.gate.unwrap_or_else(|| panic!("the gate was never reached: {o:?}"));
    assert!(
        g.state.x.abs() < 5.0 && (g.state.z - 200.0).abs() < 5.0,
        "gate at {:?}",
        g.state
    );
    assert!(firmware::attitude::wrap(g.state.theta - FRAC_PI_2).abs() < 10f64.to_radians());
    assert!(s.m > plant::FALCON9.dry_mass);
}

#[test]
fn one_engine_of_side_thrust_lands_case_b_upright() {
    assert_landed_upright(&big_stack(|| fly(&scenario(845e3))));
}

#[test]
fn a_tenth_of_an_engine_of_side_thrust_lands_case_b_upright() {
    assert_landed_upright(&big_stack(|| fly(&scenario(84.5e3))));
}
