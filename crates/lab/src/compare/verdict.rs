//! The verdict of one law against another over the rig set. The unit is a case, one rig with
//! one seed, weighing its rig's share over the seeds. On a case A beats B when A's run
//! completes with a lower ISE (x + y) than B's, or completes where B's does not. The margin is
//! ISE_A / ISE_B − 1 on the cases where both complete (below 0: A better). Reported: the
//! weighted share of cases A wins, with Wilson's 90 % interval on Kish's effective number of
//! cases; the margin's weighted median and 5-95 % range; the worst case for A (largest margin;
//! A failing where B completes is worse than any margin); the share A wins within each model;
//! and Spearman's ρ of every drawn key with the margin, ranked by its size (which parameter
//! best predicts where the verdict flips).

use super::rig_set::Rig;
use super::row::Row;
use super::stats::{Z_90, effective_n, spearman, weighted_quantile, wilson};
use serde::Serialize;
use std::collections::BTreeSet;

/// One case of a pair.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Case {
    /// The rig's position.
    pub rig: usize,
    /// The seed.
    pub seed: u64,
    /// The case's weight (the rig's over the seeds).
    pub weight: f64,
    /// A's run beat B's.
    pub a_beats: bool,
    /// B's run beat A's (neither: a tie, or both failed).
    pub b_beats: bool,
    /// ISE_A / ISE_B − 1 (`None` unless both runs completed).
    pub margin: Option<f64>,
}

/// The worst case for A against B.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Worst {
    /// The rig's position.
    pub rig: usize,
    /// The rig's model.
    pub model: String,
    /// The rig's draw.
    pub draw: usize,
    /// The seed.
    pub seed: u64,
    /// ISE_A / ISE_B − 1 (`None`: A did not complete and B did).
    pub margin: Option<f64>,
    /// A's run.
    pub a: Row,
    /// B's run.
    pub b: Row,
}

/// How well one drawn key predicts the margin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The drawn key.
    pub key: String,
    /// Spearman's ρ of the key's value and the margin (`None`: too few cases, or no spread).
    pub rho: Option<f64>,
    /// Cases it is over (those of the models that draw the key, both runs completed).
    pub cases: usize,
}

/// A's wins within one model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelShare {
    /// The model.
    pub model: String,
    /// The model's share of the set.
    pub weight: f64,
    /// The weighted share of the model's cases A wins.
    pub a_beats: f64,
}

/// Law A against law B.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairVerdict {
    /// A's position among the laws.
    pub a: usize,
    /// B's position among the laws.
    pub b: usize,
    /// The weighted share of cases A wins.
    pub a_beats: f64,
    /// Wilson's 90 % interval of that share, on the effective number of cases.
    pub a_beats_interval: [f64; 2],
    /// The weighted share of cases B wins (the rest are ties or both failing).
    pub b_beats: f64,
    /// Kish's effective number of cases.
    pub effective_cases: f64,
    /// The margin's weighted median.
    pub margin_median: Option<f64>,
    /// The margin's weighted 5 % and 95 % quantiles.
    pub margin_range: [Option<f64>; 2],
    /// The worst case for A.
    pub worst: Option<Worst>,
    /// A's wins within each model.
    pub by_model: Vec<ModelShare>,
    /// The drawn keys by how well they predict the margin, strongest first.
    pub sensitivity: Vec<Sensitivity>,
    /// Every case, rig-major.
    pub cases: Vec<Case>,
}

/// A's worst cases first: failing where B completes, then by margin, then the earliest.
fn badness(c: &Case, a: &Row, b: &Row) -> Option<f64> {
    match (a.completed(), b.completed()) {
        (false, true) => Some(f64::INFINITY),
        (true, true) => c.margin,
        _ => None,
    }
}

