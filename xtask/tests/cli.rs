//! The `cargo xtask solve` command line: exit status 0 on success, 1 when
//! the problem does not solve, 2 on bad input with a located message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The repository root, where `spec/` lives.
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// Runs `xtask ARGS` at the repository root.
fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(ROOT)
        .output()
        .expect("the xtask binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn assert_status(o: &Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "expected exit status {code}\n--- stdout\n{}\n--- stderr\n{}",
        stdout(o),
        stderr(o)
    );
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
}

/// A file in a fresh directory under the system temp dir, removed on drop.
struct TempFile {
    dir: PathBuf,
    path: PathBuf,
}

impl TempFile {
    fn new(name: &str, text: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "xtask-cli-{}-{}",
            std::process::id(),
            COUNT.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        Self { dir, path }
    }

    fn path(&self) -> &Path {
        &self.path
    }

    fn arg(&self) -> &str {
        self.path.to_str().expect("a UTF-8 temp path")
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A small valid spec: `x[k] <= ln(p)`, maximise the sum of x.
const LOG_SPEC: &str = include_str!("../../tests/fixtures/log_bound.toml");

#[test]
fn a_small_spec_solves() {
    let spec = TempFile::new("log_bound.toml", LOG_SPEC);
    let o = xtask(&["solve", spec.arg()]);
    assert_status(&o, 0);
    assert!(stdout(&o).contains("Solved"), "{}", stdout(&o));
}

#[test]
fn bad_spec_exits_2_with_file_line_col() {
    let spec = TempFile::new("bad.toml", &LOG_SPEC.replace("ln(p)", "ln(q)"));
    let o = xtask(&["solve", spec.arg()]);
    assert_status(&o, 2);
    let err = stderr(&o);
    // `expr = "x[k] <= ln(q)"` is line 14; `q` is column 20.
    let want = format!("{}:14:20", spec.path().display());
    assert!(err.contains(&want), "expected {want} in\n{err}");
    assert!(err.contains("unknown name `q`"), "{err}");
    assert!(err.contains("did you mean `p`?"), "{err}");
}

#[test]
fn non_convex_spec_exits_2() {
    let spec = TempFile::new("bad.toml", &LOG_SPEC.replace("x[k] <= ln(p)", "x[k] * x[k] <= ln(p)"));
    let o = xtask(&["solve", spec.arg()]);
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.contains(&format!("{}:14:9", spec.path().display())), "{err}");
    assert!(err.contains("not affine"), "{err}");
}

#[test]
fn toml_error_exits_2_with_location() {
    let spec = TempFile::new("bad.toml", &LOG_SPEC.replace("stages = 3", "stages = = 3"));
    let o = xtask(&["solve", spec.arg()]);
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains(&format!("{}:3:", spec.path().display())),
        "{}",
        stderr(&o)
    );
}

#[test]
fn data_error_exits_2() {
    // ln(-1): the constant of `upper` is NaN for these parameter values.
    let spec = TempFile::new("log_bound.toml", LOG_SPEC);
    let o = xtask(&["solve", spec.arg(), "--param", "p=-1"]);
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.contains("NaN") && err.contains("`upper`"), "{err}");
    assert!(err.contains(&format!("{}:14:17", spec.path().display())), "{err}");
}

#[test]
fn nan_parameter_exits_2() {
    let o = xtask(&["solve", "spec/landing_n150.toml", "--param", "Tmax=nan"]);
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.contains("Tmax") && err.contains("NaN"), "{err}");
    assert!(err.contains("help:"), "{err}");
}

#[test]
fn infinite_and_malformed_parameters_exit_2() {
    for arg in [
        "Tmax=inf",
        "Tmax=-inf",
        "Tmax=fast",
        "Tmax",
        "r0=[1, 2, 3]",
        "r0=5",
        "m0=-1",
    ] {
        let o = xtask(&["solve", "spec/landing_n150.toml", "--param", arg]);
        assert_status(&o, 2);
        assert!(stderr(&o).contains("help:"), "{arg}: {}", stderr(&o));
    }
}

#[test]
fn unknown_parameter_exits_2_with_suggestion() {
    let o = xtask(&["solve", "spec/landing_n150.toml", "--param", "nosuch=1"]);
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.contains("no parameter `nosuch`"), "{err}");
    // Nothing is close to `nosuch`: the help lists the parameters.
    assert!(err.contains("help:") && err.contains("`Tmax`"), "{err}");

    let o = xtask(&["solve", "spec/landing_n150.toml", "--param", "Tmx=1"]);
    assert_status(&o, 2);
    assert!(stderr(&o).contains("did you mean `Tmax`?"), "{}", stderr(&o));
}

#[test]
fn bad_parameter_file_exits_2_with_location() {
    let file = TempFile::new("params.toml", "dt = 0.5\n\nTmx = 1e6\n");
    let o = xtask(&["solve", "spec/landing_n150.toml", "--params", file.arg()]);
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.contains(&format!("{}:3:1", file.path().display())), "{err}");
    assert!(err.contains("did you mean `Tmax`?"), "{err}");

    let file = TempFile::new("params.toml", "dt = 0.5\nr0 = [1, 2\n");
    let o = xtask(&["solve", "spec/landing_n150.toml", "--params", file.arg()]);
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains(&format!("{}:2:", file.path().display())),
        "{}",
        stderr(&o)
    );

    let o = xtask(&[
        "solve",
        "spec/landing_n150.toml",
        "--params",
        "spec/params/no_such_file.toml",
    ]);
    assert_status(&o, 2);
    assert!(stderr(&o).contains("cannot read parameter file"), "{}", stderr(&o));
}

#[test]
fn missing_spec_exits_2() {
    let o = xtask(&["solve", "spec/no_such_spec.toml"]);
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.contains("cannot read spec `spec/no_such_spec.toml`"), "{err}");
    assert!(err.contains("help:"), "{err}");
}

#[test]
fn bad_tolerance_exits_2() {
    let o = xtask(&["solve", "spec/landing_n150.toml", "--tol", "nan"]);
    assert_status(&o, 2);
}

#[test]
fn infeasible_problem_exits_1() {
    // One Merlin engine (845 kN) against a 395.7 t vehicle: thrust/weight
    // 0.22, it cannot stop before the ground.
    let o = xtask(&["solve", "spec/landing_n150.toml", "--param", "Tmax=845000"]);
    assert_status(&o, 1);
    assert!(stdout(&o).contains("PrimalInfeasible"), "{}", stdout(&o));
    assert!(stderr(&o).contains("did not solve"), "{}", stderr(&o));
}

#[test]
fn json_report() {
    let out = TempFile::new("result.json", "");
    let o = xtask(&["solve", "spec/landing_n150.toml", "--json", out.arg()]);
    assert_status(&o, 0);
    let text = std::fs::read_to_string(out.path()).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    for key in ["status", "iterations", "objective", "outputs", "variables"] {
        assert!(doc.get(key).is_some(), "no `{key}` in\n{text}");
    }
    assert_eq!(doc["status"], "Solved");
    assert!(doc["iterations"].as_u64().is_some_and(|n| n > 0));
    assert!(doc["objective"].as_f64().is_some_and(f64::is_finite));
    assert!(
        doc["outputs"].is_array() || doc["outputs"].is_object(),
        "{}",
        doc["outputs"]
    );
    let r = &doc["variables"]["r"];
    assert_eq!(r["first_stage"], 0);
    assert_eq!(r["values"].as_array().map(Vec::len), Some(151));
}
