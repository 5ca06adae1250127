//! Picks the spec module linked into the probe: `PROBE_SPEC=<module>` (a
//! module of `generated-solver`, e.g. `tiny_n3`), or `none` (the default) for
//! the baseline probe without a solver. Writes `$OUT_DIR/selected.rs` and
//! passes the link script.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=PROBE_SPEC");
    println!("cargo::rerun-if-changed=probe.ld");
    println!("cargo::rustc-check-cfg=cfg(probe_baseline)");

    let spec = env::var("PROBE_SPEC").unwrap_or_else(|_| "none".to_owned());
    let is_ident = spec.chars().next().is_some_and(|c| c.is_ascii_lowercase() || c == '_')
        && spec.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !is_ident {
        eprintln!("PROBE_SPEC=`{spec}` is not a module name: give a spec's [problem] name, e.g. `tiny_n3`, or `none`");
        std::process::exit(1);
    }
    let selected = if spec == "none" {
        println!("cargo::rustc-cfg=probe_baseline");
        "pub(crate) use crate::baseline as spec;\n".to_owned()
    } else {
        format!("pub use generated_solver::{spec} as spec;\n")
    };
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("selected.rs"), selected).expect("cannot write $OUT_DIR/selected.rs");

    let dir = env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo::rustc-link-search={dir}");
    println!("cargo::rustc-link-arg-bins=-Tprobe.ld");
}
