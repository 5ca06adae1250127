//! What the Minimum Principle cases write: `trajectory.csv`, `solves.csv`,
//! `summary.json`, `summary.md` (beside the thesis's configuration and
//! remarks) and the plots.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::json;

use super::{
    Dims, Excursion, Flight, Policy, Setup, costates_axis, excursion, receding_prediction, receding_prediction_min,
    shoot, thesis_guess,
};
use crate::Failure;

/// "Close to the surface" for the thesis's remark on the 2-D flight, m.
const NEAR_SURFACE: f64 = 100.0;

fn io(path: &Path, e: std::io::Error) -> Failure {
    Failure::Failed(format!("cannot write `{}`: {e}", path.display()))
}

fn write_file(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| io(path, e))
}

/// Figures of one flight.
pub struct Figures {
    /// The excursion below ground.
    pub excursion: Excursion,
    /// Propellant burnt, kg.
    pub propellant: f64,
    /// Thrust at the start, N.
    pub thrust0: [f64; 2],
    /// Largest thrust magnitude, N, and when, s.
    pub max_thrust: (f64, f64),
    /// When the thrust first points up (Tz > 0), s.
    pub first_upward: Option<f64>,
    /// When the altitude first falls to [`NEAR_SURFACE`], s.
    pub near_surface: Option<f64>,
    /// Iterations median and maximum, worst residual and worst guess residual.
    pub solves: (f64, f64, f64, f64),
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The figures of `flight`.
pub fn figures(setup: &Setup, flight: &Flight) -> Figures {
    let s = &flight.samples;
    let max_thrust = s
        .iter()
        .map(|x| (x.f[0].hypot(x.f[1]), x.t))
        .fold((0.0, 0.0), |b, c| if c.0 > b.0 { c } else { b });
    let iters: Vec<f64> = flight.solves.iter().map(|x| f64::from(x.iterations)).collect();
    let worst = |get: fn(&super::Solve) -> f64| flight.solves.iter().map(get).fold(0.0, f64::max);
    Figures {
        excursion: excursion(s),
        propellant: setup.m0 - flight.last().s.m,
        thrust0: s.first().map_or([0.0; 2], |x| x.f),
        max_thrust,
        first_upward: s.iter().find(|x| x.f[1] > 0.0).map(|x| x.t),
        near_surface: s.iter().find(|x| x.s.z <= NEAR_SURFACE).map(|x| x.t),
        solves: (
            median(iters.clone()),
            iters.iter().copied().fold(0.0, f64::max),
            worst(|x| x.residual),
            worst(|x| x.guess_residual),
        ),
    }
}

/// First time the closed-loop prediction goes below ground and the time it
/// comes back, on a 1 ms grid up to `t_end`.
fn predicted_crossings(setup: &Setup, t_end: f64) -> (Option<f64>, Option<f64>) {
    let (mut down, mut up) = (None, None);
    let mut prev = setup.r0[1];
    let n = (t_end / 1e-3).ceil() as usize;
    for k in 1..=n {
        let t = k as f64 * 1e-3;
        let z = receding_prediction(setup.r0[1], setup.v0[1], setup.horizon, t).0;
        if prev >= 0.0 && z < 0.0 && down.is_none() {
            down = Some(t);
        } else if prev < 0.0 && z >= 0.0 && down.is_some() && up.is_none() {
            up = Some(t);
        }
        prev = z;
    }
    (down, up)
}

fn opt(t: Option<f64>, digits: usize) -> String {
    t.map_or_else(|| "—".to_string(), |t| format!("{t:.digits$}"))
}

fn title(setup: &Setup) -> &'static str {
    match setup.dims {
        Dims::One => "Minimum Principle in 1-D, analytic costates (thesis §3.3.1.1, §5.1.1, figure 5.1)",
        Dims::Two => "Minimum Principle in 2-D, numeric costates (thesis §3.3.1.2, §5.1.2, figure 5.12)",
    }
}

