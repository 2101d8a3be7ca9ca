//! The optimality conditions of a strictly convex QP, checked in f64 on the solver's f32 answer
//! (`crates/control/tests/qp.rs`; `tests/tests/constrained_mpc.rs` includes this file for the
//! QPs logged from the loop).
//! Tolerances: the residual of H z + g = Σ yᵢ aᵢ within 2e-4 of the problem's scale (the
//! largest of |g|, |H z| and 1), each row within 1e-5 of its size at the unconstrained optimum
//! (the solver steps from there), and yᵢ · slackᵢ within 1e-4 of the scale times the row's size.

// Matrices are read by row and column index; indices read best there.
#![allow(clippy::needless_range_loop)]

use ballplate_control::qp::{QP_N_MAX, Qp, QpSolution};

/// The largest violation of the optimality conditions, each relative to its tolerance (≤ 1
/// passes).
pub fn kkt_violation(qp: &Qp, z0: &[f32; QP_N_MAX], s: &QpSolution) -> f64 {
    let n = qp.n;
    let z: Vec<f64> = s.z[..n].iter().map(|&v| v as f64).collect();
    let hz: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| qp.h[i][j] as f64 * z[j]).sum())
        .collect();
    let scale = qp.g[..n]
        .iter()
        .map(|v| v.abs() as f64)
        .chain(hz.iter().map(|v| v.abs()))
        .fold(1.0, f64::max);
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let mut r = hz[i] + qp.g[i] as f64;
        for k in 0..qp.rows {
            r -= s.y[k] as f64 * qp.a[k][i] as f64;
        }
        worst = worst.max(r.abs() / (2e-4 * scale));
    }
    for k in 0..qp.rows {
        let az: f64 = (0..n).map(|i| qp.a[k][i] as f64 * z[i]).sum();
        let size: f64 = (0..n)
            .map(|i| (qp.a[k][i] as f64).abs())
            .sum::<f64>()
            .max(1e-9);
        let (lo, hi) = (qp.lower[k] as f64, qp.upper[k] as f64);
        // The solver steps from z0, so its rounding is of the size of the row at z0.
        let at_z0: f64 = (0..n).map(|i| (qp.a[k][i] * z0[i]).abs() as f64).sum();
        let feas_tol = 1e-5 * (1.0 + at_z0);
        worst = worst.max((lo - az) / feas_tol).max((az - hi) / feas_tol);
        // A positive multiplier needs the lower side tight, a negative one the upper side.
        let y = s.y[k] as f64;
        let slack = if y > 0.0 { az - lo } else { hi - az };
        if y != 0.0 {
            worst = worst.max(y.abs() * slack.abs() / (1e-4 * scale * size));
        }
    }
    worst
}
