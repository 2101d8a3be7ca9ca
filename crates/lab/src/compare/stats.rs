//! The few statistics a verdict needs, over weighted cases: the weighted share's interval
//! (Wilson's score interval on Kish's effective sample size) and weighted quantiles; Spearman's
//! rank correlation is the replay's (`crate::ranking`).

/// z of a two-sided 90 % interval (the level of the calibration's parameter intervals).
pub const Z_90: f64 = 1.644_853_626_951_472_2;

/// Kish's effective sample size of `weights`: (Σw)² / Σw², the number of equally weighted
/// cases that would carry as much information.
pub fn effective_n(weights: &[f64]) -> f64 {
    let sum: f64 = weights.iter().sum();
    let sq: f64 = weights.iter().map(|w| w * w).sum();
    if sq > 0.0 { sum * sum / sq } else { 0.0 }
}

/// Wilson's score interval of a share `p` seen on `n` (effective) cases at `z`; [0, 1] when
/// there are none.
pub fn wilson(p: f64, n: f64, z: f64) -> [f64; 2] {
    if n <= 0.0 {
        return [0.0, 1.0];
    }
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// The weighted `q`-quantile (0 ≤ q ≤ 1) of `(value, weight)` pairs: the smallest value whose
/// cumulative weight reaches q of the total. `None` without weight.
pub fn weighted_quantile(pairs: &[(f64, f64)], q: f64) -> Option<f64> {
    let mut sorted: Vec<(f64, f64)> = pairs.iter().copied().filter(|p| p.1 > 0.0).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = sorted.iter().map(|p| p.1).sum();
    if total <= 0.0 {
        return None;
    }
    let mut cum = 0.0;
    for (v, w) in &sorted {
        cum += w;
        // A relative tolerance: the sum of weights meeting q exactly must not miss by an ulp.
        if cum >= q * total * (1.0 - 1e-12) {
            return Some(*v);
        }
    }
    sorted.last().map(|p| p.0)
}

/// Spearman's ρ of `a` and `b` ([`crate::ranking::spearman`]); `None` with fewer than three
/// pairs or when either does not vary.
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    crate::ranking::spearman(a, b).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_the_closed_form() {
        // 8 of 10 at 95 %: 0.4902-0.9433 (Wilson 1927, as tabulated by Newcombe 1998).
        let [lo, hi] = wilson(0.8, 10.0, 1.959_963_985);
        assert!(
            (lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4,
            "{lo} {hi}"
        );
        assert_eq!(wilson(0.5, 0.0, Z_90), [0.0, 1.0]);
    }

    #[test]
    fn quantiles_follow_the_weights() {
        let pairs = [(3.0, 1.0), (1.0, 1.0), (2.0, 2.0)];
        assert_eq!(weighted_quantile(&pairs, 0.5), Some(2.0));
        assert_eq!(weighted_quantile(&pairs, 0.0), Some(1.0));
        assert_eq!(weighted_quantile(&pairs, 1.0), Some(3.0));
        assert_eq!(weighted_quantile(&[(1.0, 0.0)], 0.5), None);
        assert_eq!(effective_n(&[1.0, 1.0, 1.0, 1.0]), 4.0);
        assert_eq!(effective_n(&[1.0, 0.0]), 1.0);
    }
}
