//! PNG copies of the SVG plots, for viewers and documents that take only
//! raster images: each `*.svg` of an output directory is rendered beside
//! it in process by `resvg`, its text set in the system's fonts.

use std::path::Path;

use resvg::{tiny_skia, usvg};

/// Scale of the PNG copies against the SVGs' own size (1000–1400 px wide).
const SCALE: f32 = 1.4;

/// Families tried, in order, for the plots' `sans-serif` text; then any
/// installed family named "Sans", then any family at all.
const SANS: [&str; 4] = ["DejaVu Sans", "Liberation Sans", "Arial", "Helvetica"];

/// Renders every SVG in `dir` to a PNG beside it and prints what it wrote.
/// Never fails the command: the SVGs are the plots, the PNGs a convenience,
/// so a plot that cannot be rendered is a warning.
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
    let options = options();
    if options.fontdb.is_empty() {
        eprintln!(
            "warning: no fonts installed, the PNG plots have no text \
             (e.g. `apt-get install fonts-dejavu-core`)"
        );
    }
    let mut written = Vec::new();
    for svg in &svgs {
        let png = svg.with_extension("png");
        match render(svg, &png, &options) {
            Ok(()) => written.push(
                png.file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            ),
            Err(e) => eprintln!("warning: no PNG of {}: {e}", svg.display()),
        }
    }
    if !written.is_empty() {
        println!("wrote {}/{{{}}}", dir.display(), written.join(","));
    }
}

/// Parser options with the system's fonts, `sans-serif` mapped to one that
/// is installed.
fn options() -> usvg::Options<'static> {
    let mut options = usvg::Options::default();
    let db = options.fontdb_mut();
    db.load_system_fonts();
    let families: Vec<String> = db
        .faces()
        .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
        .collect();
    let sans = SANS
        .iter()
        .find(|want| families.iter().any(|f| f == *want))
        .map(|s| (*s).to_owned())
        .or_else(|| {
            families
                .iter()
                .find(|f| f.contains("Sans") && !f.contains("Mono"))
                .cloned()
        })
        .or_else(|| families.first().cloned());
    if let Some(sans) = sans {
        db.set_sans_serif_family(sans);
    }
    options
}

/// Renders one SVG file to a PNG file on a white background.
fn render(svg: &Path, png: &Path, options: &usvg::Options<'_>) -> Result<(), String> {
    let data = std::fs::read(svg).map_err(|e| e.to_string())?;
    let tree = usvg::Tree::from_data(&data, options).map_err(|e| e.to_string())?;
    let size = tree.size();
    let (w, h) = (size.width() * SCALE, size.height() * SCALE);
    // `as` saturates; a zero or absurd size is refused by `Pixmap::new`.
    let mut pixmap = tiny_skia::Pixmap::new(w.ceil() as u32, h.ceil() as u32)
        .ok_or_else(|| format!("cannot allocate a {w:.0}x{h:.0} px image"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(SCALE, SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap.save_png(png).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("png-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{e}"))
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_directory_without_svgs_is_left_alone() {
        let dir = scratch("none");
        std::fs::write(dir.join("a.csv"), "x\n").unwrap_or_else(|e| panic!("{e}"));
        beside_svgs(&dir);
        assert_eq!(names(&dir), ["a.csv"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn each_svg_gets_a_scaled_png_with_its_drawing() {
        let dir = scratch("draw");
        // A black square in the right half of a 100x50 canvas.
        let svg = r##"<svg width="100" height="50" xmlns="http://www.w3.org/2000/svg">
            <rect x="50" y="0" width="50" height="50" fill="#000000"/></svg>"##;
        std::fs::write(dir.join("plot.svg"), svg).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("broken.svg"), "<svg").unwrap_or_else(|e| panic!("{e}"));
        beside_svgs(&dir);
        assert_eq!(names(&dir), ["broken.svg", "plot.png", "plot.svg"]);
        let png = tiny_skia::Pixmap::load_png(dir.join("plot.png")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((png.width(), png.height()), (140, 70));
        let at = |x: u32, y: u32| png.pixel(x, y).map(|p| (p.red(), p.green(), p.blue()));
        assert_eq!(at(20, 35), Some((255, 255, 255)), "left half: the white background");
        assert_eq!(at(120, 35), Some((0, 0, 0)), "right half: the square");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
