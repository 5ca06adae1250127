//! The generated API: typed parameters, const construction, accessors,
//! invalid parameters, and snapshots of the KKT summaries, of the tiny
//! spec's emitted code and of solutions for fixed parameters.

use std::sync::Mutex;

use codegen::emit;
use generated_solver::ipm::{Settings, Status};
use generated_solver::{landing_n150, tiny_n3};
use integration_tests::{root, spec, values};

/// `Solver::new` is const: a solver can live in a `static`.
static TINY: Mutex<tiny_n3::Solver> = Mutex::new(tiny_n3::Solver::new());

fn on_big_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .unwrap()
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e));
}

#[test]
fn typed_accessors_match_the_spec() {
    let mut s = TINY.lock().unwrap();
    let p = tiny_n3::Params::DEFAULT;
    let info = s.solve(&p, &Settings::default());
    assert_eq!(info.status, Status::Solved);
    // Start and landing constraints hold through the typed accessors.
    let r0 = s.r(0).unwrap();
    assert!((r0[0] - p.r0[0]).abs() < 1e-8 && (r0[1] - p.r0[1]).abs() < 1e-8);
    let rn = s.r(3).unwrap();
    assert!(rn[0].abs() < 1e-7 && rn[1].abs() < 1e-7);
    assert!(s.u(3).is_none() && s.r(4).is_none());
    // The slack bounds the thrust at every stage.
    for k in 0..3 {
        let u = s.u(k).unwrap();
        assert!(s.s(k).unwrap() >= (u[0] * u[0] + u[1] * u[1]).sqrt() - 1e-7);
    }
    // Outputs agree with the front end's evaluation of the same expressions.
    let t = spec("tiny_n3");
    let host = t.outputs(&values(&t, &[], &[]), s.primal());
    let effort = host.iter().find(|o| o.name == "effort").unwrap();
    assert!((effort.values[0][0] - s.effort()).abs() < 1e-12);
    let speed = host.iter().find(|o| o.name == "speed").unwrap();
    for (k, v) in speed.values.iter().enumerate() {
        assert!((v[0] - s.speed(k).unwrap()).abs() < 1e-12);
    }
}

#[test]
fn nan_infinite_and_out_of_range_parameters_are_refused() {
    let mut s = TINY.lock().unwrap();
    let settings = Settings::default();
    let base = tiny_n3::Params::DEFAULT;
    type Change = fn(&mut tiny_n3::Params);
    let cases: [(&str, Change); 5] = [
        ("NaN scalar", |p| p.dt = f64::NAN),
        ("infinite vector component", |p| p.r0[1] = f64::INFINITY),
        ("NaN per-stage value", |p| p.bias[2][0] = f64::NAN),
        ("below the declared minimum", |p| p.dt = 1e-4),
        ("negative where min = 0", |p| p.umax = -1.0),
    ];
    for (what, change) in cases {
        let mut p = base;
        change(&mut p);
        assert!(p.check().is_err(), "{what}");
        let info = s.solve(&p, &settings);
        assert_eq!(info.status, Status::InvalidParameters, "{what}");
    }
    // And the same parameters are fine again afterwards.
    assert_eq!(s.solve(&base, &settings).status, Status::Solved);
}

#[test]
fn a_per_stage_nan_on_the_landing_is_refused() {
    on_big_stack(|| {
        let mut s = Box::new(landing_n150::Solver::new());
        let mut p = landing_n150::Params::DEFAULT;
        p.m_ref[77][0] = f64::NAN;
        assert_eq!(s.solve(&p, &Settings::default()).status, Status::InvalidParameters);
        p.m_ref[77][0] = 0.0;
        assert_eq!(s.solve(&p, &Settings::default()).status, Status::Solved);
    });
}

#[test]
fn wrong_parameter_shapes_through_the_dynamic_interface() {
    on_big_stack(|| {
        let mut s = generated_solver::boxed("tiny_n3").unwrap();
        let settings = Settings::default();
        // r0 has two components, not three.
        let bad: [&[f64]; 5] = [&[0.5], &[9.81], &[30.0], &[0.1], &[1.0, 2.0, 3.0]];
        assert_eq!(s.solve_dyn(&bad, &settings).status, Status::InvalidParameters);
        assert!(generated_solver::boxed("no_such_spec").is_none());
    });
}

