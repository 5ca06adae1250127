//! Plots of a flight (SVG, plotters): the path with thrust vectors, as in
//! the thesis's figures 5.2–5.8, and states and thrust over time.

use std::path::Path;

use firmware::guidance::Phase;
use plotters::prelude::*;

use super::Run;
use super::record::Sample;
use crate::Failure;

/// A drawing error, naming the file.
pub(super) fn fail(what: &Path, e: impl std::fmt::Display) -> Failure {
    Failure::Failed(format!("cannot draw `{}`: {e}", what.display()))
}

fn phase_color(p: Phase) -> RGBColor {
    match p {
        Phase::Launch => RGBColor(31, 119, 180),
        Phase::Coast => RGBColor(127, 127, 127),
        Phase::Landing => RGBColor(44, 160, 44),
    }
}

/// The finite values' range with 5 % margins (a unit range around a
/// constant, [0, 1] without finite values).
pub(super) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Consecutive runs of samples with the same phase (sharing their end
/// points, so the line is continuous).
fn by_phase(samples: &[Sample]) -> Vec<(Phase, Vec<&Sample>)> {
    let mut out: Vec<(Phase, Vec<&Sample>)> = Vec::new();
    for s in samples {
        match out.last_mut() {
            Some((p, v)) if *p == s.phase => v.push(s),
            _ => {
                let mut v = Vec::new();
                if let Some(l) = out.last().and_then(|(_, prev)| prev.last()) {
                    v.push(*l);
                }
                v.push(s);
                out.push((s.phase, v));
            }
        }
    }
    out
}

/// `path.svg`: z against x, coloured by phase, with thrust vectors.
fn path(run: &Run, file: &Path) -> Result<(), Failure> {
    let samples = &run.log.samples;
    let (w, h) = (1000u32, 900u32);
    let (mut x0, mut x1) = range(samples.iter().map(|s| s.state.x).chain([0.0]));
    let (mut z0, mut z1) = range(samples.iter().map(|s| s.state.z).chain([0.0]));
    // Equal scales on both axes, so the thrust vectors point where they do.
    let (pw, ph) = (f64::from(w - 110), f64::from(h - 110));
    let scale = ((x1 - x0) / pw).max((z1 - z0) / ph);
    let (cx, cz) = ((x0 + x1) / 2.0, (z0 + z1) / 2.0);
    (x0, x1) = (cx - scale * pw / 2.0, cx + scale * pw / 2.0);
    (z0, z1) = (cz - scale * ph / 2.0, cz + scale * ph / 2.0);
    let root = SVGBackend::new(file, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(file, e))?;
    let title = format!(
        "Case {} — {} ({}, {} horizon)",
        run.case.id.to_uppercase(),
        run.case.title,
        run.solver.name(),
        run.policy.name()
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(|e| fail(file, e))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("z [m]")
        .draw()
        .map_err(|e| fail(file, e))?;
    for (phase, seg) in by_phase(samples) {
        let color = phase_color(phase);
        chart
            .draw_series(LineSeries::new(
                seg.iter().map(|s| (s.state.x, s.state.z)),
                color.stroke_width(2),
            ))
            .map_err(|e| fail(file, e))?
            .label(phase.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    // Thrust vectors about every 2 % of the flight, the largest 6 % of the
    // plot's width long.
    let t_max = samples.last().map_or(1.0, |s| s.t);
    let f_max = samples
        .iter()
        .map(|s| s.thrust[0].hypot(s.thrust[1]))
        .fold(0.0, f64::max)
        .max(1.0);
    let len = 0.06 * (x1 - x0) / f_max;
    let mut next = 0.0;
    let red = RGBColor(214, 39, 40);
    let mut arrows = Vec::new();
    for s in samples {
        if s.t >= next {
            next = s.t + 0.02 * t_max;
            if s.thrust[0].hypot(s.thrust[1]) > 0.0 {
                let (x, z) = (s.state.x, s.state.z);
                arrows.push(vec![(x, z), (x + len * s.thrust[0], z + len * s.thrust[1])]);
            }
        }
    }
    chart
        .draw_series(arrows.into_iter().map(|p| PathElement::new(p, red.stroke_width(1))))
        .map_err(|e| fail(file, e))?
        .label("thrust")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));
    pad_legend_present(&mut chart, &root, file)
}

/// The end of a path plot: the pad (a black dot at the origin), the legend
/// in the upper right, and the file written.
pub(super) fn pad_legend_present<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    root: &DrawingArea<DB, plotters::coord::Shift>,
    file: &Path,
) -> Result<(), Failure> {
    chart
        .draw_series([Circle::new((0.0, 0.0), 6, BLACK.filled())])
        .map_err(|e| fail(file, e))?
        .label("pad")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(file, e))?;
    root.present().map_err(|e| fail(file, e))
}

/// `states.svg`: x, z, vx, vz, mass and thrust against time.
fn states(run: &Run, file: &Path) -> Result<(), Failure> {
    let samples = &run.log.samples;
    let root = SVGBackend::new(file, (1200, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(file, e))?;
    let panels = root.split_evenly((3, 2));
    type Get = fn(&Sample) -> f64;
    let series: [(&str, Get); 6] = [
        ("x [m]", |s| s.state.x),
        ("z [m]", |s| s.state.z),
        ("vx [m/s]", |s| s.state.vx),
        ("vz [m/s]", |s| s.state.vz),
        ("mass [kg]", |s| s.state.m),
        ("thrust [kN]", |s| 1e-3 * s.thrust[0].hypot(s.thrust[1])),
    ];
    let (t0, t1) = range(samples.iter().map(|s| s.t));
    for (area, (label, get)) in panels.iter().zip(series) {
        let (y0, y1) = range(samples.iter().map(get));
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| fail(file, e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(label)
            .draw()
            .map_err(|e| fail(file, e))?;
        for (phase, seg) in by_phase(samples) {
            chart
                .draw_series(LineSeries::new(
                    seg.iter().map(|s| (s.t, get(s))),
                    phase_color(phase).stroke_width(2),
                ))
                .map_err(|e| fail(file, e))?;
        }
    }
    root.present().map_err(|e| fail(file, e))
}

/// Writes `path.svg` and `states.svg` under `dir`.
pub fn flight(run: &Run, dir: &Path) -> Result<(), Failure> {
    path(run, &dir.join("path.svg"))?;
    states(run, &dir.join("states.svg"))
}