/// The markdown summary.
pub fn markdown(setup: &Setup, flights: &[Flight]) -> String {
    let two = setup.dims == Dims::Two;
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n", title(setup));
    let _ = writeln!(
        md,
        "Unconstrained minimum-energy landing: J = ∫ T² dt, final state at the pad at rest at the known final time; no z ≥ 0, no thrust bounds; the optimiser holds the mass constant. Plant: point mass, RK4 ({} s steps), no aerodynamics (as the thesis's §5.1), thrust not clipped, mass flow |T| / (Isp g0) with g0 = 9.80665 (the thesis: 9.81); no event stops the flight, so it flies through the ground.\n",
        super::PLANT_STEP
    );
    md.push_str("| configuration (tables 5.3–5.5) | thesis | this run |\n|---|---|---|\n");
    let rows = [
        ("gravity [m/s²]", "9.81", format!("{}", setup.g)),
        ("specific impulse [s]", "311", format!("{}", setup.isp)),
        ("N iterations", "2000", format!("{}", setup.iterations)),
        ("MPC horizon [s]", "30", format!("{}", setup.horizon)),
        (
            "MPC Δt [s]",
            "0.1",
            format!("{} (RK4 step of the shooting)", setup.mpc_dt),
        ),
        ("sim Δt [s]", "0.1", format!("{} (re-planning period)", setup.sim_dt)),
        (
            "x0, z0 [m]",
            if two { "3000, 10000" } else { "—, 10000" },
            format!("{}, {}", setup.r0[0], setup.r0[1]),
        ),
        (
            "vx0, vz0 [m/s]",
            if two { "0, 0" } else { "—, 0" },
            format!("{}, {}", setup.v0[0], setup.v0[1]),
        ),
        ("m0 [kg]", "55000", format!("{}", setup.m0)),
        (
            "landing margins",
            "0.25 m, 0.25 m/s (§5.1.2)",
            format!("{0} m, {0} m/s", setup.margin),
        ),
    ];
    for (what, thesis, ours) in rows {
        let _ = writeln!(md, "| {what} | {thesis} | {ours} |");
    }
    let (m, tf, g) = (setup.m0, setup.horizon, setup.g);
    let [lz, lvz] = costates_axis(setup.r0[1], setup.v0[1], m, g, tf);
    md.push_str("\n## Costates at t = 0\n\n");
    match setup.dims {
        Dims::One => {
            let first = flights.first().and_then(|f| f.solves.first());
            let _ = writeln!(
                md,
                "Eq. 3.49 (derived again in the code: λVz0 carries m², not m): λz0 = {lz:.6e} kg² m/s³, λVz0 = {lvz:.6e} kg² m/s². Thrust T(t) = (λz0 t − λVz0) / (2m): T(0) = {:.1} kN (downward), T(tf) = {:.1} kN. Final-state error of the analytic plan in the optimiser's model (RK4, {} s): {:.2e}.",
                1e-3 * super::thrust_1d([lz, lvz], m, 0.0),
                1e-3 * super::thrust_1d([lz, lvz], m, tf),
                setup.mpc_dt,
                first.map_or(f64::NAN, |s| s.residual),
            );
        }
        Dims::Two => {
            let guess = thesis_guess(setup.r0[1], setup.v0[1], m, g, tf);
            let shot = shoot(setup.r0, setup.v0, m, g, tf, setup.mpc_dt, guess);
            let [lx, lvx] = costates_axis(setup.r0[0], setup.v0[0], m, 0.0, tf);
            let exact = [lx, lz, lvx, lvz];
            let _ = writeln!(
                md,
                "Shooting (Levenberg–Marquardt on the 4 initial costates, central-difference Jacobian, RK4 with the MPC Δt) from the thesis's guess (the 1-D formulas on z, for both axes): final-state error {:.3e} (m, m/s) at the guess, {:.3e} after {} iteration(s).\n",
                shot.guess_residual, shot.residual, shot.iterations
            );
            md.push_str("| costate | thesis's guess | shooting | per-axis closed form | relative difference |\n|---|---|---|---|---|\n");
            for (k, name) in ["λx0 [kg² m/s³]", "λz0 [kg² m/s³]", "λVx0 [kg² m/s²]", "λVz0 [kg² m/s²]"]
                .iter()
                .enumerate()
            {
                let _ = writeln!(
                    md,
                    "| {name} | {:.6e} | {:.6e} | {:.6e} | {:.1e} |",
                    guess[k],
                    shot.lambda[k],
                    exact[k],
                    (shot.lambda[k] - exact[k]).abs() / exact[k].abs()
                );
            }
        }
    }
    md.push_str("\n## Flights\n\n| flight | end t [s] | x [m] | z [m] | vx [m/s] | vz [m/s] | mass [kg] | min z [m] at t [s] | below ground [s] (from – to) | landed (≤ 0.25 m, ≤ 0.25 m/s) at [s] |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for f in flights {
        let l = f.last();
        let fig = figures(setup, f);
        let e = &fig.excursion;
        let _ = writeln!(
            md,
            "| {} | {:.1} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0} | {:.2} at {:.2} | {:.2} ({} – {}) | {} |",
            f.policy.name(),
            l.t,
            l.s.x,
            l.s.z,
            l.s.vx,
            l.s.vz,
            l.s.m,
            e.min_z.0,
            e.min_z.1,
            e.time_below,
            opt(e.first_below, 2),
            opt(e.back_above, 2),
            opt(f.landed, 1)
        );
    }
    md.push('\n');
    for f in flights {
        let _ = writeln!(md, "- `{}`: {}.", f.policy.name(), f.policy.describe());
    }
    for f in flights.iter().filter(|f| f.solves.len() > 1) {
        let fig = figures(setup, f);
        let _ = writeln!(
            md,
            "- `{}` solves: {}, {}worst final-state error of a plan in the optimiser's model {:.2e} (m, m/s).",
            f.policy.name(),
            f.solves.len(),
            if two {
                format!(
                    "shooting iterations median {:.0}, max {:.0}, worst error of the thesis's guess {:.3e}; ",
                    fig.solves.0, fig.solves.1, fig.solves.3
                )
            } else {
                String::new()
            },
            fig.solves.2
        );
    }
    let Some(rec) = flights.iter().find(|f| f.policy == Policy::Receding) else {
        return md;
    };
    let fig = figures(setup, rec);
    let e = &fig.excursion;
    let (pt, pz) = receding_prediction_min(setup.r0[1], setup.v0[1], tf, 200.0);
    let (pd, pu) = predicted_crossings(setup, 200.0);
    let _ = writeln!(
        md,
        "\nClosed loop of the receding MPC in the limit of continuous re-planning, z̈ = −(4/tf) ż − (6/tf²) z (damping ratio 2/√6 ≈ 0.82 < 1): below ground from {} s to {} s, lowest {pz:.2} m at {pt:.2} s (= −z0 e^(−π√2) at π tf/√2); simulated: {} s to {} s, lowest {:.2} m at {:.2} s.",
        opt(pd, 2),
        opt(pu, 2),
        opt(e.first_below, 2),
        opt(e.back_above, 2),
        e.min_z.0,
        e.min_z.1
    );
    if two {
        let _ = writeln!(
            md,
            "In x the same law overshoots the pad: lowest x {:.2} m at {:.2} s (predicted {:.2} m); from rest both axes follow the same normalised curve, so the path is a straight line through the pad.",
            e.min_x.0,
            e.min_x.1,
            setup.r0[0] * pz / setup.r0[1]
        );
    }
    md.push_str("\n## Against the thesis\n\nThe thesis publishes no numbers for these tests, only figures 5.1 and 5.12 and remarks on them (§5.1); beside each remark, the receding flight here:\n\n| thesis (§5.1) | this run (receding) |\n|---|---|\n");
    let weight = setup.m0 * setup.g;
    let _ = writeln!(
        md,
        "| \"the RLV goes underground for a short period of time\" | below ground from {} s to {} s ({:.1} s in all), lowest {:.2} m at {:.2} s |",
        opt(e.first_below, 1),
        opt(e.back_above, 1),
        e.time_below,
        e.min_z.0,
        e.min_z.1
    );
    let _ = writeln!(
        md,
        "| \"the controller [pushes] the rocket downwards, as the thrust plot reflects in the initial seconds\" | T(0) = {} kN; thrust points down until t = {} s |",
        if two {
            format!("({:.1}, {:.1})", 1e-3 * fig.thrust0[0], 1e-3 * fig.thrust0[1])
        } else {
            format!("{:.1}", 1e-3 * fig.thrust0[1])
        },
        opt(fig.first_upward, 1)
    );
    let _ = writeln!(
        md,
        "| \"[vz] seems to be positive when the altitude is below zero\" | climbing for {:.1} s of the {:.1} s below ground |",
        e.climbing_below, e.time_below
    );
    if two {
        let _ = writeln!(
            md,
            "| \"[thrust magnitude and α have] a large peak at the beginning … it is not limited\" | largest |T| {:.1} kN ({:.2} times the initial weight) at t = {:.1} s; α(0) = {:.1}° |",
            1e-3 * fig.max_thrust.0,
            fig.max_thrust.0 / weight,
            fig.max_thrust.1,
            fig.thrust0[1].atan2(fig.thrust0[0]).to_degrees()
        );
        let _ = writeln!(
            md,
            "| \"[it] seems to stay close to the surface for about 100 seconds before it actually lands\" | first within {NEAR_SURFACE} m of the ground at t = {} s, landed (0.25 m, 0.25 m/s) at t = {} s: {} s near the surface |",
            opt(fig.near_surface, 1),
            opt(rec.landed, 1),
            match (fig.near_surface, rec.landed) {
                (Some(a), Some(b)) => format!("{:.1}", b - a),
                _ => "—".into(),
            }
        );
    } else {
        let _ = writeln!(
            md,
            "| (largest thrust, not discussed) | {:.1} kN ({:.2} times the initial weight) at t = {:.1} s |",
            1e-3 * fig.max_thrust.0,
            fig.max_thrust.0 / weight,
            fig.max_thrust.1
        );
    }
    let _ = writeln!(
        md,
        "| 2000 iterations of 0.1 s, until within the margins | landed at t = {} s after {} solves; propellant {:.0} kg |",
        opt(rec.landed, 1),
        rec.solves.len(),
        fig.propellant
    );
    md
}