/// The verdict of law `a` against law `b`; `run(law, rig, seed position)` is that run's row.
pub fn verdict<'r>(
    a: usize,
    b: usize,
    rigs: &[Rig],
    seeds: &[u64],
    run: impl Fn(usize, usize, usize) -> &'r Row,
) -> PairVerdict {
    let mut cases = Vec::new();
    let mut worst: Option<(f64, Worst)> = None;
    for (r, rig) in rigs.iter().enumerate() {
        for (s, &seed) in seeds.iter().enumerate() {
            let (ra, rb) = (run(a, r, s), run(b, r, s));
            let margin = match (ra.ise_sum(), rb.ise_sum()) {
                (Some(x), Some(y)) if y > 0.0 => Some(x / y - 1.0),
                (Some(x), Some(y)) if x == y => Some(0.0),
                _ => None,
            };
            let beats = |x: Option<f64>, y: Option<f64>| match (x, y) {
                (Some(x), Some(y)) => x < y,
                (Some(_), None) => true,
                _ => false,
            };
            let case = Case {
                rig: r,
                seed,
                weight: rig.weight / seeds.len() as f64,
                a_beats: beats(ra.ise_sum(), rb.ise_sum()),
                b_beats: beats(rb.ise_sum(), ra.ise_sum()),
                margin,
            };
            if let Some(bad) = badness(&case, ra, rb)
                && worst.as_ref().is_none_or(|(w, _)| bad > *w)
            {
                worst = Some((
                    bad,
                    Worst {
                        rig: r,
                        model: rig.model_name.clone(),
                        draw: rig.draw,
                        seed,
                        margin,
                        a: ra.clone(),
                        b: rb.clone(),
                    },
                ));
            }
            cases.push(case);
        }
    }
    let share = |f: &dyn Fn(&Case) -> bool, of: &dyn Fn(&Case) -> bool| {
        // From +0: an empty sum of floats is -0.
        let total: f64 = 0.0
            + cases
                .iter()
                .filter(|c| of(c))
                .map(|c| c.weight)
                .sum::<f64>();
        let won: f64 = 0.0
            + cases
                .iter()
                .filter(|c| of(c) && f(c))
                .map(|c| c.weight)
                .sum::<f64>();
        if total > 0.0 { won / total } else { 0.0 }
    };
    let a_beats = share(&|c| c.a_beats, &|_| true);
    let b_beats = share(&|c| c.b_beats, &|_| true);
    let weights: Vec<f64> = cases.iter().map(|c| c.weight).collect();
    let n = effective_n(&weights);
    let margins: Vec<(f64, f64)> = cases
        .iter()
        .filter_map(|c| c.margin.map(|m| (m, c.weight)))
        .collect();
    let mut models: Vec<(usize, &str)> = rigs
        .iter()
        .map(|r| (r.model, r.model_name.as_str()))
        .collect();
    models.dedup();
    let by_model = models
        .iter()
        .map(|&(m, name)| ModelShare {
            model: name.to_string(),
            weight: rigs.iter().filter(|r| r.model == m).map(|r| r.weight).sum(),
            a_beats: share(&|c| c.a_beats, &|c| rigs[c.rig].model == m),
        })
        .collect();
    let keys: BTreeSet<&String> = rigs.iter().flat_map(|r| r.values.keys()).collect();
    let mut sensitivity: Vec<Sensitivity> = keys
        .into_iter()
        .map(|k| {
            let (v, m): (Vec<f64>, Vec<f64>) = cases
                .iter()
                .filter_map(|c| Some((*rigs[c.rig].values.get(k)?, c.margin?)))
                .unzip();
            Sensitivity {
                key: k.clone(),
                rho: spearman(&v, &m),
                cases: v.len(),
            }
        })
        .collect();
    sensitivity.sort_by(|x, y| {
        let size = |s: &Sensitivity| s.rho.map_or(-1.0, f64::abs);
        size(y).total_cmp(&size(x))
    });
    PairVerdict {
        a,
        b,
        a_beats,
        a_beats_interval: wilson(a_beats, n, Z_90),
        b_beats,
        effective_cases: n,
        margin_median: weighted_quantile(&margins, 0.5),
        margin_range: [
            weighted_quantile(&margins, 0.05),
            weighted_quantile(&margins, 0.95),
        ],
        worst: worst.map(|w| w.1),
        by_model,
        sensitivity,
        cases,
    }
}
