//! Puts `memory.x` and `link.x` on the linker's search path and links with
//! `link.x`.

use std::env;
use std::fs;
use std::path::PathBuf;

/// Stops the build with a message a person can act on.
fn fail(msg: String) -> ! {
    eprintln!("{msg}");
    std::process::exit(1);
}

fn main() {
    println!("cargo::rerun-if-changed=memory.x");
    println!("cargo::rerun-if-changed=link.x");
    let dir = PathBuf::from(
        env::var_os("CARGO_MANIFEST_DIR")
            .unwrap_or_else(|| fail("CARGO_MANIFEST_DIR is not set: build with cargo".into())),
    );
    let out =
        PathBuf::from(env::var_os("OUT_DIR").unwrap_or_else(|| fail("OUT_DIR is not set: build with cargo".into())));
    for file in ["memory.x", "link.x"] {
        if let Err(e) = fs::copy(dir.join(file), out.join(file)) {
            fail(format!("cannot copy {file} to {}: {e}", out.display()));
        }
    }
    println!("cargo::rustc-link-search={}", out.display());
    println!("cargo::rustc-link-arg-bins=-Tlink.x");
}