fn spec_paths() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("spec"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn kkt_summaries() {
    let mut out = String::from(
        "spec | n | m | KKT | nnz(L) | nnz(L) AMD | flops | flops AMD | ordering | strategy | bodies | runs\n",
    );
    for path in spec_paths() {
        let t = codegen::spec::load(&path).unwrap_or_else(|d| panic!("{d}"));
        let g = emit::generate(&t, "test").unwrap_or_else(|d| panic!("{d}"));
        let k = &g.kkt;
        out.push_str(&format!(
            "{} | {} | {} | {} | {} | {} | {} | {} | {:?} | {} | {} | {}\n",
            t.name,
            k.n,
            k.m,
            k.dim(),
            k.symbolic.nnz_l(),
            k.amd.nnz_l(),
            k.symbolic.flops(),
            k.amd.flops(),
            k.symbolic.ordering,
            emit::strategy_name(g.strategy),
            g.schedule.shapes.len(),
            g.schedule.runs.len()
        ));
        // The factor is never much denser than AMD's.
        assert!(k.symbolic.nnz_l() <= k.amd.nnz_l() * 3 / 2, "{}", t.name);
    }
    insta::assert_snapshot!(out);
}

#[test]
fn tiny_emitted_code() {
    let t = spec("tiny_n3");
    let g = emit::generate(&t, "cargo xtask gen spec/tiny_n3.toml").unwrap();
    let mut all = String::new();
    for f in &g.files {
        all.push_str(&format!("===== {} =====\n{}", f.name, f.text));
    }
    all.push_str(&format!("===== include/tiny_n3.h =====\n{}", g.c_header));
    all.push_str(&format!("===== python/tiny_n3.py =====\n{}", g.python));
    insta::assert_snapshot!(all);
}

#[test]
fn solution_summaries_for_fixed_parameters() {
    on_big_stack(|| {
        let cases: [(&str, &[&str]); 7] = [
            ("tiny_n3", &[]),
            ("landing_n150", &[]),
            ("landing_n150", &["falcon9_mars_case_c"]),
            ("landing_limits_n150", &[]),
            ("launch_n150", &[]),
            ("landing3d_n100", &[]),
            ("landing_n150", &["dummy_mars_tmin"]),
        ];
        let mut out = String::new();
        for (name, files) in cases {
            let t = spec(name);
            let v = values(&t, files, &[]);
            let prob = t.instantiate(&v).unwrap();
            let mut s = generated_solver::boxed(name).unwrap();
            let slices: Vec<&[f64]> = v.values.iter().map(Vec::as_slice).collect();
            let info = s.solve_dyn(&slices, &Settings::default());
            let x = &s.primal_f64();
            let f = codegen::solution::objective(&prob, x);
            out.push_str(&format!(
                "{name} {files:?}: {:?}, objective {:.6e}, residual < 1e-6: {}\n",
                info.status,
                f,
                codegen::solution::primal_residual(&prob, x)
                    < 1e-6 * prob.b.iter().fold(1.0_f64, |m, b| m.max(b.abs()))
            ));
        }
        insta::assert_snapshot!(out);
    });
}

/// A solve that takes its last step back must end on the iterate before it,
/// not on a rounding of it: in f32, the step of iteration 22 on these
/// parameters grew τ about 10⁸-fold and went backwards; taken back by
/// subtraction it left τ ≈ 0, and the solver returned `AlmostSolved` with
/// an infinite solution (MC1 with the f32 solver crashed three runs on it).
#[test]
fn an_f32_solve_that_takes_its_step_back_returns_the_iterate_before() {
    on_big_stack(|| {
        let name = "landing_f32_n150";
        let t = spec(name);
        let mut v = codegen::params::ParamValues::defaults(&t.params);
        let path = root().join("tests/data/landing_f32_step_taken_back.toml");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        v.apply_file(
            &t.params,
            &codegen::diag::SourceFile::new(path.display().to_string(), text),
        )
        .unwrap_or_else(|d| panic!("{d}"));
        let prob = t.instantiate(&v).unwrap();
        let mut s = generated_solver::boxed(name).unwrap();
        let slices: Vec<&[f64]> = v.values.iter().map(Vec::as_slice).collect();
        let info = s.solve_dyn(&slices, &Settings::default());
        assert!(
            matches!(info.status, Status::Solved | Status::AlmostSolved),
            "{:?} after {} iterations",
            info.status,
            info.iterations
        );
        let x = s.primal_f64();
        assert!(
            x.iter().all(|v| v.is_finite()),
            "a usable status with a non-finite solution"
        );
        let ours = codegen::solution::objective(&prob, &x);
        let reference = codegen::oracle::solve(&prob, &codegen::oracle::OracleSettings::reference());
        assert_eq!(reference.status, codegen::oracle::Status::Solved);
        let rel = (ours - reference.objective).abs() / reference.objective.abs().max(1.0);
        assert!(
            rel <= codegen::verify::objective_target(&t),
            "objective {ours} against clarabel's {}",
            reference.objective
        );
    });
}