fn flight_json(setup: &Setup, f: &Flight) -> serde_json::Value {
    let l = f.last();
    let fig = figures(setup, f);
    let e = &fig.excursion;
    json!({
        "flight": f.policy.name(),
        "description": f.policy.describe(),
        "end": {"t": l.t, "x": l.s.x, "z": l.s.z, "vx": l.s.vx, "vz": l.s.vz, "m": l.s.m},
        "landed_t": f.landed,
        "min_z_m": e.min_z.0,
        "min_z_t": e.min_z.1,
        "min_x_m": e.min_x.0,
        "min_x_t": e.min_x.1,
        "below_ground_from_t": e.first_below,
        "back_above_ground_t": e.back_above,
        "time_below_ground_s": e.time_below,
        "time_below_ground_climbing_s": e.climbing_below,
        "propellant_kg": fig.propellant,
        "thrust0_n": fig.thrust0,
        "max_thrust_n": fig.max_thrust.0,
        "max_thrust_t": fig.max_thrust.1,
        "first_upward_thrust_t": fig.first_upward,
        "near_surface_t": fig.near_surface,
        "solves": f.solves.len(),
        "iterations_median": fig.solves.0,
        "iterations_max": fig.solves.1,
        "residual_max": fig.solves.2,
        "guess_residual_max": fig.solves.3,
    })
}

