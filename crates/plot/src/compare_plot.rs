//! Every picture of a finished comparison (`ballplate compare`, `ballplate.compare`): one per
//! pair of laws A < B, A's ISE against B's on every case both complete, named after the pair
//! as its worst rig's plant file is (`compare_A_vs_B.png` beside `worst_A_vs_B.toml`).

use crate::{PairPlot, PlotError, plot_pair};
use ballplate_lab::compare::Comparison;
use ballplate_lab::compare::write::worst_name;
use std::path::{Path, PathBuf};

/// Draws the comparison's pictures into `out`; returns the files written, in verdict order.
pub fn plot_comparison(c: &Comparison, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    for v in c.verdicts.iter().filter(|v| v.a < v.b) {
        let points: Vec<(f64, f64)> = v
            .cases
            .iter()
            .enumerate()
            .filter_map(|(i, case)| {
                let s = i % c.seeds.len();
                Some((
                    c.row(v.a, case.rig, s).ise_sum()?,
                    c.row(v.b, case.rig, s).ise_sum()?,
                ))
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        let name = worst_name(v)
            .replace("worst_", "compare_")
            .replace(".toml", ".png");
        let path = out.join(name);
        let (sa, sb) = (&c.laws[v.a].spec, &c.laws[v.b].spec);
        let title = format!("{sa} against {sb} over {} rigs", c.rigs.len());
        plot_pair(&PairPlot {
            title: &title,
            a: sa,
            b: sb,
            points: &points,
            out: &path,
        })?;
        files.push(path);
    }
    Ok(files)
}
