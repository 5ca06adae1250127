//! Plots of the Minimum Principle flights (SVG, plotters): `path.svg` (z
//! against x in 2-D, the phase plane z–vz in 1-D, each with a zoom on the
//! pad) and `states.svg` (states and thrust over time, with zooms near the
//! ground), the ground z = 0 drawn and the underground shaded.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Dims, Flight, Policy, Sample, Setup, excursion};
use crate::Failure;
use crate::sim::plot::{fail, range};

const GROUND: RGBColor = RGBColor(140, 86, 75);

fn color(p: Policy) -> RGBColor {
    match p {
        Policy::Receding => RGBColor(31, 119, 180),
        Policy::OpenLoop => RGBColor(255, 127, 14),
        Policy::TimeToGo => RGBColor(44, 160, 44),
    }
}

fn label(p: Policy) -> &'static str {
    match p {
        Policy::Receding => "receding MPC (thesis)",
        Policy::OpenLoop => "open loop",
        Policy::TimeToGo => "time-to-go MPC",
    }
}

type Point = (f64, f64);

/// The segment `a → b` clipped to the box (Liang–Barsky): the clipped end
/// points and whether each is the original one.
fn clip_segment(a: Point, b: Point, (x0, x1): Point, (y0, y1): Point) -> Option<(Point, Point, bool, bool)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut u0, mut u1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > u1 {
                    return None;
                }
                u0 = u0.max(r);
            } else {
                if r < u0 {
                    return None;
                }
                u1 = u1.min(r);
            }
        }
    }
    let at = |u: f64| (a.0 + u * dx, a.1 + u * dy);
    let start = if u0 == 0.0 { a } else { at(u0) };
    let end = if u1 == 1.0 { b } else { at(u1) };
    Some((start, end, u0 == 0.0, u1 == 1.0))
}

/// The polyline clipped to the box, as runs of connected points.
fn clip(points: &[Point], xr: Point, yr: Point) -> Vec<Vec<Point>> {
    let mut runs: Vec<Vec<Point>> = Vec::new();
    let mut open = false;
    for w in points.windows(2) {
        let [a, b] = w else { continue };
        let Some((p, q, from_a, to_b)) = clip_segment(*a, *b, xr, yr) else {
            open = false;
            continue;
        };
        match runs.last_mut() {
            Some(run) if open && from_a => run.push(q),
            _ => runs.push(vec![p, q]),
        }
        open = to_b;
    }
    runs
}

/// Where the ground z = 0 lies in a panel.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ground {
    /// Not in this panel (a thin zero line instead).
    None,
    /// The panel's y is z: ground at y = 0, underground below.
    Below,
    /// The panel's x is z: ground at x = 0, underground to the left.
    Left,
}

struct Curve {
    policy: Policy,
    points: Vec<Point>,
}

struct Panel<'a> {
    caption: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    xr: Point,
    yr: Point,
    ground: Ground,
    legend: bool,
}

fn draw(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    file: &Path,
    p: &Panel<'_>,
    curves: &[Curve],
) -> Result<(), Failure> {
    let mut builder = ChartBuilder::on(area);
    builder.margin(10).x_label_area_size(35).y_label_area_size(70);
    if !p.caption.is_empty() {
        builder.caption(p.caption, ("sans-serif", 18));
    }
    let mut chart = builder
        .build_cartesian_2d(p.xr.0..p.xr.1, p.yr.0..p.yr.1)
        .map_err(|e| fail(file, e))?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .draw()
        .map_err(|e| fail(file, e))?;
    let (shade, line) = match p.ground {
        Ground::Below => (
            Some([(p.xr.0, p.yr.0), (p.xr.1, 0.0f64.max(p.yr.0))]),
            vec![(p.xr.0, 0.0), (p.xr.1, 0.0)],
        ),
        Ground::Left => (
            Some([(p.xr.0, p.yr.0), (0.0f64.max(p.xr.0), p.yr.1)]),
            vec![(0.0, p.yr.0), (0.0, p.yr.1)],
        ),
        Ground::None => (None, vec![(p.xr.0, 0.0), (p.xr.1, 0.0)]),
    };
    let zero_visible = match p.ground {
        Ground::Left => p.xr.0 < 0.0 && p.xr.1 > 0.0,
        _ => p.yr.0 < 0.0 && p.yr.1 > 0.0,
    };
    if let Some(rect) = shade
        && zero_visible
    {
        chart
            .draw_series([Rectangle::new(rect, GROUND.mix(0.15).filled())])
            .map_err(|e| fail(file, e))?;
    }
    if zero_visible {
        let style = if p.ground == Ground::None {
            BLACK.mix(0.4).stroke_width(1)
        } else {
            GROUND.stroke_width(2)
        };
        let s = chart
            .draw_series(LineSeries::new(line, style))
            .map_err(|e| fail(file, e))?;
        if p.ground != Ground::None {
            s.label("ground z = 0")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GROUND.stroke_width(2)));
        }
    }
    for c in curves {
        let col = color(c.policy);
        for (k, run) in clip(&c.points, p.xr, p.yr).into_iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(run, col.stroke_width(2)))
                .map_err(|e| fail(file, e))?;
            if k == 0 {
                s.label(label(c.policy))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
            }
        }
    }
    if p.legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(file, e))?;
    }
    Ok(())
}

