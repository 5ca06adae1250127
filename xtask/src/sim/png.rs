//! PNG copies of the SVG plots, for viewers and documents that take only
//! raster images: each `*.svg` of an output directory is rendered beside
//! it with `rsvg-convert` (Debian's `librsvg2-bin`) when that is installed.

use std::path::Path;
use std::process::Command;

/// The rasteriser.
const RSVG: &str = "rsvg-convert";
/// Width of the PNG copies, px (the SVGs are 1000–1400 px wide).
const WIDTH: &str = "1400";

/// Renders every SVG in `dir` to a PNG beside it; prints what it did, or
/// how to get PNGs when the rasteriser is missing. Never fails the command:
/// the SVGs are the plots, the PNGs a convenience.
pub fn beside_svgs(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut svgs: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    svgs.sort();
    if svgs.is_empty() {
        return;
    }
    if Command::new(RSVG).arg("--version").output().is_err() {
        println!("(PNG copies of the plots: install `{RSVG}`, e.g. `apt-get install librsvg2-bin`)");
        return;
    }
    let mut written = Vec::new();
    for svg in &svgs {
        let png = svg.with_extension("png");
        let ok = Command::new(RSVG)
            .args(["-w", WIDTH, "-b", "white", "-o"])
            .arg(&png)
            .arg(svg)
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            written.push(
                png.file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            );
        } else {
            eprintln!("warning: `{RSVG}` could not render {}", svg.display());
        }
    }
    if !written.is_empty() {
        println!("wrote {}/{{{}}}", dir.display(), written.join(","));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_without_svgs_is_left_alone() {
        let dir = std::env::temp_dir().join(format!("png-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("a.csv"), "x\n").unwrap_or_else(|e| panic!("{e}"));
        beside_svgs(&dir);
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{e}"))
            .filter_map(|e| e.ok())
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
