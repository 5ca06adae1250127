//! The front end: expressions evaluate exactly as written, and the conic
//! problem of the tiny spec is pinned by a snapshot.

use std::fmt::Write;

use codegen::params::ParamValues;
use codegen::problem::ConicProblem;
use integration_tests::{root, spec};

const EXPRS: &str = r#"
[problem]
name = "exprs"
stages = 2

[parameters]
p = { default = 2.0 }
q = { default = 0.5 }
w = { default = [3.0, 4.0] }
ps = { default = [[10.0], [20.0], [30.0]], stages = "all" }

[definitions]
twice_q = "2 * q"
ramp = "k * p + ps[k]"

[variables]
x = { dim = 2, stages = "first" }

[[constraints]]
name = "row"
expr = "(p^2 + 1) * x[0][0] - q * x[0][0] + exp(q) * x[0][1] / p <= ln(p) * 3 + w[1]"

[[constraints]]
name = "cone"
expr = "norm(twice_q * x[0] - w) <= p * x[0][0] + 1"

[outputs]
arith = { expr = "2 + 3*4 - 6/3" }
neg_pow = { expr = "-2^2" }
pow_right = { expr = "2^3^2" }
roots = { expr = "sqrt(16) + abs(-3)" }
minmax = { expr = "[min(3, 1, 2), max(3, 1, 2)]" }
trig = { expr = "[sin(pi/6), cos(0), tan(pi/4)]" }
exp_ln = { expr = "exp(ln(5))" }
norm_dot_sum = { expr = "[norm([3, 4]), dot([1, 2], [3, 4]), sum([1, 2, 3])]" }
component = { expr = "w[1]" }
per_stage = { expr = "ramp", stages = "all" }
of_solution = { expr = "[x[0][1], x[0][0] * x[0][1]]" }
"#;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
}

#[test]
fn expressions_evaluate_to_hand_computed_values() {
    let t = codegen::spec::from_text("exprs.toml", EXPRS).unwrap_or_else(|d| panic!("{d}"));
    let values = ParamValues::defaults(&t.params);
    let x = [0.25, -1.5];
    let out = t.outputs(&values, &x);
    let get = |name: &str| out.iter().find(|o| o.name == name).unwrap().values.clone();
    let expect: &[(&str, Vec<f64>)] = &[
        ("arith", vec![12.0]),
        ("neg_pow", vec![-4.0]),
        ("pow_right", vec![512.0]),
        ("roots", vec![7.0]),
        ("minmax", vec![1.0, 3.0]),
        ("trig", vec![0.5, 1.0, 1.0]),
        ("exp_ln", vec![5.0]),
        ("norm_dot_sum", vec![5.0, 11.0, 6.0]),
        ("component", vec![4.0]),
        ("of_solution", vec![-1.5, -0.375]),
    ];
    for (name, want) in expect {
        let got = &get(name)[0];
        assert_eq!(got.len(), want.len(), "{name}");
        for (g, w) in got.iter().zip(want) {
            assert!(close(*g, *w), "{name}: got {g}, want {w}");
        }
    }
    // ramp = k p + ps[k] with p = 2 and ps = 10, 20, 30 at stages 0, 1, 2.
    let ramp: Vec<f64> = get("per_stage").iter().map(|row| row[0]).collect();
    assert_eq!(ramp, vec![10.0, 22.0, 34.0]);
}

#[test]
fn coefficients_are_the_written_expressions() {
    let t = codegen::spec::from_text("exprs.toml", EXPRS).unwrap_or_else(|d| panic!("{d}"));
    let prob = t.instantiate(&ParamValues::defaults(&t.params)).unwrap();
    let dense = |r: usize, c: usize| {
        let a = &prob.a;
        (a.colptr[c]..a.colptr[c + 1])
            .find(|&i| a.rowval[i] == r)
            .map(|i| a.nzval[i])
    };
    let (p, q, w1) = (2.0_f64, 0.5_f64, 4.0_f64);
    // Row 0, in a·x + s = b form: (p² + 1 − q) x₀ + (e^q / p) x₁ + s = 3 ln p + w₁.
    assert!(close(dense(0, 0).unwrap(), p * p + 1.0 - q));
    assert!(close(dense(0, 1).unwrap(), q.exp() / p));
    assert!(close(prob.b[0], p.ln() * 3.0 + w1));
    // The cone: s = (p x₀ + 1, 2q x − w) ∈ SOC, so A = −[p, 0; 2q, 0; 0, 2q], b = [1, −3, −4].
    assert!(close(dense(1, 0).unwrap(), -p));
    assert!(close(dense(2, 0).unwrap(), -2.0 * q));
    assert!(close(dense(3, 1).unwrap(), -2.0 * q));
    assert_eq!(dense(1, 1), None, "no structural entry where the spec has none");
    assert_eq!(&prob.b[1..], &[1.0, -3.0, -4.0]);
}

