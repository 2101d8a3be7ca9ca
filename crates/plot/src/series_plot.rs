//! Scalar series against time, one panel each: how the high-rate series of a recording
//! (`physics/ball/height_mm`, `physics/normal_force`, …) are drawn, so a bounce of a few
//! milliseconds can be seen.

use crate::PlotError;
use crate::font::FAMILY;
use crate::output;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One named series of (t s, value) points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Draws each series in its own panel, stacked, time on a shared axis, into `out`.
pub fn plot_series(title: &str, series: &[Series], out: &Path) -> Result<(), PlotError> {
    output::check_output(out)?;
    if let Some(s) = series.iter().find(|s| s.points.is_empty()) {
        return Err(PlotError::Input(format!(
            "{title}: {} has no values",
            s.name
        )));
    }
    let size = (1000, 60 + 240 * series.len() as u32);
    output::write(
        out,
        size,
        |r| draw(&r, title, series),
        |r| draw(&r, title, series),
    )
}

/// The points split where a sample is missing (a time step more than 1.5 × the shortest),
/// so a gap in a recording (no panel touch) stays a gap instead of a straight line.
fn runs(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    let step = points
        .windows(2)
        .map(|w| w[1].0 - w[0].0)
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..points.len() {
        if points[i].0 - points[i - 1].0 > 1.5 * step {
            out.push(&points[start..i]);
            start = i;
        }
    }
    out.push(&points[start..]);
    out
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[Series],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (head, body) = root.split_vertically(30);
    head.titled(title, (FAMILY, 17)).map_err(e)?;
    let t0 = series
        .iter()
        .filter_map(|s| s.points.first())
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min);
    let t1 = series
        .iter()
        .filter_map(|s| s.points.last())
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max);
    for (s, area) in series.iter().zip(body.split_evenly((series.len(), 1))) {
        let lo = s.points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = s
            .points
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.06).max(1e-9);
        let mut chart = ChartBuilder::on(&area)
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), lo - pad..hi + pad)
            .map_err(e)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_desc("t [s]")
            .y_desc(&s.name)
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 13))
            .draw()
            .map_err(e)?;
        for run in runs(&s.points) {
            chart
                .draw_series(LineSeries::new(
                    run.iter().copied(),
                    RGBColor(31, 119, 180).stroke_width(1),
                ))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_sample_splits_the_line() {
        let p = [(0.0, 1.0), (0.001, 1.0), (0.004, 2.0), (0.005, 2.0)];
        let r = runs(&p);
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].len(), 2);
    }
}
