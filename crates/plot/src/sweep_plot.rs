//! A sweep table (`ballplate sweep`'s `sweep.csv`: `index`, the grid keys, `seed`, then `end`
//! and the metrics) as one metric against one grid key — the mean over seeds with a band of
//! ± one standard deviation, or one line per seed — or against two keys as a heat map of the
//! mean. Columns are read by name, so columns added later do not matter.

use crate::PlotError;
use crate::font::FAMILY;
use crate::output;
use crate::table::{Table, number};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const SCHEMA: &str = "a sweep table (ballplate sweep's sweep.csv, columns index, the grid keys, seed, then the metrics)";

/// What to draw from a sweep table.
pub struct SweepPlot<'a> {
    pub csv: &'a Path,
    /// The grid key on the horizontal axis.
    pub x: &'a str,
    /// A second grid key: a heat map instead of lines.
    pub y: Option<&'a str>,
    /// A metric column, or `ise` (ise_x + ise_y) or `settled` (1 when both axes settle, so
    /// its mean is the share of runs that settle).
    pub metric: &'a str,
    /// One line per seed instead of the mean ± spread.
    pub per_seed: bool,
    pub out: &'a Path,
}

/// Derived metrics, computed from the table's own columns.
const DERIVED: [&str; 2] = ["ise", "settled"];

#[derive(Clone)]
/// A column of grid values: numbers when every value is one, else names in order of first
/// appearance.
struct Axis {
    key: String,
    /// Distinct values, in order (numeric ascending or first appearance).
    labels: Vec<String>,
    numeric: Option<Vec<f64>>,
    /// Each row's index into `labels`.
    of_row: Vec<usize>,
}

impl Axis {
    fn new(table: &Table, col: usize) -> Axis {
        let raw: Vec<&str> = table.rows.iter().map(|r| r[col].as_str()).collect();
        let mut labels: Vec<String> = Vec::new();
        for v in &raw {
            if !labels.iter().any(|l| l == v) {
                labels.push((*v).to_owned());
            }
        }
        let nums: Option<Vec<f64>> = labels
            .iter()
            .map(|l| number(l).filter(|v| v.is_finite()))
            .collect();
        let numeric = nums.map(|mut n| {
            let mut order: Vec<usize> = (0..labels.len()).collect();
            order.sort_by(|&a, &b| n[a].total_cmp(&n[b]));
            labels = order.iter().map(|&i| labels[i].clone()).collect();
            n = order.iter().map(|&i| n[i]).collect();
            n
        });
        let of_row = raw
            .iter()
            .map(|v| labels.iter().position(|l| l == v).unwrap_or(0))
            .collect();
        Axis {
            key: table.header[col].clone(),
            labels,
            numeric,
            of_row,
        }
    }

    /// Where value `i` sits on the axis: its number, or its position for names.
    fn coord(&self, i: usize) -> f64 {
        self.numeric.as_ref().map_or(i as f64, |n| n[i])
    }
}

/// Draws the sweep plot `p`.
pub fn plot_sweep(p: &SweepPlot<'_>) -> Result<(), PlotError> {
    output::check_output(p.out)?;
    let table = Table::read(p.csv)?;
    let index = table.require("index", SCHEMA)?;
    let seed = table.require("seed", SCHEMA)?;
    let keys: Vec<usize> = (index + 1..seed).collect();
    let key_col = |k: &str| -> Result<usize, PlotError> {
        keys.iter()
            .copied()
            .find(|&c| table.header[c] == k)
            .ok_or_else(|| {
                let names: Vec<&str> = keys.iter().map(|&c| table.header[c].as_str()).collect();
                PlotError::Input(format!(
                    "{}: no grid key {k:?}; the sweep varies {}",
                    table.path,
                    if names.is_empty() {
                        "nothing".into()
                    } else {
                        names.join(", ")
                    }
                ))
            })
    };
    let x_col = key_col(p.x)?;
    let y_col = p.y.map(key_col).transpose()?;
    if y_col == Some(x_col) {
        return Err(PlotError::Input(format!(
            "{}: --x and --y are both {:?}; give two different grid keys",
            table.path, p.x
        )));
    }
    let values = metric(&table, seed, p.metric)?;
    if table.rows.is_empty() {
        return Err(PlotError::Input(format!("{}: no rows to plot", table.path)));
    }
    let x = Axis::new(&table, x_col);
    let seeds: Vec<String> = table.rows.iter().map(|r| r[seed].clone()).collect();
    match y_col {
        Some(yc) => {
            let y = Axis::new(&table, yc);
            let size = (
                (160 + 90 * x.labels.len() as u32).max(520),
                (140 + 60 * y.labels.len() as u32).max(360),
            );
            let title = format!("{} (mean over seeds and other keys)", p.metric);
            output::write(
                p.out,
                size,
                |r| heat_map(&r, &title, &x, &y, &values),
                |r| heat_map(&r, &title, &x, &y, &values),
            )
        }
        None => {
            // One series per combination of the other grid keys (and per seed if asked).
            let others: Vec<usize> = keys.iter().copied().filter(|&c| c != x_col).collect();
            let group_of: Vec<String> = table
                .rows
                .iter()
                .zip(&seeds)
                .map(|(r, s)| {
                    let mut parts: Vec<String> = others
                        .iter()
                        .map(|&c| format!("{}={}", short(&table.header[c]), r[c].trim_matches('"')))
                        .collect();
                    if p.per_seed {
                        parts.push(format!("seed {s}"));
                    }
                    parts.join(", ")
                })
                .collect();
            let series = lines(&x, &group_of, &values);
            let spread = !p.per_seed;
            output::write(
                p.out,
                (900, 560),
                |r| line_plot(&r, p.metric, &x, &series, spread),
                |r| line_plot(&r, p.metric, &x, &series, spread),
            )
        }
    }
}

