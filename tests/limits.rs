//! landing_limits_n150 solved by clarabel: the thrust-direction rate cone
//! (table 3.1 id 7), the angle-of-attack cone about a parametric axis
//! (id 9) and the maximum-speed cone hold at every stage, shape the plan,
//! and cost propellant when tightened.

use codegen::oracle::{self, OracleSettings, Status};
use integration_tests::{Solved, assert_lands, assert_lossless, norm, solve};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Slacks t − ‖w‖ (with t) of the three extra cones, stage by stage.
struct Cones {
    rate: Vec<(f64, f64)>,
    aoa: Vec<(f64, f64)>,
    speed: Vec<(f64, f64)>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The axis of the angle-of-attack cone at stage k (one row or one per stage).
fn axis(s: &Solved, k: usize) -> Vec<f64> {
    let a = s.param("axis");
    if a.len() == 2 { a } else { a[2 * k..2 * k + 2].to_vec() }
}

fn cones(s: &Solved) -> Cones {
    let (u, v, sigma) = (s.var("u"), s.var("v"), s.var("sigma"));
    let c = (s.param("rate_max")[0] * s.param("dt")[0] / 2.0).sin();
    let cos_aoa = s.param("aoa_max")[0].cos();
    let v_max = s.param("v_max")[0];
    let rate = (0..u.len() - 1)
        .map(|k| {
            let t = c * (sigma[k][0] + sigma[k + 1][0]);
            let w: Vec<f64> = u[k + 1].iter().zip(&u[k]).map(|(a, b)| a - b).collect();
            (t - norm(&w), t)
        })
        .collect();
    let aoa = u
        .iter()
        .enumerate()
        .map(|(k, uk)| {
            let t = dot(&axis(s, k), uk) / cos_aoa;
            (t - norm(uk), t)
        })
        .collect();
    let speed = v.iter().map(|vk| (v_max - norm(vk), v_max)).collect();
    Cones { rate, aoa, speed }
}

/// Every cone holds at every stage (to 1e-6 of its size).
fn assert_respected(name: &str, slacks: &[(f64, f64)]) {
    for (k, &(slack, t)) in slacks.iter().enumerate() {
        assert!(
            slack >= -1e-6 * t.abs().max(1.0),
            "{name} violated at stage {k}: {slack}"
        );
    }
}

/// Stages where the cone is tight: t − ‖w‖ <= 1e-6 max(1, |t|).
fn active(slacks: &[(f64, f64)]) -> Vec<usize> {
    (0..slacks.len())
        .filter(|&k| slacks[k].0 <= 1e-6 * slacks[k].1.abs().max(1.0))
        .collect()
}

/// Lands at rf with vf, never below ground or dry mass, σ = |u|, and all
/// three extra cones respected.
fn assert_lands_within_limits(s: &Solved) {
    assert_lands(s);
    assert_lossless(s);
    let (u, v) = (s.var("u"), s.var("v"));
    let peak = s.var("sigma").iter().map(|x| x[0]).fold(0.0, f64::max);
    let c = cones(s);
    assert_respected("thrust_rate", &c.rate);
    assert_respected("angle_of_attack", &c.aoa);
    assert_respected("max_speed", &c.speed);
    // The cones say what they mean in angles and speeds.
    let (rate, dt, aoa) = (s.param("rate_max")[0], s.param("dt")[0], s.param("aoa_max")[0]);
    for k in 0..u.len() {
        let uk = &u[k];
        if norm(uk) > 1e-6 * peak {
            let to_axis = (dot(&axis(s, k), uk) / norm(uk)).clamp(-1.0, 1.0).acos();
            assert!(to_axis <= aoa + 1e-6, "stage {k}: thrust {to_axis} rad off the axis");
            if k + 1 < u.len() && norm(&u[k + 1]) > 1e-6 * peak {
                let turn = (dot(uk, &u[k + 1]) / (norm(uk) * norm(&u[k + 1])))
                    .clamp(-1.0, 1.0)
                    .acos();
                assert!(turn <= rate * dt + 1e-6, "stage {k}: thrust turns {turn} rad");
            }
        }
    }
    let v_max = s.param("v_max")[0];
    assert!(v.iter().all(|vk| norm(vk) <= v_max * (1.0 + 1e-9)));
}

#[test]
fn case_b_lands_with_every_extra_cone_respected_and_active() {
    let s = solve("landing_limits_n150", &[], &[]);
    assert_lands_within_limits(&s);
    let c = cones(&s);
    for (name, slacks) in [
        ("thrust_rate", &c.rate),
        ("angle_of_attack", &c.aoa),
        ("max_speed", &c.speed),
    ] {
        assert!(!active(slacks).is_empty(), "{name} is never active");
    }
    // The rate cone forbids shutting the engine down: it burns throughout.
    let sigma = s.var("sigma");
    let peak = sigma.iter().map(|x| x[0]).fold(0.0, f64::max);
    assert!(sigma.iter().all(|x| x[0] > 1e-3 * peak), "the engine stops");
}

#[test]
fn the_extra_cones_cost_propellant_over_landing_n150() {
    // Same vehicle, start and tangent point, without the three cones.
    let plain = solve("landing_n150", &[], &["m_ref=300000"]);
    let limited = solve("landing_limits_n150", &[], &["m_ref=300000"]);
    assert_eq!(plain.res.status, Status::Solved);
    assert_lands_within_limits(&limited);
    assert!(limited.res.objective > plain.res.objective * (1.0 + 1e-6));
}

/// Tightening `param` from the default to `tighter` is feasible, respects
/// the new bound, and costs propellant; the default plan breaks the new bound.
fn assert_tightening_costs_fuel(param: &str, tighter: f64) {
    let base = solve("landing_limits_n150", &[], &[]);
    let tight = solve("landing_limits_n150", &[], &[&format!("{param}={tighter}")]);
    assert!(tighter < base.param(param)[0]);
    assert_lands_within_limits(&tight);
    let m_final = |s: &Solved| s.var("eta").last().unwrap()[0].exp();
    assert!(
        tight.res.objective > base.res.objective * (1.0 + 1e-6) && m_final(&tight) < m_final(&base),
        "{param} = {tighter}: delta-v {} vs {}",
        tight.res.objective,
        base.res.objective
    );
    // The default plan is infeasible under the tighter bound: it had to change.
    let values = tight.values.clone();
    let recheck = Solved {
        t: tight.t.clone(),
        values,
        prob: tight.prob.clone(),
        res: base.res.clone(),
    };
    let c = cones(&recheck);
    let worst = |v: &[(f64, f64)]| v.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
    let slack = match param {
        "aoa_max" => worst(&c.aoa),
        "v_max" => worst(&c.speed),
        "rate_max" => worst(&c.rate),
        _ => unreachable!(),
    };
    assert!(slack < -1e-3, "the default plan already met {param} = {tighter}");
}

#[test]
fn a_smaller_angle_of_attack_costs_propellant() {
    assert_tightening_costs_fuel("aoa_max", 35.0 * DEG);
}

#[test]
fn a_lower_speed_limit_costs_propellant() {
    assert_tightening_costs_fuel("v_max", 330.0);
}

#[test]
fn a_slower_turn_rate_costs_propellant() {
    assert_tightening_costs_fuel("rate_max", 0.07);
}

#[test]
fn the_axis_is_refreshed_from_the_previous_plan() {
    // One MPC refresh: axis[k] = retrograde direction of the first plan's
    // velocity (straight up while the vehicle is nearly at rest).
    let first = solve("landing_limits_n150", &[], &[]);
    assert_lands_within_limits(&first);
    let v = first.var("v");
    let axis: Vec<f64> = (0..first.var("u").len())
        .flat_map(|k| {
            let speed = norm(&v[k]);
            if speed > 1.0 {
                vec![-v[k][0] / speed, -v[k][1] / speed]
            } else {
                vec![0.0, 1.0]
            }
        })
        .collect();
    let t = first.t.clone();
    let mut values = first.values.clone();
    let i = t.params.iter().position(|p| p.name == "axis").unwrap();
    values.values[i] = axis.clone();
    // A wider cone about the airflow: braking along -v needs little tilt.
    let j = t.params.iter().position(|p| p.name == "aoa_max").unwrap();
    values.values[j] = vec![60.0 * DEG];
    let prob = t.instantiate(&values).unwrap_or_else(|d| panic!("{d}"));
    let res = oracle::solve(&prob, &OracleSettings::reference());
    let second = Solved { t, values, prob, res };
    assert_lands_within_limits(&second);
    // The cone now follows the per-stage axis, not the vertical.
    assert_eq!(second.param("axis"), axis);
    assert!(
        !active(&cones(&second).aoa).is_empty(),
        "the refreshed cone is never active"
    );
}
