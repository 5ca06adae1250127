//! The plant library (`firmware::plant`) through its public API, checked
//! against closed forms computed here: ballistic arcs, drop and apogee
//! times, the rocket equation, burnout time, RK4's order, the thesis's
//! CD/CL tables (retyped from THESIS-FACTS) and the rigid body's rotation.

use core::f64::consts::PI;
use firmware::plant::{
    DUMMY, EARTH, Event, Events, FALCON9, G0, MARS, MOON, Planet, PointMass2, PointMass3, RigidBody2, RigidCmd,
    RigidState2, State2, State3, Vehicle, aero,
};

const ALL: Events = Events {
    touchdown: true,
    apogee: true,
    burnout: true,
};
const NONE: Events = Events {
    touchdown: false,
    apogee: false,
    burnout: false,
};

fn vacuum(vehicle: Vehicle, planet: Planet) -> PointMass2 {
    PointMass2 {
        vehicle,
        planet,
        aero: false,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Retyped from THESIS-FACTS ("Aerodynamics"), rows Mach, columns AoA k π/6.
const MACH: [f64; 9] = [0.0, 0.5, 0.8, 1.0, 1.2, 1.6, 2.0, 4.0, 1000.0];
const CD: [[f64; 7]; 9] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.9, 1.2, 1.7, 2.0, 1.5, 1.2, 0.4],
    [1.1, 1.4, 2.8, 3.3, 2.9, 1.6, 0.5],
    [1.1, 2.8, 4.2, 4.5, 3.8, 2.2, 1.0],
    [1.4, 2.8, 4.5, 5.5, 5.0, 2.6, 1.2],
    [1.6, 2.8, 4.2, 5.2, 4.5, 2.6, 1.3],
    [1.6, 2.3, 4.3, 5.4, 4.2, 2.2, 1.4],
    [1.7, 2.0, 4.0, 4.9, 3.3, 2.0, 1.3],
    [1.7, 2.0, 4.0, 4.9, 3.3, 2.0, 1.3],
];
const CL: [[f64; 7]; 9] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.5, 0.6, 0.0, -0.3, -0.5, 0.0],
    [0.0, 0.7, 1.1, 0.0, -1.1, -1.1, 0.0],
    [0.0, 1.8, 1.5, 0.0, -1.8, -1.8, 0.0],
    [0.0, 1.6, 1.5, 0.0, -1.4, -1.4, 0.0],
    [0.0, 1.3, 1.6, 0.0, -1.6, -1.4, 0.0],
    [0.0, 1.1, 1.6, 0.0, -1.4, -1.2, 0.0],
    [0.0, 0.6, 1.7, 0.0, -1.1, -0.9, 0.0],
    [0.0, 0.6, 1.7, 0.0, -1.1, -0.9, 0.0],
];

fn aoa_column(k: usize) -> f64 {
    k as f64 * PI / 6.0
}

// ---------------------------------------------------------------- ballistic

#[test]
fn vacuum_ballistic_arc_matches_the_closed_form() {
    let s0 = State2 {
        x: 10.0,
        z: 500.0,
        vx: 12.0,
        vz: 30.0,
        m: 15e3,
    };
    for (plant, t0, duration, step) in [
        (PointMass2::new(DUMMY, MOON), 0.0, 20.0, 0.1),
        (vacuum(DUMMY, EARTH), 5.0, 7.3, 0.25),
        (vacuum(FALCON9, MARS), -2.0, 11.0, 1.0),
    ] {
        let g = plant.planet.g;
        let end = plant.propagate(t0, s0, duration, step, NONE, |_, _| [0.0; 2], |_, _, _| {});
        let t = duration;
        assert_eq!(end.event, None);
        assert!(close(end.t, t0 + duration, 1e-12));
        assert!(close(end.state.x, 10.0 + 12.0 * t, 1e-9), "{end:?}");
        assert!(close(end.state.z, 500.0 + 30.0 * t - 0.5 * g * t * t, 1e-9), "{end:?}");
        assert!(close(end.state.vx, 12.0, 1e-12));
        assert!(close(end.state.vz, 30.0 - g * t, 1e-9));
        assert_eq!(end.state.m, 15e3);
    }
}

