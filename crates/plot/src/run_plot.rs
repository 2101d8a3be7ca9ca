//! Runs in the layout of the paper's figures (Figures 3-5, 7-12): per run one column with
//! x and y against the set-point on top and the servo-arm angles ϕ and θ, commanded and
//! actual, below. Stalls are shaded red, periods with panel dropouts marked by ticks on the
//! time axis of the position panels.

use crate::PlotError;
use crate::font::FAMILY;
use crate::output;
use crate::table::Table;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

const SCHEMA: &str =
    "a run CSV (ballplate run --csv, the header of ballplate_lab::trace::CSV_HEADER)";

/// One run CSV's series, positions in mm and angles in degrees.
struct Run {
    name: String,
    t: Vec<f64>,
    /// [set-point, true, panel filtered] for x and y.
    pos: [[Vec<f64>; 3]; 2],
    /// [commanded, actual] for ϕ and θ.
    arm: [[Vec<f64>; 2]; 2],
    stalled: Vec<bool>,
    dropouts: Vec<bool>,
}

fn load(path: &Path) -> Result<Run, PlotError> {
    let table = Table::read(path)?;
    let col =
        |name: &str| -> Result<Vec<f64>, PlotError> { table.numbers(table.require(name, SCHEMA)?) };
    let positive = |name: &str| -> Result<Vec<bool>, PlotError> {
        Ok(col(name)?.into_iter().map(|v| v > 0.0).collect())
    };
    let run = Run {
        name: path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
        t: col("t_s")?,
        pos: [
            [col("x_sp_mm")?, col("x_true_mm")?, col("x_filtered_mm")?],
            [col("y_sp_mm")?, col("y_true_mm")?, col("y_filtered_mm")?],
        ],
        arm: [
            [col("u1_cmd_deg")?, col("u1_actual_deg")?],
            [col("u2_cmd_deg")?, col("u2_actual_deg")?],
        ],
        stalled: positive("stalled")?,
        dropouts: positive("dropouts")?,
    };
    if run.t.len() < 2 {
        return Err(PlotError::Input(format!(
            "{}: {} rows, need at least 2 to draw a run",
            path.display(),
            run.t.len()
        )));
    }
    Ok(run)
}