/// `norm(scalar) <= t` is |x| ≤ t: two nonnegative rows t − x and t + x,
/// not a two-dimensional cone, for every solver built on an f64 template.
#[test]
fn the_norm_of_a_scalar_is_two_linear_rows() {
    let text = r#"
[problem]
name = "abs"
stages = 1

[parameters]
c = { default = 3.0 }

[variables]
x = { dim = 2, stages = "first" }

[[constraints]]
name = "slope"
expr = "norm(c * x[0][0] - 1) <= x[0][1] + 2"

[[constraints]]
name = "cone"
expr = "norm(x[0]) <= 5"
"#;
    let t = codegen::spec::from_text("abs.toml", text).unwrap_or_else(|d| panic!("{d}"));
    let prob = t.instantiate(&ParamValues::defaults(&t.params)).unwrap();
    use codegen::problem::Cone;
    assert_eq!(prob.cones, vec![Cone::Nonneg(2), Cone::Soc(3)]);
    // s = b − A x ≥ 0 with s₀ = (x₁ + 2) − (3x₀ − 1), s₁ = (x₁ + 2) + (3x₀ − 1)
    let col = |c: usize| -> Vec<(usize, f64)> {
        let a = &prob.a;
        (a.colptr[c]..a.colptr[c + 1])
            .filter(|&i| a.rowval[i] < 2)
            .map(|i| (a.rowval[i], a.nzval[i]))
            .collect()
    };
    assert_eq!(col(0), vec![(0, 3.0), (1, -3.0)]);
    assert_eq!(col(1), vec![(0, -1.0), (1, -1.0)]);
    assert_eq!(&prob.b[..2], &[3.0, 1.0]);
    // an f32 solver keeps the cone (its rows would lose t ± x to rounding)
    let f32_text = text.replace("[parameters]", "[options]\nscalar = \"f32\"\n\n[parameters]");
    let t = codegen::spec::from_text("abs.toml", &f32_text).unwrap_or_else(|d| panic!("{d}"));
    let prob = t.instantiate(&ParamValues::defaults(&t.params)).unwrap();
    assert_eq!(prob.cones, vec![Cone::Soc(2), Cone::Soc(3)]);
}

/// A readable dump of a conic problem, for snapshots.
fn dump(prob: &ConicProblem) -> String {
    let mut s = String::new();
    let num = |x: f64| format!("{x:.9}");
    writeln!(
        s,
        "n = {}, m = {}, cones = {:?}",
        prob.q.len(),
        prob.b.len(),
        prob.cones
    )
    .unwrap();
    writeln!(s, "constant = {}", num(prob.c)).unwrap();
    writeln!(
        s,
        "q = [{}]",
        prob.q.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ")
    )
    .unwrap();
    writeln!(
        s,
        "b = [{}]",
        prob.b.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ")
    )
    .unwrap();
    for (name, m) in [("P (upper)", &prob.p), ("A", &prob.a)] {
        writeln!(s, "{name}: {}x{}, nnz {}", m.nrows, m.ncols, m.nnz()).unwrap();
        for c in 0..m.ncols {
            let entries: Vec<String> = (m.colptr[c]..m.colptr[c + 1])
                .map(|i| format!("{}:{}", m.rowval[i], num(m.nzval[i])))
                .collect();
            if !entries.is_empty() {
                writeln!(s, "  col {c:2}: {}", entries.join("  ")).unwrap();
            }
        }
    }
    s
}

#[test]
fn tiny_spec_problem_matrix() {
    let t = spec("tiny_n3");
    let prob = t.instantiate(&ParamValues::defaults(&t.params)).unwrap();
    insta::assert_snapshot!(dump(&prob));
}

#[test]
fn every_shipped_spec_compiles() {
    let mut summary = String::new();
    let mut names: Vec<_> = std::fs::read_dir(root().join("spec"))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            let stem = p.file_stem()?.to_string_lossy().into_owned();
            (p.extension()? == "toml").then_some(stem)
        })
        .collect();
    names.sort();
    assert!(names.len() >= 6, "specs: {names:?}");
    for name in names {
        let t = spec(&name);
        assert_eq!(t.name, name, "a spec's problem name is its file name");
        let prob = t
            .instantiate(&ParamValues::defaults(&t.params))
            .unwrap_or_else(|d| panic!("{d}"));
        let socs = prob
            .cones
            .iter()
            .filter(|c| matches!(c, codegen::problem::Cone::Soc(_)))
            .count();
        writeln!(
            summary,
            "{name}: N = {}, {} parameters, {} variables, {} rows, {} second-order cones, nnz(A) = {}, nnz(P) = {}",
            t.stages,
            t.params.len(),
            t.num_cols(),
            t.num_rows(),
            socs,
            prob.a.nnz(),
            prob.p.nnz()
        )
        .unwrap();
    }
    insta::assert_snapshot!(summary);
}

#[test]
fn landing_n1000_is_landing_n150_with_more_stages() {
    let strip = |name: &str| -> Vec<String> {
        std::fs::read_to_string(root().join("spec").join(format!("{name}.toml")))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .filter(|l| !l.starts_with("name = ") && !l.starts_with("stages = ") && !l.starts_with("dt = "))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(
        strip("landing_n150"),
        strip("landing_n1000"),
        "the two landing specs drifted apart"
    );
    assert_eq!(spec("landing_n1000").stages, 1000);
}
