//! Shared helpers for the integration tests in this directory.

use std::path::{Path, PathBuf};

use codegen::diag::{Diagnostic, SourceFile};
use codegen::oracle::{self, OracleResult, OracleSettings};
use codegen::params::ParamValues;
use codegen::problem::ConicProblem;
use codegen::template::ProblemTemplate;
use firmware::flight::{Leg, Scenario};
use firmware::guidance::{Config, Horizon, Limits, Mission, Model, Target};
use firmware::plant::{self, PointMass2, State2};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Loads `spec/<name>.toml`, panicking with the rendered diagnostic.
pub fn spec(name: &str) -> ProblemTemplate {
    let path = root().join("spec").join(format!("{name}.toml"));
    codegen::spec::load(&path).unwrap_or_else(|d| panic!("{d}"))
}

/// The spec's defaults, then `spec/params/<file>.toml` files, then
/// `NAME=VALUE` overrides.
pub fn values(t: &ProblemTemplate, files: &[&str], overrides: &[&str]) -> ParamValues {
    let mut v = ParamValues::defaults(&t.params);
    for f in files {
        let path = root().join("spec/params").join(format!("{f}.toml"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        v.apply_file(&t.params, &SourceFile::new(format!("spec/params/{f}.toml"), text))
            .unwrap_or_else(|d: Diagnostic| panic!("{d}"));
    }
    for o in overrides {
        v.apply_arg(&t.params, o).unwrap_or_else(|d| panic!("{d}"));
    }
    v
}

/// A solved instance: template, parameter values, problem and result.
pub struct Solved {
    /// The compiled spec.
    pub t: ProblemTemplate,
    /// Parameter values used.
    pub values: ParamValues,
    /// The conic problem.
    pub prob: ConicProblem,
    /// clarabel's answer at reference tolerances.
    pub res: OracleResult,
}

impl Solved {
    /// Values of variable `name` at each of its stages.
    pub fn var(&self, name: &str) -> Vec<Vec<f64>> {
        let i = self.t.var_index(name).unwrap_or_else(|| panic!("no variable `{name}`"));
        self.t.var_values(i, &self.res.x)
    }

    /// The value of parameter `name` (all components).
    pub fn param(&self, name: &str) -> Vec<f64> {
        let i = self
            .t
            .params
            .iter()
            .position(|p| p.name == name)
            .unwrap_or_else(|| panic!("no parameter `{name}`"));
        self.values.values[i].clone()
    }
}

/// Solves `spec/<name>.toml` with parameter files and overrides, with
/// clarabel at reference tolerances (1e-10).
pub fn solve(name: &str, files: &[&str], overrides: &[&str]) -> Solved {
    let t = spec(name);
    let values = values(&t, files, overrides);
    let prob = t.instantiate(&values).unwrap_or_else(|d| panic!("{d}"));
    let res = oracle::solve(&prob, &OracleSettings::reference());
    Solved { t, values, prob, res }
}

/// Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Thrust magnitude [N] at each burn stage: m‖u‖ with m = e^η.
pub fn thrust(s: &Solved) -> Vec<f64> {
    let eta = s.var("eta");
    s.var("u").iter().zip(&eta).map(|(u, e)| e[0].exp() * norm(u)).collect()
}

/// Solved, at `rf` with `vf` to 1e-6, never below the pad (the last
/// component of r is up) and never below the dry mass.
pub fn assert_lands(s: &Solved) {
    assert_eq!(s.res.status, codegen::oracle::Status::Solved);
    let (r, v) = (s.var("r"), s.var("v"));
    let (rf, vf) = (s.param("rf"), s.param("vf"));
    let n = r.len() - 1;
    for i in 0..rf.len() {
        assert!((r[n][i] - rf[i]).abs() <= 1e-6, "final position {:?}", r[n]);
        assert!((v[n][i] - vf[i]).abs() <= 1e-6, "final velocity {:?}", v[n]);
    }
    let up = rf.len() - 1;
    for (k, rk) in r.iter().enumerate() {
        assert!(rk[up] >= rf[up] - 1e-6, "below the pad at stage {k}: {rk:?}");
    }
    let m_dry = s.param("m_dry")[0];
    for (k, e) in s.var("eta").iter().enumerate() {
        assert!(
            e[0].exp() >= m_dry * (1.0 - 1e-9),
            "mass {} below dry mass at stage {k}",
            e[0].exp()
        );
    }
}

/// Lossless convexification: σ − ‖u‖ ≤ 1e-5 σ wherever the engine burns
/// (σ above 1e-3 of its peak).
pub fn assert_lossless(s: &Solved) {
    let sigma: Vec<f64> = s.var("sigma").iter().map(|x| x[0]).collect();
    let peak = sigma.iter().copied().fold(0.0, f64::max);
    assert!(peak > 0.0);
    for (k, (sig, u)) in sigma.iter().zip(s.var("u")).enumerate() {
        if *sig > 1e-3 * peak {
            assert!(
                sig - norm(&u) <= 1e-5 * sig,
                "stage {k}: sigma {sig} but |u| {}",
                norm(&u)
            );
        }
    }
}

/// The short closed-loop landing of the guidance tests: the Dummy Rocket
/// on Earth, 1.5 km up and 400 m out, falling at 30 m/s.
pub fn dummy_landing(policy: Horizon) -> Scenario {
    let v = plant::DUMMY;
    let p = plant::EARTH;
    let mut config = Config::thesis(40.0, 60.0);
    config.policy = policy;
    if policy == Horizon::TimeToGo {
        config.horizon = 60.0;
    }
    Scenario {
        plant: PointMass2::new(v, p),
        initial: State2 {
            x: 400.0,
            z: 1500.0,
            vx: -10.0,
            vz: -30.0,
            m: 18_000.0,
        },
        launch: None,
        landing: Some(Leg {
            config,
            mission: Mission {
                target: Target {
                    r: [0.0; 2],
                    v: [0.0; 2],
                },
                model: Model {
                    g: p.g,
                    isp: v.isp,
                    t_max: 0.95 * v.t_max(),
                    t_reserve: 0.05 * v.t_max(),
                    t_min: v.t_min(),
                    m_dry: v.dry_mass,
                    drag: None,
                },
                limits: Limits::DEFAULT,
            },
        }),
        max_step: 0.05,
    }
}