type Get = fn(&Sample) -> f64;

/// At most about [`MAX_POINTS`] of `samples`, evenly strided, the last kept.
fn thin(samples: &[Sample]) -> impl Iterator<Item = &Sample> {
    let stride = samples.len().div_ceil(MAX_POINTS).max(1);
    let last = samples.len().saturating_sub(1);
    samples
        .iter()
        .enumerate()
        .filter(move |(k, _)| k % stride == 0 || *k == last)
        .map(|(_, s)| s)
}

/// Points per curve in the plots.
const MAX_POINTS: usize = 2000;

fn curves(flights: &[Flight], x: Get, y: Get) -> Vec<Curve> {
    flights
        .iter()
        .map(|f| Curve {
            policy: f.policy,
            points: thin(&f.samples).map(|s| (x(s), y(s))).collect(),
        })
        .collect()
}

/// Half-width of a zoom on the end of the flights: 1.5 times the largest
/// `|get|` of the receding flight from its first ground crossing on.
fn zoom(flights: &[Flight], get: Get) -> f64 {
    let Some(rec) = flights.iter().find(|f| f.policy == Policy::Receding) else {
        return 1.0;
    };
    let from = excursion(&rec.samples).first_below.unwrap_or(0.0);
    let m = rec
        .samples
        .iter()
        .filter(|s| s.t >= from)
        .map(|s| get(s).abs())
        .fold(0.0, f64::max);
    (1.5 * m).max(1e-3)
}