#[test]
fn apogee_is_located_at_vz0_over_g() {
    for (plant, t0, vz0, step) in [
        (PointMass2::new(DUMMY, MOON), 0.0, 30.0, 0.1),
        (vacuum(DUMMY, EARTH), 3.0, 47.3, 0.25),
        (vacuum(DUMMY, MARS), 0.0, 11.0, 0.7),
    ] {
        let g = plant.planet.g;
        let s0 = State2 {
            x: 0.0,
            z: 0.0,
            vx: 5.0,
            vz: vz0,
            m: 12e3,
        };
        let end = plant.propagate(t0, s0, 100.0, step, ALL, |_, _| [0.0; 2], |_, _, _| {});
        let dt = (end.t - t0 - vz0 / g).abs();
        println!(
            "apogee on {}: |t - vz0/g| = {dt:.2e} s, vz = {:.2e}",
            plant.planet.name, end.state.vz
        );
        assert_eq!(end.event, Some(Event::Apogee));
        assert!(dt <= 1e-9);
        assert!(end.state.vz <= 0.0 && end.state.vz.abs() <= 1e-9 * vz0);
        assert!(close(end.state.z, vz0 * vz0 / (2.0 * g), 1e-9));
    }
}

#[test]
fn drop_touches_down_at_sqrt_2h_over_g() {
    for (plant, h, step) in [
        (vacuum(DUMMY, EARTH), 100.0, 0.1),
        (PointMass2::new(FALCON9, MOON), 2500.0, 0.37),
        (vacuum(DUMMY, MARS), 1.0, 0.05),
    ] {
        let g = plant.planet.g;
        let s0 = State2 {
            x: -3.0,
            z: h,
            vx: 0.0,
            vz: 0.0,
            m: 10e3,
        };
        let mut observed = 0;
        let end = plant.propagate(0.0, s0, 1e3, step, ALL, |_, _| [0.0; 2], |_, _, _| observed += 1);
        let t_hit = (2.0 * h / g).sqrt();
        let dt = (end.t - t_hit).abs();
        println!(
            "touchdown on {} from {h} m: |t - sqrt(2h/g)| = {dt:.2e} s, z = {:.2e} m",
            plant.planet.name, end.state.z
        );
        assert_eq!(end.event, Some(Event::Touchdown));
        assert!(dt <= 1e-9);
        assert!(end.state.z <= 0.0 && end.state.z.abs() <= 1e-9 * h);
        assert!(close(end.state.vz, -g * t_hit, 1e-8 * g * t_hit));
        // One observation per whole step, plus the event.
        assert_eq!(observed, (t_hit / step).floor() as usize + 1);
    }
}

#[test]
fn a_start_on_the_ground_is_not_a_touchdown() {
    let plant = vacuum(DUMMY, EARTH);
    let s0 = State2 {
        x: 0.0,
        z: 0.0,
        vx: 0.0,
        vz: 20.0,
        m: 10e3,
    };
    let end = plant.propagate(
        0.0,
        s0,
        10.0,
        0.1,
        Events {
            touchdown: true,
            ..NONE
        },
        |_, _| [0.0; 2],
        |_, _, _| {},
    );
    // Up and back down: touchdown when it returns, at 2 vz0 / g.
    assert_eq!(end.event, Some(Event::Touchdown));
    assert!(close(end.t, 40.0 / 9.81, 1e-9));
}

#[test]
fn steps_are_equal_and_observed_after_each() {
    let plant = PointMass2::new(DUMMY, EARTH);
    let s0 = State2 {
        x: 0.0,
        z: 3000.0,
        vx: 50.0,
        vz: -100.0,
        m: 15e3,
    };
    let mut times = Vec::new();
    let mut cmd_times = Vec::new();
    plant.propagate(
        2.0,
        s0,
        1.0,
        0.3,
        NONE,
        |t, _| {
            cmd_times.push(t);
            [1e5, 2e5]
        },
        |t, _, u| {
            assert_eq!(u, [1e5, 2e5]);
            times.push(t);
        },
    );
    // ceil(1 / 0.3) = 4 steps of 0.25 s.
    assert_eq!(times.len(), 4);
    for (k, t) in times.iter().enumerate() {
        assert!(close(*t, 2.0 + 0.25 * (k + 1) as f64, 1e-12));
    }
    // The command is evaluated at the RK4 stages: start, middle, end of each step.
    for t in &cmd_times {
        let phase = (t - 2.0) / 0.125;
        assert!(close(phase, phase.round(), 1e-9), "stage time {t}");
    }
}

// ---------------------------------------------------------------- thrust

/// z(t) and vz(t) of a vertical constant-thrust burn in vacuum from rest on
/// the pad: m = m0 − k t, vz = −g t + c ln(m0/m), z = −g t²/2 + c (t + (m/k) ln(m/m0)).
fn rocket_equation(thrust: f64, isp: f64, m0: f64, g: f64, t: f64) -> (f64, f64, f64) {
    let c = isp * G0;
    let k = thrust / c;
    let m = m0 - k * t;
    let vz = -g * t + c * (m0 / m).ln();
    let z = -0.5 * g * t * t + c * (t + (m / k) * (m / m0).ln());
    (z, vz, m)
}