/// The last part of a dotted key, for legends.
fn short(key: &str) -> &str {
    key.rsplit('.').next().unwrap_or(key)
}

/// The metric's value per row (NaN where a run has none).
fn metric(table: &Table, seed: usize, name: &str) -> Result<Vec<f64>, PlotError> {
    let col = |c: &str| table.require(c, SCHEMA).and_then(|i| table.numbers(i));
    match name {
        "ise" => Ok(col("ise_x")?
            .iter()
            .zip(col("ise_y")?)
            .map(|(a, b)| a + b)
            .collect()),
        "settled" => Ok(col("settling_x_avg_s")?
            .iter()
            .zip(col("settling_y_avg_s")?)
            .map(|(a, b)| f64::from(u8::from(a.is_finite() && b.is_finite())))
            .collect()),
        _ => match table.find(name).filter(|&c| c > seed) {
            Some(c) => table.numbers(c),
            None => {
                let mut names: Vec<&str> = table.header[seed + 1..]
                    .iter()
                    .map(String::as_str)
                    .filter(|h| *h != "end")
                    .collect();
                names.extend(DERIVED);
                Err(PlotError::Input(format!(
                    "{}: no metric {name:?}; expected one of {}",
                    table.path,
                    names.join(", ")
                )))
            }
        },
    }
}

/// One line of the plot: per x value the mean and standard deviation of its runs.
struct Line {
    label: String,
    points: Vec<(f64, f64, f64)>,
}

fn lines(x: &Axis, group_of: &[String], values: &[f64]) -> Vec<Line> {
    let mut groups: Vec<&String> = Vec::new();
    for g in group_of {
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    groups
        .into_iter()
        .map(|g| {
            let points = (0..x.labels.len())
                .filter_map(|xi| {
                    let v: Vec<f64> = (0..values.len())
                        .filter(|&r| &group_of[r] == g && x.of_row[r] == xi)
                        .map(|r| values[r])
                        .filter(|v| v.is_finite())
                        .collect();
                    let (mean, sd) = mean_sd(&v)?;
                    Some((x.coord(xi), mean, sd))
                })
                .collect();
            Line {
                label: g.clone(),
                points,
            }
        })
        .collect()
}

/// Mean and (population) standard deviation; `None` for no values.
fn mean_sd(v: &[f64]) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n;
    Some((mean, var.sqrt()))
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Axis range of an [`Axis`]: its numbers padded, or the names' positions ± ½.
fn axis_range(a: &Axis) -> std::ops::Range<f64> {
    match &a.numeric {
        Some(n) => {
            let (lo, hi) = (n[0], n[n.len() - 1]);
            let pad = if hi > lo { (hi - lo) * 0.04 } else { 0.5 };
            lo - pad..hi + pad
        }
        None => -0.5..a.labels.len() as f64 - 0.5,
    }
}

/// The tick text at `v`: the number, or the name when `v` is a name's position.
fn tick_label(a: &Axis, v: f64) -> String {
    if a.numeric.is_some() {
        return format!("{v}");
    }
    let i = v.round();
    if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < a.labels.len() {
        // A string grid value is written as TOML, in quotes: the name alone reads better.
        a.labels[i as usize].trim_matches('"').to_owned()
    } else {
        String::new()
    }
}

fn line_plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    metric: &str,
    x: &Axis,
    series: &[Line],
    spread: bool,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, m, s) in series.iter().flat_map(|l| &l.points) {
        lo = lo.min(m - s);
        hi = hi.max(m + s);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let title = if spread {
        format!("{metric} against {} (mean ± sd over seeds)", x.key)
    } else {
        format!("{metric} against {} (one line per seed)", x.key)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 17))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(axis_range(x), lo - pad..hi + pad)
        .map_err(e)?;
    let fmt = |v: &f64| tick_label(x, *v);
    chart
        .configure_mesh()
        .x_desc(&x.key)
        .y_desc(metric)
        .x_labels(if x.numeric.is_some() {
            10
        } else {
            x.labels.len() * 2 + 1
        })
        .x_label_formatter(&fmt)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()
        .map_err(e)?;
    for (i, line) in series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        if spread && line.points.iter().any(|p| p.2 > 0.0) {
            let mut band: Vec<(f64, f64)> = line.points.iter().map(|p| (p.0, p.1 + p.2)).collect();
            band.extend(line.points.iter().rev().map(|p| (p.0, p.1 - p.2)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    color.mix(0.18).filled(),
                )))
                .map_err(e)?;
        }
        let pts: Vec<(f64, f64)> = line.points.iter().map(|p| (p.0, p.1)).collect();
        let drawn = chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(e)?;
        if !line.label.is_empty() {
            drawn.label(line.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        }
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
            .map_err(e)?;
    }
    if series.iter().any(|l| !l.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FAMILY, 11))
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)
}

