//! Front end of the rocket-guidance SOCP generator.
//!
//! A spec (`spec/*.toml`) is read and checked by [`spec`], giving a
//! [`template::ProblemTemplate`]: a stage-structured parametric SOCP whose
//! sparsity is fixed by the spec and whose coefficients are expressions of
//! runtime parameters. [`template::ProblemTemplate::instantiate`] evaluates
//! it for a [`params::ParamValues`] into the canonical conic form
//! ([`problem::ConicProblem`]), which [`oracle`] solves with clarabel, the
//! project's reference solver.
//!
//! ```no_run
//! use codegen::{oracle, params::ParamValues, spec};
//! let t = spec::load("spec/landing_n150.toml".as_ref()).unwrap();
//! let values = ParamValues::defaults(&t.params);
//! let prob = t.instantiate(&values).unwrap();
//! let res = oracle::solve(&prob, &oracle::OracleSettings::default());
//! println!("{:?} in {} iterations", res.status, res.iterations);
//! ```

pub mod diag;
pub mod draws;
pub mod emit;
pub mod eval;
pub mod expr;
pub mod kkt;
pub mod oracle;
pub mod params;
pub mod problem;
pub mod products;
pub mod runs;
pub mod schedule;
pub mod solution;
pub mod spec;
pub mod template;
pub mod verify;
