//! landing3d_n100 solved by clarabel: the 3-D landing reaches the pad, and
//! every cone of the spec holds everywhere and is active (tight) at some
//! stage, each computed from the solution's variables.

use codegen::oracle::Status;
use integration_tests::{Solved, norm, solve};

/// One second-order cone ‖w‖ <= t evaluated at the solution: (stage, t, ‖w‖).
type Cone = Vec<(usize, f64, f64)>;

/// Every cone of landing3d_n100, written as in the spec.
fn cones(s: &Solved) -> Vec<(&'static str, Cone)> {
    let (r, v, u, sigma, eta) = (s.var("r"), s.var("v"), s.var("u"), s.var("sigma"), s.var("eta"));
    let p = |name: &str| s.param(name)[0];
    let (dt, tmax, tmin, m0, m_dry) = (p("dt"), p("Tmax"), p("Tmin"), p("m0"), p("m_dry"));
    let alpha = 1.0 / (p("isp") * 9.80665);
    let (gs, theta, v_max) = (p("glide_slope"), p("theta_max"), p("v_max"));
    let (m_ref, rf) = (s.param("m_ref"), s.param("rf"));
    let n = r.len() - 1;
    let burn = 0..u.len();

    let norm_cone = burn.clone().map(|k| (k, sigma[k][0], norm(&u[k]))).collect();
    // thrust_lower: norm([2 sqrt(a) d, 2 (sigma - a + a d) - 1]) <= 2 (sigma - a + a d) + 1,
    // a = Tmin e^-z0, d = eta - z0, z0 = ln max(m_ref[k], m0 - alpha Tmax k dt, m_dry).
    let lower = burn
        .clone()
        .map(|k| {
            let m_ref_k = if m_ref.len() == 1 { m_ref[0] } else { m_ref[k] };
            let z0 = m_ref_k.max(m0 - alpha * tmax * k as f64 * dt).max(m_dry).ln();
            let a = tmin * (-z0).exp();
            let d = eta[k][0] - z0;
            let q = 2.0 * (sigma[k][0] - a + a * d);
            (k, q + 1.0, norm(&[2.0 * a.sqrt() * d, q - 1.0]))
        })
        .collect();
    // Glide slope and speed on the free stages only: r[N] = rf and v[0], v[N]
    // are fixed, where the cones are tight trivially.
    let glide = (1..n)
        .map(|k| {
            let w = [gs.tan() * (r[k][0] - rf[0]), gs.tan() * (r[k][1] - rf[1])];
            (k, r[k][2] - rf[2], norm(&w))
        })
        .collect();
    let pointing = burn.map(|k| (k, u[k][2] / theta.cos(), norm(&u[k]))).collect();
    let speed = (1..n).map(|k| (k, v_max, norm(&v[k]))).collect();
    vec![
        ("thrust_norm", norm_cone),
        ("thrust_lower", lower),
        ("glide_slope", glide),
        ("thrust_pointing", pointing),
        ("max_speed", speed),
    ]
}

fn solved() -> Solved {
    let s = solve("landing3d_n100", &[], &[]);
    assert_eq!(s.res.status, Status::Solved);
    s
}

#[test]
fn lands_on_the_pad() {
    let s = solved();
    let (r, v) = (s.var("r"), s.var("v"));
    let (r0, v0, rf, vf) = (s.param("r0"), s.param("v0"), s.param("rf"), s.param("vf"));
    let n = r.len() - 1;
    assert_eq!(r[0].len(), 3);
    for i in 0..3 {
        assert!((r[0][i] - r0[i]).abs() <= 1e-6 && (v[0][i] - v0[i]).abs() <= 1e-6);
        assert!((r[n][i] - rf[i]).abs() <= 1e-6, "final position {:?}", r[n]);
        assert!((v[n][i] - vf[i]).abs() <= 1e-6, "final velocity {:?}", v[n]);
    }
    assert!(r.iter().all(|rk| rk[2] >= rf[2] - 1e-6), "below the pad");
    let m_dry = s.param("m_dry")[0];
    assert!(s.var("eta").iter().all(|e| e[0].exp() >= m_dry * (1.0 - 1e-9)));
    // The dynamics hold in all three axes: v[k+1] = v[k] + (u[k] - g e_z) dt.
    let (u, dt, g) = (s.var("u"), s.param("dt")[0], s.param("g")[0]);
    for k in 0..u.len() {
        for i in 0..3 {
            let gi = if i == 2 { g } else { 0.0 };
            assert!((v[k + 1][i] - v[k][i] - (u[k][i] - gi) * dt).abs() < 1e-6);
        }
    }
}

#[test]
fn thrust_stays_between_tmin_and_tmax_with_lossless_convexification() {
    let s = solved();
    let (u, sigma, eta) = (s.var("u"), s.var("sigma"), s.var("eta"));
    let (tmin, tmax) = (s.param("Tmin")[0], s.param("Tmax")[0]);
    assert!(tmin > 0.0);
    for k in 0..u.len() {
        let gap = sigma[k][0] - norm(&u[k]);
        assert!(
            gap <= 1e-5 * sigma[k][0],
            "stage {k}: sigma {} but |u| {}",
            sigma[k][0],
            norm(&u[k])
        );
        // Physical thrust with the true mass e^eta.
        let t = eta[k][0].exp() * norm(&u[k]);
        assert!(
            t >= tmin * (1.0 - 1e-6) && t <= tmax * (1.0 + 1e-6),
            "stage {k}: thrust {t}"
        );
    }
}

#[test]
fn every_cone_holds_and_is_active_somewhere() {
    let s = solved();
    for (name, cone) in cones(&s) {
        for &(k, t, w) in &cone {
            assert!(
                t - w >= -1e-6 * t.abs().max(1.0),
                "{name} violated at stage {k}: {t} < {w}"
            );
        }
        let tight: Vec<usize> = cone
            .iter()
            .filter(|&&(_, t, w)| t - w <= 1e-6 * t.abs().max(1.0))
            .map(|&(k, _, _)| k)
            .collect();
        assert!(!tight.is_empty(), "{name} is never active");
    }
}

#[test]
fn the_limits_cost_propellant() {
    // Without glide slope, pointing and speed limits the same landing is cheaper.
    let s = solved();
    let free = solve("landing3d_n100", &[], &["glide_slope=0", "theta_max=1.5", "v_max=1e4"]);
    assert_eq!(free.res.status, Status::Solved);
    assert!(free.res.objective < s.res.objective * (1.0 - 1e-6));
}
