//! Predictions for scenes not run on the rig (`[[prediction]]`): each such scene runs on every
//! plausible plant of the intervals (the fit and the accepted profile values,
//! [`super::interval::Assessment::plausible`]), each on the intervals' K seeds, and the report
//! gives per metric what those runs span — the range of a number, the share of runs on which a
//! flag holds — as it does for a held-out target. A rig owner reads it as "what this
//! calibration says the rig will do, and how sure it is".

use super::file::{Calibration, PredictionScene, fit_overrides};
use super::interval::{self, Prediction};
use super::metric::Measured;
use ballplate_lab::overrides;
use ballplate_lab::runner;
use rayon::prelude::*;
use serde::Serialize;

/// One metric of one predicted scene.
#[derive(Clone, Debug, Serialize)]
pub struct ScenePrediction {
    /// The scene file, as the calibration file resolves it.
    pub scene: String,
    /// The scene's controller.
    pub controller: String,
    /// The metric's name.
    pub metric: String,
    /// What the plausible runs give.
    pub predicted: Prediction,
}

/// Runs every `[[prediction]]` scene of `cal` on the `plausible` plants, each on the intervals'
/// seeds, and measures its metrics.
pub fn predict(cal: &Calibration, plausible: &[Vec<f64>]) -> Result<Vec<ScenePrediction>, String> {
    let k = interval::seeds(cal);
    let mut out = Vec::new();
    for p in &cal.predictions {
        let runs: Vec<(String, ballplate_lab::metrics::Metrics)> = plausible
            .par_iter()
            .flat_map(|x| (0..k).into_par_iter().map(move |q| (x, q)))
            .map(|(x, q)| run(cal, p, x, q))
            .collect::<Result<_, _>>()?;
        let controller = runs.first().map(|(c, _)| c.clone()).unwrap_or_default();
        for (name, metric) in &p.metrics {
            let measured: Vec<Measured> = runs.iter().map(|(_, m)| metric.measure(m)).collect();
            out.push(ScenePrediction {
                scene: p.source.path.display().to_string(),
                controller: controller.clone(),
                metric: name.clone(),
                predicted: Prediction::of(&measured, None),
            });
        }
    }
    Ok(out)
}

/// Scene `p` on the plant `x`, on its seed + `q`: the controller's name and the metrics.
fn run(
    cal: &Calibration,
    p: &PredictionScene,
    x: &[f64],
    q: usize,
) -> Result<(String, ballplate_lab::metrics::Metrics), String> {
    let mut o = cal.base.clone();
    o.extend(fit_overrides(&cal.fit, x));
    let s = &p.source;
    let scene = overrides::parse_scene(&s.text, &s.path, &o).map_err(|e| e.0)?;
    let r = runner::run(&scene, Some(scene.seed.wrapping_add(q as u64)))
        .map_err(|e| format!("{}: {e}", scene.name))?;
    Ok((r.controller, r.metrics))
}
