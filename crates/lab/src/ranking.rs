//! Spearman's rank correlation, the score of Table 3's ordering: does the twin rank the
//! controllers' ISE sums as the paper does? A ranking of values that all tie has no order, so
//! its correlation is undefined, and says so rather than print NaN.

/// Why a rank correlation cannot be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Undefined {
    /// Fewer than three pairs (or two lists of different lengths).
    TooFewPairs,
    /// Every value of one side ties (a rank variance of zero): there is no order to compare.
    AllTie,
}

impl Undefined {
    /// One phrase, for the replay's text and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Undefined::TooFewPairs => "fewer than three pairs",
            Undefined::AllTie => "all values tie",
        }
    }
}

/// Ranks with ties averaged, 1-based.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for k in i..=j {
            r[idx[k]] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of `a` and `b` (Pearson's on the ranks, ties averaged).
pub fn spearman(a: &[f64], b: &[f64]) -> Result<f64, Undefined> {
    if a.len() < 3 || a.len() != b.len() {
        return Err(Undefined::TooFewPairs);
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ra.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = rb.iter().map(|y| (y - mb).powi(2)).sum();
    if va == 0.0 || vb == 0.0 {
        return Err(Undefined::AllTie);
    }
    Ok(cov / (va * vb).sqrt())
}

#[cfg(test)]
mod tests {
    use super::{Undefined, spearman};

    #[test]
    fn spearman_of_orders_and_ties() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(spearman(&a, &[10.0, 20.0, 30.0, 40.0]), Ok(1.0));
        assert_eq!(spearman(&a, &[4.0, 3.0, 2.0, 1.0]), Ok(-1.0));
        // Ranks 1, 2.5, 2.5, 4 against 1..4: Pearson on ranks = 0.9487.
        let r = spearman(&a, &[1.0, 5.0, 5.0, 9.0]).unwrap();
        assert!((r - 0.948_683_298).abs() < 1e-6, "{r}");
        assert_eq!(spearman(&a[..2], &a[..2]), Err(Undefined::TooFewPairs));
    }

    #[test]
    fn a_ranking_of_ties_is_undefined_not_nan() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(spearman(&a, &[7.0; 4]), Err(Undefined::AllTie));
        assert_eq!(spearman(&[0.0; 4], &a), Err(Undefined::AllTie));
    }
}
