//! Picks the spec module linked into the probe: `PROBE_SPEC=<module>` (a
//! module of `generated-solver`, e.g. `tiny_n3`), or `none` (the default) for
//! the baseline probe without a solver. Writes `$OUT_DIR/selected.rs` and
//! passes the link script, with the memory regions `PROBE_MEMORY` names:
//! `teensy41` (the default) or `unbounded` (to measure a solver that does
//! not fit).

use std::env;
use std::fs;
use std::path::PathBuf;

/// Stops the build with a message a person can act on.
fn fail(msg: String) -> ! {
    eprintln!("{msg}");
    std::process::exit(1);
}

fn main() {
    println!("cargo::rerun-if-env-changed=PROBE_SPEC");
    println!("cargo::rerun-if-env-changed=PROBE_MEMORY");
    println!("cargo::rerun-if-changed=probe.ld");
    println!("cargo::rerun-if-changed=memory-teensy41.x");
    println!("cargo::rerun-if-changed=memory-unbounded.x");
    println!("cargo::rustc-check-cfg=cfg(probe_baseline)");

    let spec = env::var("PROBE_SPEC").unwrap_or_else(|_| "none".to_owned());
    let is_ident = spec.chars().next().is_some_and(|c| c.is_ascii_lowercase() || c == '_')
        && spec
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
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
    let out =
        PathBuf::from(env::var_os("OUT_DIR").unwrap_or_else(|| fail("OUT_DIR is not set: build with cargo".into())));
    if let Err(e) = fs::write(out.join("selected.rs"), selected) {
        fail(format!("cannot write {}: {e}", out.join("selected.rs").display()));
    }

    let dir = PathBuf::from(
        env::var_os("CARGO_MANIFEST_DIR")
            .unwrap_or_else(|| fail("CARGO_MANIFEST_DIR is not set: build with cargo".into())),
    );
    let memory = env::var("PROBE_MEMORY").unwrap_or_else(|_| "teensy41".to_owned());
    if memory != "teensy41" && memory != "unbounded" {
        eprintln!("PROBE_MEMORY=`{memory}`: give `teensy41` or `unbounded`");
        std::process::exit(1);
    }
    if let Err(e) = fs::copy(dir.join(format!("memory-{memory}.x")), out.join("memory.x")) {
        fail(format!("cannot write {}: {e}", out.join("memory.x").display()));
    }
    println!("cargo::rustc-link-search={}", out.display());
    println!("cargo::rustc-link-search={}", dir.display());
    println!("cargo::rustc-link-arg-bins=-Tprobe.ld");
}
