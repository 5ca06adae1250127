//! landing_n150 solved by clarabel for the thesis's vehicles and planets:
//! the physics of the solution is checked, not its numbers.

use codegen::oracle::Status;
use integration_tests::{Solved, assert_lands, assert_lossless, norm, solve, thrust};

#[test]
fn falcon9_case_b_lands_with_lossless_convexification() {
    let s = solve("landing_n150", &["falcon9_earth_case_b"], &[]);
    assert_lands(&s);
    assert_lossless(&s);
    let tmax = s.param("Tmax")[0];
    assert!(thrust(&s).iter().all(|&t| t <= tmax * (1.0 + 1e-6)));
    // The dynamics hold on the solution: velocity changes by (u - g) dt.
    let (v, u) = (s.var("v"), s.var("u"));
    let (dt, g) = (s.param("dt")[0], s.param("g")[0]);
    for k in 0..u.len() {
        assert!((v[k + 1][1] - v[k][1] - (u[k][1] - g) * dt).abs() < 1e-6);
    }
}

#[test]
fn falcon9_with_one_engine_cannot_land() {
    // One engine: 845 kN against a 3.88 MN wet weight (thrust/weight 0.22).
    let s = solve("landing_n150", &["falcon9_earth_case_b"], &["Tmax=845000"]);
    assert_eq!(s.res.status, Status::PrimalInfeasible);
}

#[test]
fn falcon9_case_c_lands_on_mars_and_a_reference_mass_restores_lossless_convexification() {
    let first = solve("landing_n150", &["falcon9_mars_case_c"], &[]);
    assert_lands(&first);
    let wasted = |s: &Solved| {
        let u = s.var("u");
        s.var("sigma")
            .iter()
            .zip(&u)
            .map(|(sig, u)| (sig[0] - norm(u)) / sig[0].max(1e-9))
            .fold(0.0, f64::max)
    };
    // Linearised about the least-mass profile, the 130 s horizon's upper
    // thrust bound is so conservative late in the flight that the optimum
    // burns propellant without thrust (sigma > |u|) to lighten the vehicle.
    assert!(
        wasted(&first) > 1e-3,
        "expected a relaxation gap, got {}",
        wasted(&first)
    );

    // One pass of successive linearisation: the tangent at the first plan's mass.
    let t = first.t.clone();
    let mut values = first.values.clone();
    let m_ref = t.params.iter().position(|p| p.name == "m_ref").unwrap();
    values.values[m_ref] = first.var("eta")[..t.vars[t.var_index("u").unwrap()].stages.len()]
        .iter()
        .map(|e| e[0].exp())
        .collect();
    let prob = t.instantiate(&values).unwrap();
    let res = codegen::oracle::solve(&prob, &codegen::oracle::OracleSettings::reference());
    let second = Solved { t, values, prob, res };
    assert_lands(&second);
    assert_lossless(&second);
    let final_mass = |s: &Solved| s.var("eta").last().unwrap()[0].exp();
    assert!(
        final_mass(&second) > final_mass(&first),
        "refinement should save propellant"
    );
    let tmax = second.param("Tmax")[0];
    assert!(thrust(&second).iter().all(|&t| t <= tmax * (1.0 + 1e-6)));
}

#[test]
fn dummy_rocket_on_mars_keeps_thrust_between_its_bounds() {
    let s = solve("landing_n150", &["dummy_mars_tmin"], &[]);
    assert_lands(&s);
    assert_lossless(&s);
    let (tmin, tmax) = (s.param("Tmin")[0], s.param("Tmax")[0]);
    assert!(tmin > 0.0);
    let t = thrust(&s);
    for (k, &tk) in t.iter().enumerate() {
        assert!(tk >= tmin * (1.0 - 1e-6), "stage {k}: thrust {tk} below Tmin {tmin}");
        assert!(tk <= tmax * (1.0 + 1e-6), "stage {k}: thrust {tk} above Tmax {tmax}");
    }
    // The floor and the ceiling are both reached: the bounds are what shapes the burn.
    assert!(t.iter().any(|&tk| tk <= tmin * (1.0 + 1e-4)));
    assert!(t.iter().any(|&tk| tk >= tmax * (1.0 - 1e-4)));
}

#[test]
fn outputs_agree_with_the_variables_they_are_computed_from() {
    let s = solve("landing_n150", &["falcon9_earth_case_b"], &[]);
    let outs = s.t.outputs(&s.values, &s.res.x);
    let get = |name: &str| {
        outs.iter()
            .find(|o| o.name == name)
            .map(|o| o.values[0].clone())
            .unwrap()
    };
    let eta = s.var("eta");
    let m_final = eta.last().unwrap()[0].exp();
    assert_eq!(get("final_mass"), vec![m_final]);
    assert!((get("propellant")[0] - (s.param("m0")[0] - m_final)).abs() < 1e-6);
}