/// Draws the runs in `csvs` side by side into `out` (PNG or SVG by extension).
pub fn plot_runs(csvs: &[&Path], out: &Path) -> Result<(), PlotError> {
    output::check_output(out)?;
    if csvs.is_empty() {
        return Err(PlotError::Input("plot: no CSV file given".into()));
    }
    let runs = csvs
        .iter()
        .map(|p| load(p))
        .collect::<Result<Vec<_>, _>>()?;
    let size = (560 * runs.len() as u32, 820);
    output::write(out, size, |r| draw(&r, &runs), |r| draw(&r, &runs))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, runs: &[Run]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let columns = root.split_evenly((1, runs.len()));
    for (run, column) in runs.iter().zip(&columns) {
        let (title, body) = column.split_vertically(28);
        title
            .titled(&run.name, (FAMILY, 18))
            .map_err(|e| e.to_string())?;
        let panels = body.split_evenly((4, 1));
        for axis in 0..2 {
            position_panel(&panels[axis], run, axis).map_err(|e| e.to_string())?;
            arm_panel(&panels[2 + axis], run, axis, axis == 1).map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// Line segments of (t, v) between missing values, so a gap stays a gap.
fn segments(t: &[f64], v: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for (&t, &v) in t.iter().zip(v) {
        if v.is_finite() {
            if let Some(s) = out.last_mut() {
                s.push((t, v));
            }
        } else if out.last().is_some_and(|s| !s.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// The range of the finite values of `series`, padded by 8 % (and at least ±1).
fn value_range<'a>(series: impl IntoIterator<Item = &'a Vec<f64>>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in series.into_iter().flatten().filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.08).max(1.0);
    lo - pad..hi + pad
}

/// Time intervals where `flag` holds, each as [start, end) of the rows' times.
fn intervals(t: &[f64], flag: &[bool]) -> Vec<(f64, f64)> {
    let dt = t.get(1).zip(t.first()).map_or(0.05, |(b, a)| b - a);
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (i, _) in flag.iter().enumerate().filter(|(_, f)| **f) {
        match out.last_mut() {
            Some(last) if (last.1 - t[i]).abs() < dt * 0.5 => last.1 = t[i] + dt,
            _ => out.push((t[i], t[i] + dt)),
        }
    }
    out
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn position_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &Run,
    axis: usize,
) -> DrawResult<DB> {
    let name = ["x", "y"][axis];
    let [sp, truth, filtered] = &run.pos[axis];
    let t_range = run.t[0]..run.t[run.t.len() - 1];
    let y_range = value_range([sp, truth, filtered]);
    let mut chart = ChartBuilder::on(area)
        .margin(6)
        .x_label_area_size(22)
        .y_label_area_size(48)
        .build_cartesian_2d(t_range, y_range.clone())?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .y_desc(format!("{name}_ball [mm]"))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()?;
    let stall_fill = RED.mix(0.13).filled();
    let stalls = intervals(&run.t, &run.stalled);
    if !stalls.is_empty() {
        chart
            .draw_series(
                stalls.iter().map(|&(a, b)| {
                    Rectangle::new([(a, y_range.start), (b, y_range.end)], stall_fill)
                }),
            )?
            .label("stall")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], stall_fill));
    }
    // The filtered panel reading first, so the true position stays visible on top.
    let lines: [(&Vec<f64>, RGBColor, &str); 2] = [
        (filtered, RGBColor(255, 127, 14), "panel, filtered"),
        (truth, RGBColor(31, 119, 180), "true"),
    ];
    labelled_lines(&mut chart, &run.t, lines)?;
    for (i, seg) in segments(&run.t, sp).into_iter().enumerate() {
        let drawn = chart.draw_series(DashedLineSeries::new(seg, 6, 4, BLACK.stroke_width(1)))?;
        if i == 0 {
            drawn.label("set-point").legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1))
            });
        }
    }
    // Dropouts: a short purple tick at the bottom for every period with one or more.
    let tick = (y_range.end - y_range.start) * 0.04;
    let base = y_range.start;
    let marks: Vec<f64> = run
        .t
        .iter()
        .zip(&run.dropouts)
        .filter(|(_, d)| **d)
        .map(|(t, _)| *t)
        .collect();
    if !marks.is_empty() {
        let purple = RGBColor(148, 0, 211);
        chart
            .draw_series(marks.into_iter().map(|t| {
                PathElement::new(vec![(t, base), (t, base + tick)], purple.stroke_width(1))
            }))?
            .label("panel dropout")
            .legend(move |(x, y)| PathElement::new(vec![(x + 9, y - 5), (x + 9, y + 5)], purple));
    }
    // One legend per column and kind of panel: the y panel's would say the same again.
    if axis == 0 {
        legend(&mut chart)
    } else {
        Ok(())
    }
}

fn arm_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &Run,
    axis: usize,
    last: bool,
) -> DrawResult<DB> {
    let name = ["ϕ", "θ"][axis];
    let [cmd, actual] = &run.arm[axis];
    let t_range = run.t[0]..run.t[run.t.len() - 1];
    let mut chart = ChartBuilder::on(area)
        .margin(6)
        .x_label_area_size(if last { 36 } else { 22 })
        .y_label_area_size(48)
        .build_cartesian_2d(t_range, value_range([cmd, actual]))?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(WHITE.mix(0.0))
        .y_desc(format!("{name} [°]"))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13));
    if last {
        mesh.x_desc("t [s]");
    }
    mesh.draw()?;
    let lines: [(&Vec<f64>, RGBColor, &str); 2] = [
        (cmd, RGBColor(31, 119, 180), "commanded"),
        (actual, RGBColor(214, 39, 40), "servo"),
    ];
    labelled_lines(&mut chart, &run.t, lines)?;
    if axis == 0 {
        legend(&mut chart)
    } else {
        Ok(())
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Each series against `t` as a solid line (gaps where a value is missing), named once in the
/// legend.
fn labelled_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    t: &[f64],
    lines: [(&Vec<f64>, RGBColor, &str); 2],
) -> DrawResult<DB> {
    for (v, color, label) in lines {
        for (i, seg) in segments(t, v).into_iter().enumerate() {
            let drawn = chart.draw_series(LineSeries::new(seg, color.stroke_width(1)))?;
            if i == 0 {
                drawn.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
    }
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FAMILY, 11))
        .draw()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_value_splits_a_line() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [1.0, f64::NAN, 2.0, 3.0, f64::NAN];
        assert_eq!(
            segments(&t, &v),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
    }

    #[test]
    fn adjacent_stalled_periods_make_one_interval() {
        let t = [0.0, 0.05, 0.1, 0.15, 0.2];
        let f = [false, true, true, false, true];
        let iv = intervals(&t, &f);
        assert_eq!(iv.len(), 2);
        assert!((iv[0].0 - 0.05).abs() < 1e-12 && (iv[0].1 - 0.15).abs() < 1e-12);
    }
}