#[test]
fn constant_thrust_vertical_flight_follows_the_rocket_equation() {
    let plant = PointMass2::new(DUMMY, MOON);
    let thrust = 300e3;
    let s0 = State2 {
        x: 0.0,
        z: 0.0,
        vx: 0.0,
        vz: 0.0,
        m: DUMMY.wet_mass,
    };
    let mut worst: f64 = 0.0;
    let end = plant.propagate(
        0.0,
        s0,
        30.0,
        0.1,
        ALL,
        |_, _| [0.0, thrust],
        |t, s, u| {
            let (z, vz, m) = rocket_equation(thrust, DUMMY.isp, DUMMY.wet_mass, MOON.g, t);
            worst = worst.max((s.z - z).abs() / z).max((s.vz - vz).abs() / vz);
            assert!(close(s.m, m, 1e-9));
            assert_eq!(u, [0.0, thrust]);
            assert_eq!(s.x, 0.0);
        },
    );
    println!("rocket equation: worst relative error in z, vz = {worst:.2e}");
    assert_eq!(end.event, None);
    assert!(worst < 1e-9);
}

#[test]
fn powered_descent_touchdown_is_located_at_the_rocket_equation_root() {
    // Falling at 40 m/s from 300 m with a constant upward thrust below the
    // weight: z(t) = h − v0 t + (rocket-equation terms); its root by bisection.
    let (h, v0, thrust, m0) = (300.0, 40.0, 1.2e3 * MOON.g * 10.0, 15e3);
    let z = |t: f64| h - v0 * t + rocket_equation(thrust, DUMMY.isp, m0, MOON.g, t).0;
    let (mut lo, mut hi) = (0.0, 100.0);
    assert!(z(lo) > 0.0 && z(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if z(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let plant = PointMass2::new(DUMMY, MOON);
    let s0 = State2 {
        x: 0.0,
        z: h,
        vx: 0.0,
        vz: -v0,
        m: m0,
    };
    for step in [0.05, 0.1] {
        let end = plant.propagate(0.0, s0, 100.0, step, ALL, |_, _| [0.0, thrust], |_, _, _| {});
        let dt = (end.t - lo).abs();
        println!(
            "powered touchdown, step {step}: |t - root| = {dt:.2e} s, z = {:.2e} m",
            end.state.z
        );
        assert_eq!(end.event, Some(Event::Touchdown));
        assert!(dt <= 1e-9);
        assert!(end.state.z <= 0.0 && end.state.z.abs() <= 1e-9 * h);
    }
}

#[test]
fn burnout_is_located_at_the_propellant_time_and_cuts_the_thrust() {
    let v = DUMMY;
    let plant = PointMass2::new(v, MOON);
    let thrust = v.t_max();
    let mdot = thrust / (v.isp * G0);
    let t_burn = (v.wet_mass - v.dry_mass) / mdot;
    let s0 = State2 {
        x: 0.0,
        z: 0.0,
        vx: 0.0,
        vz: 0.0,
        m: v.wet_mass,
    };
    let (z_b, vz_b, _) = rocket_equation(thrust, v.isp, v.wet_mass, MOON.g, t_burn);

    let end = plant.propagate(0.0, s0, 100.0, 0.1, ALL, |_, _| [0.0, thrust], |_, _, _| {});
    println!("burnout: |t - (m0 - m_dry)/mdot| = {:.2e} s", (end.t - t_burn).abs());
    assert_eq!(end.event, Some(Event::Burnout));
    assert!((end.t - t_burn).abs() <= 1e-9);
    assert_eq!(end.state.m, v.dry_mass);
    assert!(close(end.state.vz, vz_b, 1e-9 * vz_b));
    assert!(close(end.state.z, z_b, 1e-9 * z_b));

    // Not stopping at burnout: the thrust is cut there, the rest is ballistic.
    let t_end = 60.0;
    let mut after = 0;
    let end = plant.propagate(
        0.0,
        s0,
        t_end,
        0.1,
        NONE,
        |_, _| [0.0, thrust],
        |t, s, u| {
            assert!(s.m >= v.dry_mass);
            if t >= t_burn + 1e-9 {
                after += 1;
                assert_eq!(u, [0.0, 0.0]);
                assert_eq!(s.m, v.dry_mass);
            }
        },
    );
    let dt = t_end - t_burn;
    assert!(after > 100);
    assert_eq!(end.event, None);
    assert_eq!(end.state.m, v.dry_mass);
    assert!(close(end.state.vz, vz_b - MOON.g * dt, 1e-9 * vz_b));
    assert!(close(end.state.z, z_b + vz_b * dt - 0.5 * MOON.g * dt * dt, 1e-9 * z_b));
}

#[test]
fn thrust_is_clipped_to_its_bounds_and_cut_when_dry() {
    let v = Vehicle {
        min_throttle: 0.4,
        ..DUMMY
    };
    let (t_max, t_min) = (v.t_max(), 0.4 * 845e3);
    assert!(close(v.t_min(), t_min, 1e-6));
    let p2 = PointMass2::new(v, EARTH);
    let p3 = PointMass3::new(v, EARTH);
    let s2 = State2 {
        x: 0.0,
        z: 100.0,
        vx: 0.0,
        vz: 0.0,
        m: 15e3,
    };
    let s3 = State3 {
        r: [0.0, 0.0, 100.0],
        v: [0.0; 3],
        m: 15e3,
    };
    let dir = [0.6, 0.8];
    for (scale, expected) in [
        (2.0, t_max),
        (1.0, t_max),
        (0.7, 0.7 * t_max),
        (0.1, t_min),
        (1e-12, 0.0),
    ] {
        let cmd = [dir[0] * scale * t_max, dir[1] * scale * t_max];
        let u = p2.applied_thrust(&s2, cmd);
        assert!(
            close(u[0], dir[0] * expected, 1e-6) && close(u[1], dir[1] * expected, 1e-6),
            "{scale}: {u:?}"
        );
        let u3 = p3.applied_thrust(&s3, [cmd[0], 0.0, cmd[1]]);
        assert!(
            close(u3[0], dir[0] * expected, 1e-6) && close(u3[2], dir[1] * expected, 1e-6),
            "{scale}: {u3:?}"
        );
        assert_eq!(u3[1], 0.0);
    }
    let dry2 = State2 { m: v.dry_mass, ..s2 };
    assert_eq!(p2.applied_thrust(&dry2, [0.0, t_max]), [0.0, 0.0]);
    let dry3 = State3 { m: v.dry_mass, ..s3 };
    assert_eq!(p3.applied_thrust(&dry3, [0.0, 0.0, t_max]), [0.0; 3]);
    assert_eq!(p2.applied_thrust(&s2, [f64::NAN, 1.0]), [0.0, 0.0]);

    let rb = RigidBody2::new(v, EARTH);
    let rs = RigidState2 {
        x: 0.0,
        z: 100.0,
        vx: 0.0,
        vz: 0.0,
        theta: PI / 2.0,
        omega: 0.0,
        m: 15e3,
    };
    let side = v.side_thrust_max;
    let u = rb.applied(
        &rs,
        RigidCmd {
            thrust: 3.0 * t_max,
            left: -5.0,
            right: 10.0 * side,
        },
    );
    assert_eq!(
        u,
        RigidCmd {
            thrust: t_max,
            left: 0.0,
            right: side
        }
    );
    let u = rb.applied(
        &rs,
        RigidCmd {
            thrust: 0.05 * t_max,
            left: 0.5 * side,
            right: 0.0,
        },
    );
    assert_eq!(
        u,
        RigidCmd {
            thrust: t_min,
            left: 0.5 * side,
            right: 0.0
        }
    );
    let u = rb.applied(
        &RigidState2 { m: v.dry_mass, ..rs },
        RigidCmd {
            thrust: t_max,
            left: side,
            right: 0.0,
        },
    );
    assert_eq!(
        u,
        RigidCmd {
            thrust: 0.0,
            left: side,
            right: 0.0
        }
    );
    assert_eq!(
        rb.applied(
            &rs,
            RigidCmd {
                thrust: -1e6,
                left: 0.0,
                right: 0.0
            }
        )
        .thrust,
        0.0
    );
}

/// Error of a smooth thrusting flight (turning thrust, aero off so that the
/// tables' kinks do not spoil the order) with step `h`, against a reference
/// with a step 64 times shorter.
fn turning_flight_error(h: f64) -> f64 {
    let plant = vacuum(DUMMY, EARTH);
    let s0 = State2 {
        x: 0.0,
        z: 1000.0,
        vx: 10.0,
        vz: 50.0,
        m: 18e3,
    };
    let cmd = |t: f64, _: &State2| {
        let a = PI / 2.0 - 0.6 * (0.2 * t).sin();
        [250e3 * a.cos(), 250e3 * a.sin()]
    };
    let run = |h: f64| plant.propagate(0.0, s0, 40.0, h, NONE, cmd, |_, _, _| {}).state;
    let (a, b) = (run(h), run(h / 64.0));
    ((a.x - b.x).powi(2) + (a.z - b.z).powi(2)).sqrt()
}

#[test]
fn rk4_error_falls_sixteenfold_when_the_step_halves() {
    let errors = [2.0, 1.0, 0.5].map(turning_flight_error);
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        println!("RK4: error {:.3e} m -> {:.3e} m, ratio {ratio:.2}", pair[0], pair[1]);
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
}

// ---------------------------------------------------------------- aero

#[test]
fn aero_tables_match_the_thesis_at_every_grid_point() {
    for (i, &mach) in MACH.iter().enumerate() {
        for k in 0..7 {
            let a = aoa_column(k);
            assert!(close(aero::cd(mach, a), CD[i][k], 1e-12), "CD({mach}, {k})");
            assert!(close(aero::cl(mach, a), CL[i][k], 1e-12), "CL({mach}, {k})");
        }
    }
}

#[test]
fn aero_tables_are_bilinear_between_grid_points() {
    for i in 0..8 {
        for k in 0..6 {
            let (m, a) = (0.5 * (MACH[i] + MACH[i + 1]), 0.5 * (aoa_column(k) + aoa_column(k + 1)));
            for (table, f) in [(&CD, aero::cd as fn(f64, f64) -> f64), (&CL, aero::cl)] {
                let corners = (table[i][k] + table[i][k + 1] + table[i + 1][k] + table[i + 1][k + 1]) / 4.0;
                assert!(close(f(m, a), corners, 1e-12));
                // Along the edges: linear in one variable.
                assert!(close(f(m, aoa_column(k)), 0.5 * (table[i][k] + table[i + 1][k]), 1e-12));
                assert!(close(f(MACH[i], a), 0.5 * (table[i][k] + table[i][k + 1]), 1e-12));
                // A quarter of the way in Mach, three quarters in AoA.
                let (mq, aq) = (
                    0.75 * MACH[i] + 0.25 * MACH[i + 1],
                    0.25 * aoa_column(k) + 0.75 * aoa_column(k + 1),
                );
                let lo = 0.25 * table[i][k] + 0.75 * table[i][k + 1];
                let hi = 0.25 * table[i + 1][k] + 0.75 * table[i + 1][k + 1];
                assert!(close(f(mq, aq), 0.75 * lo + 0.25 * hi, 1e-12));
            }
        }
    }
}

#[test]
fn aero_coefficients_are_held_beyond_mach_4_and_clamped_in_aoa() {
    for a in [0.0, 0.3, 1.0, 2.0, 2.9, PI] {
        for m in [4.0, 4.5, 10.0, 999.0, 1000.0, 1e6] {
            assert!(close(aero::cd(m, a), aero::cd(4.0, a), 1e-12));
            assert!(close(aero::cl(m, a), aero::cl(4.0, a), 1e-12));
        }
    }
    for m in [0.3, 0.9, 3.0] {
        assert_eq!(aero::cd(m, -0.7), aero::cd(m, 0.0));
        assert_eq!(aero::cl(m, 5.0), aero::cl(m, PI));
        assert_eq!(aero::cd(m, 5.0), aero::cd(m, PI));
    }
    assert_eq!(aero::cd(-2.0, 1.0), 0.0);
}

/// The aerodynamic force of a 2-D derivative: m (a − T/m + g ẑ).
fn aero_force_of(plant: &PointMass2, s: &State2, thrust: [f64; 2]) -> [f64; 2] {
    let d = plant.derivative(s, thrust);
    [s.m * d[2] - thrust[0], s.m * (d[3] + plant.planet.g) - thrust[1]]
}

#[test]
fn engine_off_vertical_fall_feels_pure_drag_from_the_table() {
    // Falling straight down at Mach 0.8 with the body upright: AoA = π,
    // CL = 0, CD = 0.5, S = the end disc π R².
    for (planet, z) in [(EARTH, 2000.0), (MARS, 500.0)] {
        let plant = PointMass2::new(DUMMY, planet);
        let v = 0.8 * planet.speed_of_sound;
        let s = State2 {
            x: 0.0,
            z,
            vx: 0.0,
            vz: -v,
            m: 9e3,
        };
        let rho = planet.rho0 * (-z / planet.scale_height).exp();
        let drag = 0.5 * rho * v * v * PI * 1.0 * 0.5;
        let f = aero_force_of(&plant, &s, [0.0; 2]);
        assert!(close(f[0], 0.0, 1e-9));
        assert!(close(f[1], drag, 1e-9 * drag), "{f:?} vs {drag}");
    }
}

#[test]
fn drag_opposes_the_velocity_and_lift_is_perpendicular_with_positive_z() {
    let plant = PointMass2::new(DUMMY, EARTH);
    let r = 1.0;
    let length = 25.0;
    let cases = [
        // (vx, vz, Tx, Tz)
        (200.0, -300.0, 1e5, 3e5),
        (-150.0, -250.0, 0.0, 4e5),
        (300.0, 400.0, 2e5, 2e5),
        (-500.0, 100.0, -1e5, 1e5),
        (80.0, -60.0, 0.0, 0.0),
        (-1200.0, -900.0, 3e5, 5e5),
    ];
    for (vx, vz, tx, tz) in cases {
        let s = State2 {
            x: 0.0,
            z: 3000.0,
            vx,
            vz,
            m: 12e3,
        };
        let f = aero_force_of(&plant, &s, [tx, tz]);
        let speed = (vx * vx + vz * vz).sqrt();
        let vhat = [vx / speed, vz / speed];
        let body = if tx == 0.0 && tz == 0.0 { [0.0, 1.0] } else { [tx, tz] };
        let nb = (body[0] * body[0] + body[1] * body[1]).sqrt();
        let aoa = ((body[0] * vhat[0] + body[1] * vhat[1]) / nb).clamp(-1.0, 1.0).acos();
        let area = PI * r * r * aoa.cos().abs() + 2.0 * r * length * aoa.sin().abs();
        let q = 0.5 * 1.217 * (-3000.0f64 / 8500.0).exp() * speed * speed;
        let mach = speed / 340.0;
        let along = f[0] * vhat[0] + f[1] * vhat[1];
        // The unit normal to the velocity with a positive z component.
        let n = if vx >= 0.0 {
            [-vhat[1], vhat[0]]
        } else {
            [vhat[1], -vhat[0]]
        };
        let across = f[0] * n[0] + f[1] * n[1];
        let drag = q * area * aero::cd(mach, aoa);
        let lift = q * area * aero::cl(mach, aoa);
        assert!(drag > 0.0);
        assert!(close(along, -drag, 1e-9 * drag), "drag {along} vs {drag}");
        assert!(close(across, lift, 1e-9 * drag), "lift {across} vs {lift}");
    }
}

#[test]
fn no_atmosphere_or_aero_off_means_no_aerodynamic_force() {
    let s = State2 {
        x: 0.0,
        z: 10.0,
        vx: 900.0,
        vz: -1500.0,
        m: 10e3,
    };
    for plant in [PointMass2::new(DUMMY, MOON), vacuum(DUMMY, EARTH)] {
        let g = plant.planet.g;
        let d = plant.derivative(&s, [2e5, 5e5]);
        assert_eq!(
            d,
            [
                900.0,
                -1500.0,
                2e5 / 10e3,
                5e5 / 10e3 - g,
                -(2e5f64.hypot(5e5)) / (311.0 * G0)
            ]
        );
    }
    let p3 = PointMass3::new(DUMMY, MOON);
    let s3 = State3 {
        r: [0.0, 0.0, 10.0],
        v: [900.0, 300.0, -1500.0],
        m: 10e3,
    };
    let d = p3.derivative(&s3, [0.0; 3]);
    assert_eq!(&d[3..6], &[0.0, 0.0, -1.62]);
    let rb = RigidBody2::new(DUMMY, MOON);
    let rs = RigidState2 {
        x: 0.0,
        z: 10.0,
        vx: 900.0,
        vz: -1500.0,
        theta: 1.0,
        omega: 0.0,
        m: 10e3,
    };
    let d = rb.derivative(&rs, RigidCmd::default());
    assert_eq!(&d[2..4], &[0.0, -1.62]);
    // Earth, at rest: no flow, no force.
    let rest = State2 { vx: 0.0, vz: 0.0, ..s };
    let d = PointMass2::new(DUMMY, EARTH).derivative(&rest, [0.0; 2]);
    assert_eq!(&d[2..4], &[0.0, -9.81]);
}

// ---------------------------------------------------------------- 3-D

#[test]
fn point_mass3_ballistic_arc_and_touchdown() {
    let plant = PointMass3::new(DUMMY, MOON);
    let s0 = State3 {
        r: [5.0, -7.0, 400.0],
        v: [3.0, -2.0, 12.0],
        m: 11e3,
    };
    let end = plant.propagate(0.0, s0, 1e3, 0.2, ALL, |_, _| [0.0; 3], |_, _, _| {});
    assert_eq!(end.event, Some(Event::Apogee));
    assert!(close(end.t, 12.0 / 1.62, 1e-9));
    let g = 1.62;
    // Touchdown: 400 + 12 t − g t²/2 = 0.
    let t_hit = (12.0 + (144.0 + 2.0 * g * 400.0f64).sqrt()) / g;
    let end = plant.propagate(
        0.0,
        s0,
        1e3,
        0.2,
        Events {
            touchdown: true,
            ..NONE
        },
        |_, _| [0.0; 3],
        |_, _, _| {},
    );
    assert_eq!(end.event, Some(Event::Touchdown));
    assert!((end.t - t_hit).abs() <= 1e-9);
    assert!(close(end.state.r[0], 5.0 + 3.0 * t_hit, 1e-9));
    assert!(close(end.state.r[1], -7.0 - 2.0 * t_hit, 1e-9));
    assert!(close(end.state.v[2], 12.0 - g * t_hit, 1e-9));
}

#[test]
fn point_mass3_in_a_vertical_plane_matches_the_2d_model_with_aero() {
    // A thrusting descent through the atmosphere (drag and lift on), flown
    // in 2-D and in 3-D in the vertical plane at azimuth phi.
    let p2 = PointMass2::new(DUMMY, EARTH);
    let p3 = PointMass3::new(DUMMY, EARTH);
    let s2 = State2 {
        x: -800.0,
        z: 4000.0,
        vx: 150.0,
        vz: -250.0,
        m: 16e3,
    };
    let cmd2 = |t: f64, _: &State2| [-3e4 - 1e3 * t, 2e5 + 2e3 * t];
    let end2 = p2.propagate(0.0, s2, 40.0, 0.1, ALL, cmd2, |_, _, _| {});
    for phi in [0.0, 0.7, 2.5, -1.9] {
        let (c, s) = (f64::cos(phi), f64::sin(phi));
        let s3 = State3 {
            r: [s2.x * c, s2.x * s, s2.z],
            v: [s2.vx * c, s2.vx * s, s2.vz],
            m: s2.m,
        };
        let cmd3 = |t: f64, _: &State3| {
            let [h, v] = cmd2(t, &s2);
            [h * c, h * s, v]
        };
        let end3 = p3.propagate(0.0, s3, 40.0, 0.1, ALL, cmd3, |_, _, _| {});
        assert_eq!(end3.event, end2.event);
        assert!(close(end3.t, end2.t, 1e-9));
        let st = end3.state;
        let horizontal = st.r[0] * c + st.r[1] * s;
        assert!(
            close(horizontal, end2.state.x, 1e-6),
            "{phi}: {horizontal} vs {}",
            end2.state.x
        );
        assert!(close(st.r[0] * s - st.r[1] * c, 0.0, 1e-6));
        assert!(close(st.r[2], end2.state.z, 1e-6));
        assert!(close(st.v[0] * c + st.v[1] * s, end2.state.vx, 1e-8));
        assert!(close(st.v[2], end2.state.vz, 1e-8));
        assert!(close(st.m, end2.state.m, 1e-8));
    }
}

// ---------------------------------------------------------------- rigid body

fn rigid_vacuum(vehicle: Vehicle, planet: Planet) -> RigidBody2 {
    RigidBody2 {
        vehicle,
        planet,
        aero: false,
        side_force: true,
    }
}

#[test]
fn rigid_body_without_side_thrust_keeps_its_spin() {
    let plant = RigidBody2::new(DUMMY, MOON);
    let s0 = RigidState2 {
        x: 0.0,
        z: 500.0,
        vx: 4.0,
        vz: 10.0,
        theta: PI / 2.0,
        omega: 0.05,
        m: 15e3,
    };
    let end = plant.propagate(
        0.0,
        s0,
        10.0,
        0.1,
        NONE,
        |_, _| RigidCmd::default(),
        |_, s, _| assert_eq!(s.omega, 0.05),
    );
    assert!(close(end.state.theta, PI / 2.0 + 0.5, 1e-12));
    assert!(close(end.state.z, 500.0 + 100.0 - 0.5 * 1.62 * 100.0, 1e-9));
    // Equal and opposite side thrusters: no torque, no net force.
    let both = RigidCmd {
        thrust: 0.0,
        left: 3000.0,
        right: 3000.0,
    };
    let end2 = plant.propagate(
        0.0,
        s0,
        10.0,
        0.1,
        NONE,
        |_, _| both,
        |_, s, _| assert_eq!(s.omega, 0.05),
    );
    assert!(close(end2.state.x, end.state.x, 1e-9) && close(end2.state.z, end.state.z, 1e-9));
}

#[test]
fn rigid_body_side_thrust_spins_it_at_6_dt_over_m_l() {
    let v = DUMMY;
    let (tl, tr, m) = (500.0, 2000.0, 15e3);
    let alpha = 6.0 * (tr - tl) / (m * v.length);
    let s0 = RigidState2 {
        x: 0.0,
        z: 500.0,
        vx: 0.0,
        vz: 0.0,
        theta: PI / 2.0,
        omega: 0.0,
        m,
    };
    let cmd = RigidCmd {
        thrust: 0.0,
        left: tl,
        right: tr,
    };
    // The thesis's eq. 3.15: side thrusters turn the body but do not push it.
    let thesis = RigidBody2 {
        side_force: false,
        ..rigid_vacuum(v, MOON)
    };
    let t = 8.0;
    let end = thesis.propagate(0.0, s0, t, 0.1, NONE, |_, _| cmd, |_, _, _| {});
    assert!(close(end.state.omega, alpha * t, 1e-12));
    assert!(close(end.state.theta, PI / 2.0 + 0.5 * alpha * t * t, 1e-12));
    assert_eq!(end.state.x, 0.0);
    assert!(close(end.state.z, 500.0 - 0.5 * 1.62 * t * t, 1e-9));
    assert_eq!(end.state.m, m);
    // With the lateral force: same rotation; the centre of mass is pushed
    // along p = (−sin θ, cos θ) by 1500 N (at t = 0 the push is toward −x).
    let full = rigid_vacuum(v, MOON);
    let d = full.derivative(&s0, cmd);
    assert!(close(d[2], -(tr - tl) / m, 1e-15) && close(d[3], -1.62, 1e-12));
    assert!(close(d[5], alpha, 1e-15));
    let end = full.propagate(0.0, s0, t, 0.1, NONE, |_, _| cmd, |_, _, _| {});
    assert!(close(end.state.omega, alpha * t, 1e-12));
    assert!(end.state.x < 0.0);
    // While θ stays within π/2 .. π the push is toward −x and downward.
    assert!(end.state.theta < PI && end.state.z < 500.0 - 0.5 * 1.62 * t * t);
}

#[test]
fn rigid_body_main_thrust_acts_along_its_axis() {
    // Fixed attitude θ, constant thrust in vacuum: the velocity follows the
    // rocket equation along (cos θ, sin θ), and gravity along −z.
    let v = DUMMY;
    let plant = rigid_vacuum(v, MOON);
    let (theta, thrust, t) = (1.2, 500e3, 15.0);
    let s0 = RigidState2 {
        x: 0.0,
        z: 0.0,
        vx: 0.0,
        vz: 0.0,
        theta,
        omega: 0.0,
        m: v.wet_mass,
    };
    let end = plant.propagate(
        0.0,
        s0,
        t,
        0.1,
        NONE,
        |_, _| RigidCmd {
            thrust,
            left: 0.0,
            right: 0.0,
        },
        |_, _, _| {},
    );
    let c = v.isp * G0;
    let m = v.wet_mass - thrust / c * t;
    let dv = c * (v.wet_mass / m).ln();
    assert!(close(end.state.m, m, 1e-9));
    assert!(close(end.state.vx, dv * theta.cos(), 1e-9 * dv));
    assert!(close(end.state.vz, dv * theta.sin() - 1.62 * t, 1e-9 * dv));
    assert_eq!(end.state.theta, theta);
}

#[test]
fn rigid_body_touchdown_and_upright_fall_drag() {
    let plant = RigidBody2::new(DUMMY, EARTH);
    let vacuum = RigidBody2 { aero: false, ..plant };
    let s0 = RigidState2 {
        x: 0.0,
        z: 120.0,
        vx: 0.0,
        vz: 0.0,
        theta: PI / 2.0,
        omega: 0.0,
        m: 9e3,
    };
    let end = vacuum.propagate(0.0, s0, 100.0, 0.3, ALL, |_, _| RigidCmd::default(), |_, _, _| {});
    assert_eq!(end.event, Some(Event::Touchdown));
    assert!((end.t - (240.0f64 / 9.81).sqrt()).abs() <= 1e-9);
    // Upright, falling straight down at Mach 1: drag from CD(1, π) = 1.0 on the end disc.
    let s = RigidState2 {
        vz: -340.0,
        z: 1000.0,
        ..s0
    };
    let d = plant.derivative(&s, RigidCmd::default());
    let drag = 0.5 * 1.217 * (-1000.0f64 / 8500.0).exp() * 340.0 * 340.0 * PI * 1.0;
    assert!(close(d[2], 0.0, 1e-12));
    assert!(close(d[3], drag / 9e3 - 9.81, 1e-9));
    // With aero, the drop takes longer than in vacuum.
    let slow = plant.propagate(0.0, s0, 100.0, 0.3, ALL, |_, _| RigidCmd::default(), |_, _, _| {});
    assert_eq!(slow.event, Some(Event::Touchdown));
    assert!(slow.t > end.t);
}
