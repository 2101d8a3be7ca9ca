//! Two laws over a rig set: law A's ISE against law B's, one point per rig and seed, both axes
//! from 0 on one scale with the diagonal drawn, so the points below it are the rigs A wins.

use crate::PlotError;
use crate::font::FAMILY;
use crate::output;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// What to draw: (ISE of A, ISE of B) per case, each positive.
pub struct PairPlot<'a> {
    pub title: &'a str,
    /// Axis names: A on the vertical, B on the horizontal.
    pub a: &'a str,
    pub b: &'a str,
    pub points: &'a [(f64, f64)],
    pub out: &'a Path,
}

/// Draws the pair's points into `p.out` (PNG or SVG by its extension).
pub fn plot_pair(p: &PairPlot<'_>) -> Result<(), PlotError> {
    output::check_output(p.out)?;
    let points: Vec<(f64, f64)> = p
        .points
        .iter()
        .copied()
        .filter(|(a, b)| *a > 0.0 && *b > 0.0 && a.is_finite() && b.is_finite())
        .collect();
    if points.is_empty() {
        return Err(PlotError::Input(format!(
            "{}: no rig where both laws' runs completed, nothing to draw",
            p.title
        )));
    }
    output::write(
        p.out,
        (800, 800),
        |r| draw(&r, p, &points),
        |r| draw(&r, p, &points),
    )
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &PairPlot<'_>,
    points: &[(f64, f64)],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (head, body) = root.split_vertically(30);
    head.titled(p.title, (FAMILY, 17)).map_err(e)?;
    // One range for both axes, so the diagonal is the square's.
    let hi = points.iter().map(|q| q.0.max(q.1)).fold(0.0, f64::max) * 1.05;
    let mut chart = ChartBuilder::on(&body)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..hi, 0.0..hi)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_desc(format!("ISE of {} [cm²·sample]", p.b))
        .y_desc(format!("ISE of {} [cm²·sample]", p.a))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 0.0), (hi, hi)],
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(e)?;
    chart
        .draw_series(
            points
                .iter()
                .map(|&(a, b)| Circle::new((b, a), 3, RGBColor(31, 119, 180).filled())),
        )
        .map_err(e)?;
    root.present().map_err(e)
}
