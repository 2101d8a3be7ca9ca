//! The host reference for the QP solver: the same problem solved in f64 by Clarabel (an
//! interior-point conic solver, independent of the dual active-set method), and how far the
//! solver's f32 answer lies from it (`crates/control/tests/qp.rs`; `tests/tests/constrained_mpc.rs`
//! includes this file for the QPs logged from the loop).
//!
//! Tolerance of the agreement: |z − z_ref|∞ ≤ 1e-4 · max(1, |z_ref|∞). f32 carries 6e-8
//! relative; the Hessians of the tests have condition numbers up to 1e3 (the paper-sized ones
//! a few), and an error of the rounding's size in the KKT system moves the optimum by up to
//! that factor: 6e-5. Measured: the paper-sized problems come within 2.5e-6, the general ones
//! within 2.6e-5, the 3 668 QPs logged from the loop (`tests/tests/constrained_mpc.rs`) within
//! 1.7e-6. Clarabel's own error at the tolerances set below is some 1e-9, far under that.

// Matrices are read by row and column index; indices read best there.
#![allow(clippy::needless_range_loop)]

use ballplate_control::qp::{QP_N_MAX, Qp};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

/// Clarabel's optimum of `qp` (min ½ zᵀHz + gᵀz, lower ≤ A z ≤ upper), in f64; `None` if it
/// does not report the problem solved.
pub fn reference_optimum(qp: &Qp) -> Option<Vec<f64>> {
    let n = qp.n;
    // The solver reads H's lower triangle; Clarabel takes the upper one of the same matrix.
    let p: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if i <= j { f64::from(qp.h[j][i]) } else { 0.0 })
                .collect()
        })
        .collect();
    let q: Vec<f64> = qp.g[..n].iter().map(|&v| f64::from(v)).collect();
    // Each finite side a row: A z ≤ u as A z + s = u, and l ≤ A z as −A z + s = −l, s ≥ 0.
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for k in 0..qp.rows {
        let row: Vec<f64> = qp.a[k][..n].iter().map(|&v| f64::from(v)).collect();
        if qp.upper[k].is_finite() {
            a.push(row.clone());
            b.push(f64::from(qp.upper[k]));
        }
        if qp.lower[k].is_finite() {
            a.push(row.iter().map(|v| -v).collect());
            b.push(-f64::from(qp.lower[k]));
        }
    }
    let m = a.len();
    let p = dense_csc(&p, n, n);
    let a = dense_csc(&a, m, n);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .max_iter(200)
        .build()
        .ok()?;
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    matches!(solver.solution.status, SolverStatus::Solved).then(|| solver.solution.x.clone())
}

/// |z − z_ref|∞ over max(1, |z_ref|∞), relative to the tolerance 1e-4 (≤ 1 agrees).
pub fn disagreement(z: &[f32; QP_N_MAX], z_ref: &[f64]) -> f64 {
    let scale = z_ref.iter().fold(1.0f64, |s, v| s.max(v.abs()));
    let worst = z_ref
        .iter()
        .zip(z)
        .map(|(r, &v)| (f64::from(v) - r).abs())
        .fold(0.0, f64::max);
    worst / (1e-4 * scale)
}

/// A dense m × n matrix (rows) as compressed sparse columns, zeros left out.
fn dense_csc(rows: &[Vec<f64>], m: usize, n: usize) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..m {
            if rows[i][j] != 0.0 {
                rowval.push(i);
                nzval.push(rows[i][j]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}
