//! launch_n150 solved by clarabel: thesis case A (Falcon 9, Earth, the
//! defaults) and case E (Dummy Rocket, Mars). The physics of the solution
//! is checked — target reached, monotone climb, thrust and rate limits —
//! not its numbers.

use codegen::oracle::Status;
use integration_tests::{Solved, norm, solve};

/// Thrust magnitude [N] at each burn stage: m‖u‖ with m = e^η.
fn thrust(s: &Solved) -> Vec<f64> {
    let eta = s.var("eta");
    s.var("u").iter().zip(&eta).map(|(u, e)| e[0].exp() * norm(u)).collect()
}

/// Largest σ − ‖u‖ relative to σ over the burn stages (σ above 1e-3 of its peak).
fn relaxation_gap(s: &Solved) -> f64 {
    let sigma: Vec<f64> = s.var("sigma").iter().map(|x| x[0]).collect();
    let peak = sigma.iter().copied().fold(0.0, f64::max);
    assert!(peak > 0.0, "the engine never burns");
    sigma
        .iter()
        .zip(s.var("u"))
        .filter(|(sig, _)| **sig > 1e-3 * peak)
        .map(|(sig, u)| (sig - norm(&u)) / sig)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Slack t − ‖w‖ of the thrust-rate cone
/// ‖u[k+1] − u[k]‖ ≤ sin(rate_max dt / 2) (σ[k] + σ[k+1]) at each k, with t.
fn rate_cone(s: &Solved) -> Vec<(f64, f64)> {
    let (u, sigma) = (s.var("u"), s.var("sigma"));
    let c = (s.param("rate_max")[0] * s.param("dt")[0] / 2.0).sin();
    (0..u.len() - 1)
        .map(|k| {
            let t = c * (sigma[k][0] + sigma[k + 1][0]);
            let w: Vec<f64> = u[k + 1].iter().zip(&u[k]).map(|(a, b)| a - b).collect();
            (t - norm(&w), t)
        })
        .collect()
}

/// Angle [rad] between two vectors.
fn angle(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    (dot / (norm(a) * norm(b))).clamp(-1.0, 1.0).acos()
}

/// Everything the launch problem promises, checked on the solution.
fn assert_reaches_target(s: &Solved) {
    assert_eq!(s.res.status, Status::Solved);
    let (r, v) = (s.var("r"), s.var("v"));
    let (r0, v0, rf, vf) = (s.param("r0"), s.param("v0"), s.param("rf"), s.param("vf"));
    let n = r.len() - 1;
    for i in 0..2 {
        assert!((r[0][i] - r0[i]).abs() <= 1e-6 && (v[0][i] - v0[i]).abs() <= 1e-6);
        let tol = 1e-6 * rf[i].abs().max(1.0);
        assert!(
            (r[n][i] - rf[i]).abs() <= tol,
            "final position {:?}, target {rf:?}",
            r[n]
        );
        assert!(v[n][i] >= vf[i] - 1e-6, "final velocity {:?} below {vf:?}", v[n]);
    }
    // Table 3.1 ids 10 and 11: z and vz never decrease; id 4: z >= 0.
    for k in 0..n {
        let (dz, dvz) = (r[k + 1][1] - r[k][1], v[k + 1][1] - v[k][1]);
        assert!(dz >= -1e-6 * r[k][1].abs().max(1.0), "z falls at stage {k}: {dz}");
        assert!(dvz >= -1e-6 * v[k][1].abs().max(1.0), "vz falls at stage {k}: {dvz}");
    }
    assert!(r.iter().all(|rk| rk[1] >= -1e-6), "underground");
    // Id 5: thrust never points down.
    assert!(s.var("u").iter().all(|u| u[1] >= -1e-6));
    // Mass stays above the dry mass and the thrust below Tmax, with the
    // true mass e^eta (the bound the spec uses is a conservative tangent).
    let m_dry = s.param("m_dry")[0];
    for (k, e) in s.var("eta").iter().enumerate() {
        assert!(
            e[0].exp() >= m_dry * (1.0 - 1e-9),
            "mass {} below dry at stage {k}",
            e[0].exp()
        );
    }
    let tmax = s.param("Tmax")[0];
    assert!(thrust(s).iter().all(|&t| t <= tmax * (1.0 + 1e-6)));
    // Lossless convexification: sigma = |u|, so the mass flow matches the thrust.
    let gap = relaxation_gap(s);
    assert!(gap <= 1e-5, "sigma exceeds |u| by {gap} (relative): not a flyable plan");
    // Id 7: the rate cone holds, and so the thrust turns by at most rate_max dt per step.
    for (k, (slack, t)) in rate_cone(s).into_iter().enumerate() {
        assert!(slack >= -1e-6 * t.max(1.0), "rate cone violated at stage {k}: {slack}");
    }
    let limit = s.param("rate_max")[0] * s.param("dt")[0];
    let u = s.var("u");
    for k in 0..u.len() - 1 {
        let turn = angle(&u[k], &u[k + 1]);
        assert!(
            turn <= limit + 1e-6,
            "thrust turns {turn} rad at stage {k}, limit {limit}"
        );
    }
}

#[test]
fn falcon9_case_a_reaches_80_km_at_1_km_per_s() {
    let s = solve("launch_n150", &[], &[]);
    assert_reaches_target(&s);
    // Since vz never decreases, u_z >= g at every stage: the delta-v is at
    // least the vertical velocity gained plus gravity over the horizon.
    let (v, u) = (s.var("v"), s.var("u"));
    let n = v.len() - 1;
    let (dt, g) = (s.param("dt")[0], s.param("g")[0]);
    assert!(u.iter().all(|uk| uk[1] >= g - 1e-6), "u_z below g");
    let bound = v[n][1] - v[0][1] + g * dt * u.len() as f64;
    let dv: f64 = s.var("sigma").iter().map(|x| x[0] * dt).sum();
    assert!((dv - s.res.objective).abs() <= 1e-6 * dv);
    assert!(dv >= bound * (1.0 - 1e-9), "delta-v {dv} below the bound {bound}");
    // ... and nearly nothing more is spent: the 1 km of horizontal travel is cheap.
    assert!(dv <= bound * (1.0 + 1e-3), "delta-v {dv}, bound {bound}");
}

#[test]
fn the_least_mass_tangent_wastes_propellant_on_a_launch() {
    // m_ref = 0 puts the thrust-bound tangent on the full-thrust mass
    // profile, which reaches the dry mass at t = 148 s while the real mass
    // stays far above it: the upper bound collapses late in the climb and
    // the optimum burns propellant without thrust (sigma > |u|).
    let tangent_at_least_mass = solve("launch_n150", &[], &["m_ref=0"]);
    assert_eq!(tangent_at_least_mass.res.status, Status::Solved);
    let gap = relaxation_gap(&tangent_at_least_mass);
    assert!(gap > 1e-2, "expected a relaxation gap, got {gap}");
    let default = solve("launch_n150", &[], &[]);
    assert!(
        tangent_at_least_mass.res.objective > default.res.objective * 1.5,
        "{} vs {}",
        tangent_at_least_mass.res.objective,
        default.res.objective
    );
}

#[test]
fn dummy_rocket_case_e_reaches_its_target_on_mars() {
    let s = solve("launch_n150", &["launch_case_e"], &[]);
    assert_reaches_target(&s);
    // The 4 km of horizontal travel in 23 s make the thrust sweep across the
    // vertical: the rate cone shapes this plan, it is tight somewhere.
    let tight = rate_cone(&s)
        .into_iter()
        .filter(|&(slack, t)| slack <= 1e-6 * t.max(1.0))
        .count();
    assert!(tight > 0, "the rate cone is never active");
    let u = s.var("u");
    assert!(u.first().unwrap()[0] < 0.0 && u.last().unwrap()[0] > 0.0);
}

#[test]
fn case_e_at_a_slower_turn_rate_is_not_lossless() {
    // At 0.1 rad/s the relaxation widens the rate cone by raising sigma
    // above |u| (burning propellant without thrust): not a flyable plan.
    let s = solve("launch_n150", &["launch_case_e"], &["rate_max=0.1"]);
    assert_eq!(s.res.status, Status::Solved);
    let gap = relaxation_gap(&s);
    assert!(gap > 1e-2, "expected a relaxation gap, got {gap}");
}

#[test]
fn a_shorter_horizon_costs_more_propellant() {
    // Case E in 20 s instead of 23 s: still reachable, but dearer.
    let long = solve("launch_n150", &["launch_case_e"], &[]);
    let short = solve("launch_n150", &["launch_case_e"], &["dt=0.13333333333333333"]);
    assert_reaches_target(&short);
    assert!(short.res.objective > long.res.objective);
}