/// Writes every output under `dir` and prints the summary.
pub fn write(setup: &Setup, flights: &[Flight], dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut csv = String::from("t,flight,x,z,vx,vz,m,thrust_x,thrust_z,thrust,alpha_deg\n");
    for f in flights {
        for s in &f.samples {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{}",
                s.t,
                f.policy.name(),
                s.s.x,
                s.s.z,
                s.s.vx,
                s.s.vz,
                s.s.m,
                s.f[0],
                s.f[1],
                s.f[0].hypot(s.f[1]),
                s.f[1].atan2(s.f[0]).to_degrees()
            );
        }
    }
    write_file(&dir.join("trajectory.csv"), &csv)?;
    let mut solves = String::from(
        "t,flight,horizon,mass,iterations,guess_residual,residual,lambda_x,lambda_z,lambda_vx,lambda_vz\n",
    );
    for f in flights {
        for s in &f.solves {
            let [a, b, c, d] = s.plan.lambda;
            let _ = writeln!(
                solves,
                "{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
                s.t,
                f.policy.name(),
                s.plan.horizon,
                s.plan.m,
                s.iterations,
                s.guess_residual,
                s.residual,
                a,
                b,
                c,
                d
            );
        }
    }
    write_file(&dir.join("solves.csv"), &solves)?;
    let (pt, pz) = receding_prediction_min(setup.r0[1], setup.v0[1], setup.horizon, 200.0);
    let (pd, pu) = predicted_crossings(setup, 200.0);
    let (m, tf, g) = (setup.m0, setup.horizon, setup.g);
    let [lx, lvx] = costates_axis(setup.r0[0], setup.v0[0], m, 0.0, tf);
    let [lz, lvz] = costates_axis(setup.r0[1], setup.v0[1], m, g, tf);
    let shooting = (setup.dims == Dims::Two).then(|| {
        let guess = thesis_guess(setup.r0[1], setup.v0[1], m, g, tf);
        let shot = shoot(setup.r0, setup.v0, m, g, tf, setup.mpc_dt, guess);
        json!({
            "guess": guess,
            "guess_residual": shot.guess_residual,
            "lambda": shot.lambda,
            "residual": shot.residual,
            "iterations": shot.iterations,
        })
    });
    let summary = json!({
        "case": setup.id(),
        "title": title(setup),
        "setup": {
            "g": setup.g, "isp_s": setup.isp, "horizon_s": setup.horizon, "mpc_dt_s": setup.mpc_dt,
            "sim_dt_s": setup.sim_dt, "iterations": setup.iterations, "r0": setup.r0, "v0": setup.v0,
            "m0_kg": setup.m0, "margin": setup.margin, "plant_step_s": super::PLANT_STEP, "aero": false,
            "g0_mass_flow": firmware::plant::G0,
        },
        "thesis": {
            "source": "tables 5.3-5.5, figures 5.1 and 5.12 (no numeric results published)",
            "g": 9.81, "isp_s": 311.0, "iterations": 2000, "horizon_s": 30.0, "mpc_dt_s": 0.1, "sim_dt_s": 0.1,
            "x0_m": if setup.dims == Dims::Two { Some(3000.0) } else { None }, "z0_m": 10000.0, "m0_kg": 55000.0,
        },
        "costates_t0_closed_form": [lx, lz, lvx, lvz],
        "shooting_t0": shooting,
        "receding_prediction": {"min_z_m": pz, "min_z_t": pt, "below_ground_from_t": pd, "back_above_ground_t": pu},
        "flights": flights.iter().map(|f| flight_json(setup, f)).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Failure::Failed(e.to_string()))?;
    write_file(&dir.join("summary.json"), &text)?;
    let md = markdown(setup, flights);
    write_file(&dir.join("summary.md"), &md)?;
    super::plot::write(setup, flights, dir)?;
    print!("{md}");
    println!(
        "\nwrote {}/{{trajectory.csv,solves.csv,summary.json,summary.md,path.svg,states.svg}}",
        dir.display()
    );
    crate::sim::png::beside_svgs(dir);
    Ok(())
}