/// A perceptually ordered colour for `h` in [0, 1] (viridis, five stops, linear between).
fn viridis(h: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let h = if h.is_finite() {
        h.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = h * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let w = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * w).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Three significant digits, for cell texts.
fn short_number(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

fn heat_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x: &Axis,
    y: &Axis,
    values: &[f64],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (nx, ny) = (x.labels.len(), y.labels.len());
    let mut cells = vec![f64::NAN; nx * ny];
    for xi in 0..nx {
        for yi in 0..ny {
            let v: Vec<f64> = (0..values.len())
                .filter(|&r| x.of_row[r] == xi && y.of_row[r] == yi)
                .map(|r| values[r])
                .filter(|v| v.is_finite())
                .collect();
            cells[yi * nx + xi] = mean_sd(&v).map_or(f64::NAN, |m| m.0);
        }
    }
    let finite = cells.iter().copied().filter(|v| v.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
        .map_err(e)?;
    // Cells are evenly spaced whatever the values: label each by its value.
    let (xa, ya) = (
        Axis {
            numeric: None,
            ..x.clone()
        },
        Axis {
            numeric: None,
            ..y.clone()
        },
    );
    let fx = |v: &f64| tick_label(&xa, *v);
    let fy = |v: &f64| tick_label(&ya, *v);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&x.key)
        .y_desc(&y.key)
        .x_labels(nx * 2 + 1)
        .y_labels(ny * 2 + 1)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()
        .map_err(e)?;
    let span = if hi > lo { hi - lo } else { 1.0 };
    for xi in 0..nx {
        for yi in 0..ny {
            let v = cells[yi * nx + xi];
            let h = (v - lo) / span;
            let fill = if v.is_finite() {
                viridis(h)
            } else {
                RGBColor(230, 230, 230)
            };
            let (cx, cy) = (xi as f64, yi as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(cx - 0.5, cy - 0.5), (cx + 0.5, cy + 0.5)],
                    fill.filled(),
                )))
                .map_err(e)?;
            let ink = if h > 0.6 { BLACK } else { WHITE };
            let style = TextStyle::from((FAMILY, 13).into_font()).color(&ink).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            chart
                .draw_series(std::iter::once(Text::new(short_number(v), (cx, cy), style)))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_spread() {
        let (m, s) = mean_sd(&[1.0, 3.0]).unwrap();
        assert!((m - 2.0).abs() < 1e-12 && (s - 1.0).abs() < 1e-12);
        assert!(mean_sd(&[]).is_none());
    }

    #[test]
    fn the_colour_map_runs_from_dark_to_light() {
        let lum = |c: RGBColor| 0.3 * c.0 as f64 + 0.59 * c.1 as f64 + 0.11 * c.2 as f64;
        assert!(lum(viridis(0.0)) < lum(viridis(0.5)) && lum(viridis(0.5)) < lum(viridis(1.0)));
    }
}
