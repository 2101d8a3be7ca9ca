//! Plots of runs and sweeps as PNG or SVG, drawn in Rust with plotters (no Python).
//!
//! - [`plot_runs`]: one or more run CSVs (the schema of `ballplate_lab::trace::CSV_HEADER`) in
//!   the layout of the paper's figures — x and y against the set-point on top, the servo-arm
//!   angles ϕ and θ commanded and actual below, stalls shaded and panel dropouts marked; one
//!   column per run.
//! - [`plot_sweep`]: a sweep table (`ballplate sweep`'s `sweep.csv`) as one metric against one
//!   grid key (mean ± spread over seeds, or one line per seed) or against two (a heat map).
//! - [`plot_series`]: scalar series against time, one panel each (the high-rate series of a
//!   recording, read by the caller).
//! - [`plot_pair`]: two laws over a rig set (`ballplate compare`), one law's ISE against the
//!   other's per rig, the diagonal drawn; [`plot_comparison`] draws every pair of a comparison.
//!
//! Text is drawn with the DejaVu Sans font compiled into this crate (`fonts/`, Bitstream Vera
//! licence), so plots come out the same on a machine without system fonts. No other crate of
//! the twin depends on this one.

mod compare_plot;
mod font;
mod output;
mod pair_plot;
mod run_plot;
mod series_plot;
mod sweep_plot;
mod table;

pub use compare_plot::plot_comparison;
pub use pair_plot::{PairPlot, plot_pair};
pub use run_plot::plot_runs;
pub use series_plot::{Series, plot_series};
pub use sweep_plot::{SweepPlot, plot_sweep};

/// A plot that could not be drawn, in one line naming the file and what was expected. Every
/// such error is bad input (exit 2) except [`PlotError::Write`].
#[derive(Clone, Debug, PartialEq)]
pub enum PlotError {
    /// A missing or unreadable input, a CSV of another schema, an unknown key or metric, a bad
    /// output name.
    Input(String),
    /// The picture could not be drawn or written.
    Write(String),
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlotError::Input(m) | PlotError::Write(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for PlotError {}