fn path(setup: &Setup, flights: &[Flight], file: &Path) -> Result<(), Failure> {
    let root = SVGBackend::new(file, (1400, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(file, e))?;
    let panels = root.split_evenly((1, 2));
    let all = || flights.iter().flat_map(|f| f.samples.iter());
    let (x, y, xd, yd, ground): (Get, Get, &str, &str, Ground) = match setup.dims {
        Dims::Two => (|s| s.s.x, |s| s.s.z, "x [m]", "z [m]", Ground::Below),
        Dims::One => (|s| s.s.z, |s| s.s.vz, "z [m]", "vz [m/s]", Ground::Left),
    };
    let c = curves(flights, x, y);
    let full = Panel {
        caption: match setup.dims {
            Dims::Two => "Minimum Principle 2-D: path",
            Dims::One => "Minimum Principle 1-D: phase plane",
        },
        x_desc: xd,
        y_desc: yd,
        xr: range(all().map(x).chain([0.0])),
        yr: range(all().map(y).chain([0.0])),
        ground,
        legend: true,
    };
    let (zx, zy) = match setup.dims {
        Dims::Two => {
            let w = zoom(flights, |s| s.s.x).max(zoom(flights, |s| s.s.z));
            ((-w, w), (-w, w))
        }
        Dims::One => {
            let (a, b) = (zoom(flights, |s| s.s.z), zoom(flights, |s| s.s.vz));
            ((-a, a), (-b, b))
        }
    };
    let near = Panel {
        caption: "near the pad (the underground excursion)",
        xr: zx,
        yr: zy,
        legend: false,
        ..full
    };
    if let [left, right] = panels.as_slice() {
        draw(left, file, &full, &c)?;
        draw(right, file, &near, &c)?;
    }
    root.present().map_err(|e| fail(file, e))
}

fn states(setup: &Setup, flights: &[Flight], file: &Path) -> Result<(), Failure> {
    struct Spec {
        y_desc: &'static str,
        get: Get,
        ground: Ground,
        zoomed: bool,
    }
    let spec = |y_desc, get, ground, zoomed| Spec {
        y_desc,
        get,
        ground,
        zoomed,
    };
    let z = Ground::Below;
    let n = Ground::None;
    let specs: Vec<Spec> = match setup.dims {
        Dims::One => vec![
            spec("z [m]", |s: &Sample| s.s.z, z, false),
            spec("z near the ground [m]", |s: &Sample| s.s.z, z, true),
            spec("vz [m/s]", |s: &Sample| s.s.vz, n, false),
            spec("vz near the end [m/s]", |s: &Sample| s.s.vz, n, true),
            spec("thrust Tz [kN]", |s: &Sample| 1e-3 * s.f[1], n, false),
            spec("mass [kg]", |s: &Sample| s.s.m, n, false),
        ],
        Dims::Two => vec![
            spec("x [m]", |s: &Sample| s.s.x, n, false),
            spec("z [m]", |s: &Sample| s.s.z, z, false),
            spec("x near the pad [m]", |s: &Sample| s.s.x, n, true),
            spec("z near the ground [m]", |s: &Sample| s.s.z, z, true),
            spec("vx [m/s]", |s: &Sample| s.s.vx, n, false),
            spec("vz [m/s]", |s: &Sample| s.s.vz, n, false),
            spec("vx near the end [m/s]", |s: &Sample| s.s.vx, n, true),
            spec("vz near the end [m/s]", |s: &Sample| s.s.vz, n, true),
            spec("thrust Tx [kN]", |s: &Sample| 1e-3 * s.f[0], n, false),
            spec("thrust Tz [kN]", |s: &Sample| 1e-3 * s.f[1], n, false),
            spec("thrust |T| [kN]", |s: &Sample| 1e-3 * s.f[0].hypot(s.f[1]), n, false),
            spec(
                "thrust angle α [deg]",
                |s: &Sample| s.f[1].atan2(s.f[0]).to_degrees(),
                n,
                false,
            ),
            spec("mass [kg]", |s: &Sample| s.s.m, n, false),
        ],
    };
    let rows = specs.len().div_ceil(2);
    let root = SVGBackend::new(file, (1400, 240 * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(file, e))?;
    let root = root
        .titled(
            match setup.dims {
                Dims::One => "Minimum Principle 1-D: states and thrust over time",
                Dims::Two => "Minimum Principle 2-D: states and thrust over time",
            },
            ("sans-serif", 22),
        )
        .map_err(|e| fail(file, e))?;
    let panels = root.split_evenly((rows, 2));
    let all = || flights.iter().flat_map(|f| f.samples.iter());
    let tr = range(all().map(|s| s.t));
    for (k, (area, s)) in panels.iter().zip(&specs).enumerate() {
        let yr = if s.zoomed {
            let w = zoom(flights, s.get);
            (-w, w)
        } else {
            range(all().map(s.get))
        };
        let panel = Panel {
            caption: "",
            x_desc: "t [s]",
            y_desc: s.y_desc,
            xr: tr,
            yr,
            ground: s.ground,
            legend: k == 1,
        };
        draw(area, file, &panel, &curves(flights, |x| x.t, s.get))?;
    }
    root.present().map_err(|e| fail(file, e))
}

/// Writes `path.svg` and `states.svg` under `dir`.
pub fn write(setup: &Setup, flights: &[Flight], dir: &Path) -> Result<(), Failure> {
    path(setup, flights, &dir.join("path.svg"))?;
    states(setup, flights, &dir.join("states.svg"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside_and_splits_runs() {
        // A zig-zag leaving the box [0, 10] × [−1, 1] once.
        let pts = [(0.0, 0.0), (2.0, 0.5), (4.0, 3.0), (6.0, 3.0), (8.0, 0.0), (10.0, 0.0)];
        let runs = clip(&pts, (0.0, 10.0), (-1.0, 1.0));
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0][0], (0.0, 0.0));
        let end = runs[0][runs[0].len() - 1];
        assert!((end.1 - 1.0).abs() < 1e-12 && (end.0 - 2.4).abs() < 1e-12);
        assert!((runs[1][0].1 - 1.0).abs() < 1e-12 && (runs[1][0].0 - 22.0 / 3.0).abs() < 1e-12);
        assert_eq!(runs[1][runs[1].len() - 1], (10.0, 0.0));
    }
}
