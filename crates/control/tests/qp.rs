//! The QP solver (`ballplate_control::qp`) against the optimality conditions of a strictly
//! convex QP, checked in f64 on its f32 answer: a point that is feasible, stationary
//! (H z + g = Σ yᵢ aᵢ), with every multiplier of the right sign and zero where its row is slack,
//! is the unique optimum (KKT conditions are sufficient for a convex problem and H > 0 makes
//! the optimum unique). On 1 000 problems of the paper's MPC size and 1 000 general ones, each
//! also solved by Clarabel in f64 (`common/reference.rs`), which the answer must match.
//!
//! Tolerances: f32 carries 6e-8 relative; the Hessians here have condition numbers up to
//! 1e3 and the solver makes at most a few dozen rotations, so the residuals are held to 2e-4
//! of the problem's scale (the largest of |g|, |H| |z| and 1), feasibility to 1e-5 of the row's
//! size at the unconstrained optimum (the solver steps from there), and complementarity to
//! 1e-4 of the scale times the row's size.

// Matrices are read by row and column index; indices read best there.
#![allow(clippy::needless_range_loop)]

#[path = "common/kkt.rs"]
mod kkt;
#[path = "common/reference.rs"]
mod reference;

use ballplate_control::qp::*;
use kkt::kkt_violation;
use reference::{disagreement, reference_optimum};

/// A deterministic generator (xorshift64*), so every run meets the same problems.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A random symmetric positive definite H = M Mᵀ + μ I, its condition held below about 1e3.
fn hessian(rng: &mut Rng, n: usize) -> [[f32; QP_N_MAX]; QP_N_MAX] {
    let mut m = [[0.0f64; QP_N_MAX]; QP_N_MAX];
    for row in m.iter_mut().take(n) {
        for v in row.iter_mut().take(n) {
            *v = rng.uniform(-1.0, 1.0);
        }
    }
    let mut trace = 0.0;
    let mut h = [[0.0f64; QP_N_MAX]; QP_N_MAX];
    for i in 0..n {
        for j in 0..n {
            h[i][j] = (0..n).map(|k| m[i][k] * m[j][k]).sum();
        }
        trace += h[i][i];
    }
    let mu = 1e-3 * trace + 1e-3;
    let mut out = [[0.0f32; QP_N_MAX]; QP_N_MAX];
    for i in 0..n {
        for j in 0..n {
            out[i][j] = (h[i][j] + if i == j { mu } else { 0.0 }) as f32;
        }
    }
    out
}

/// g = −H z_t: the unconstrained optimum is z_t, whose size the caller sets (an MPC's moves
/// are of the order of its limits, not a thousand times them).
fn set_optimum(qp: &mut Qp, z_t: &[f64]) {
    for i in 0..qp.n {
        qp.g[i] = -(0..qp.n).map(|j| qp.h[i][j] as f64 * z_t[j]).sum::<f64>() as f32;
    }
}

/// The paper's per-axis problem: n moves Δu with |Δuⱼ| ≤ du_max and the cumulative input
/// |u(k−1) + Σᵢ≤ⱼ Δuᵢ| ≤ u_max (rows of ones), u(k−1) within its limits; each unconstrained
/// move up to `reach` u_max.
fn mpc_problem(rng: &mut Rng, n: usize, reach: f64) -> Qp {
    let mut qp = Qp::new(n);
    qp.h = hessian(rng, n);
    let u_max = rng.uniform(0.05, 0.35);
    let z_t: Vec<f64> = (0..n).map(|_| rng.uniform(-reach, reach) * u_max).collect();
    set_optimum(&mut qp, &z_t);
    let du_max = if rng.next() < 0.3 {
        f64::INFINITY
    } else {
        rng.uniform(0.01, 0.2)
    };
    let u_prev = rng.uniform(-u_max, u_max);
    for j in 0..n {
        let mut e = [0.0f32; QP_N_MAX];
        e[j] = 1.0;
        qp.push_row(&e[..n], -du_max as f32, du_max as f32);
    }
    for j in 0..n {
        let mut ones = [0.0f32; QP_N_MAX];
        ones[..=j].fill(1.0);
        qp.push_row(
            &ones[..n],
            (-u_max - u_prev) as f32,
            (u_max - u_prev) as f32,
        );
    }
    qp
}

/// A general problem: random rows around a random feasible point, some sides open.
fn general_problem(rng: &mut Rng) -> Qp {
    let n = 1 + (rng.next() * QP_N_MAX as f64) as usize % QP_N_MAX;
    let rows = (rng.next() * (QP_ROWS_MAX + 1) as f64) as usize % (QP_ROWS_MAX + 1);
    let mut qp = Qp::new(n);
    qp.h = hessian(rng, n);
    let z_t: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
    set_optimum(&mut qp, &z_t);
    let feasible: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    for _ in 0..rows {
        let a: Vec<f32> = (0..n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect();
        let at: f64 = a.iter().zip(&feasible).map(|(a, z)| *a as f64 * z).sum();
        let lower = if rng.next() < 0.2 {
            f32::NEG_INFINITY
        } else {
            (at - rng.uniform(0.0, 0.5)) as f32
        };
        let upper = if rng.next() < 0.2 {
            f32::INFINITY
        } else {
            (at + rng.uniform(0.0, 0.5)) as f32
        };
        qp.push_row(&a, lower, upper);
    }
    qp
}

#[test]
fn the_paper_sized_problems_end_at_their_optimum() {
    let mut rng = Rng(0x5EED_0001);
    let mut most_steps = 0;
    let mut constrained = 0;
    let mut worst = 0.0f64;
    for case in 0..1000 {
        let n = [1, 2, 3, 5, 5, 5][case % 6];
        let qp = mpc_problem(&mut rng, n, 2.0);
        let z0 = unconstrained_optimum(&qp).expect("H is positive definite");
        let s = solve(&qp, &z0, 1e-6, 100);
        assert_eq!(s.status, QpStatus::Optimal, "case {case}: {s:?}");
        let v = kkt_violation(&qp, &z0, &s);
        assert!(
            v <= 1.0,
            "case {case}: KKT violated {v:.2}× the tolerance: {s:?}"
        );
        worst = worst.max(checked_against_clarabel(case, &qp, &s));
        most_steps = most_steps.max(s.steps);
        constrained += usize::from(s.steps > 0);
    }
    eprintln!("paper-sized: worst disagreement with Clarabel {worst:.3e} of the tolerance");
    // The set must exercise the active set, not only the unconstrained path.
    assert!(
        constrained > 500,
        "only {constrained} of 1000 were constrained"
    );
    assert!(
        most_steps >= 3,
        "no problem needed more than {most_steps} steps"
    );
}

#[test]
fn general_problems_end_at_their_optimum() {
    let mut rng = Rng(0x5EED_0002);
    let mut worst = 0.0f64;
    for case in 0..1000 {
        let qp = general_problem(&mut rng);
        let z0 = unconstrained_optimum(&qp).expect("H is positive definite");
        let s = solve(&qp, &z0, 1e-6, 200);
        assert_eq!(s.status, QpStatus::Optimal, "case {case}: {s:?}");
        let v = kkt_violation(&qp, &z0, &s);
        assert!(
            v <= 1.0,
            "case {case}: KKT violated {v:.2}× the tolerance: {s:?}"
        );
        worst = worst.max(checked_against_clarabel(case, &qp, &s));
    }
    eprintln!("general: worst disagreement with Clarabel {worst:.3e} of the tolerance");
}

/// How far the answer lies from Clarabel's optimum, relative to the tolerance; fails past 1.
fn checked_against_clarabel(case: usize, qp: &Qp, s: &QpSolution) -> f64 {
    let z_ref = reference_optimum(qp).expect("Clarabel solves a feasible strictly convex QP");
    let d = disagreement(&s.z, &z_ref);
    assert!(
        d <= 1.0,
        "case {case}: {d:.2}× the tolerance from Clarabel's {z_ref:?}: {s:?}"
    );
    d
}

fn objective(qp: &Qp, z: &[f32]) -> f64 {
    let n = qp.n;
    let mut j = 0.0;
    for i in 0..n {
        j += qp.g[i] as f64 * z[i] as f64;
        for k in 0..n {
            j += 0.5 * z[i] as f64 * qp.h[i][k] as f64 * z[k] as f64;
        }
    }
    j
}

#[test]
fn the_optimum_is_no_worse_than_the_projection() {
    // Eq. 36 applied move by move to the unconstrained optimum is a feasible point; the
    // optimum's objective is at most its objective.
    let mut rng = Rng(0x5EED_0003);
    let mut better = 0;
    for _ in 0..1000 {
        let n = 5;
        let qp = mpc_problem(&mut rng, n, 2.0);
        let z0 = unconstrained_optimum(&qp).unwrap();
        let (du_max, lo0, hi0) = (qp.upper[0], qp.lower[n], qp.upper[n]);
        let mut projected = [0.0f32; QP_N_MAX];
        let mut cumulative = 0.0f32;
        for j in 0..n {
            let d = z0[j].clamp(-du_max, du_max);
            let next = (cumulative + d).clamp(lo0, hi0);
            projected[j] = next - cumulative;
            cumulative = next;
        }
        let s = solve(&qp, &z0, 1e-6, 100);
        let (jq, jp) = (objective(&qp, &s.z[..n]), objective(&qp, &projected[..n]));
        assert!(
            jq <= jp + 1e-5 * jp.abs().max(1.0),
            "QP {jq} against projection {jp}"
        );
        better += usize::from(jq < jp - 1e-4 * jp.abs().max(1.0));
    }
    assert!(
        better > 100,
        "the QP beat the projection clearly only {better} times"
    );
}

#[test]
fn a_feasible_unconstrained_optimum_is_returned_as_it_is() {
    let mut rng = Rng(0x5EED_0004);
    let mut seen = 0;
    for _ in 0..1000 {
        let qp = mpc_problem(&mut rng, 5, 0.2);
        let z0 = unconstrained_optimum(&qp).unwrap();
        let s = solve(&qp, &z0, 1e-6, 100);
        if s.steps == 0 {
            seen += 1;
            assert_eq!(s.z.map(f32::to_bits), z0.map(f32::to_bits));
            assert_eq!(s.y, [0.0; QP_ROWS_MAX]);
        }
    }
    assert!(seen > 50, "only {seen} unconstrained optima were feasible");
}

#[test]
fn one_move_is_the_projection() {
    // N_u = 1: the optimum of a one-variable problem with |Δu| ≤ du_max and
    // u_min ≤ u(k−1) + Δu ≤ u_max is eq. 36 (clip Δu, then u).
    let mut rng = Rng(0x5EED_0005);
    for _ in 0..1000 {
        let qp = mpc_problem(&mut rng, 1, 2.0);
        let z0 = unconstrained_optimum(&qp).unwrap();
        let s = solve(&qp, &z0, 0.0, 10);
        let eq36 = z0[0]
            .clamp(-qp.upper[0], qp.upper[0])
            .clamp(qp.lower[1], qp.upper[1]);
        // The solver steps from z0 to the bound: a few roundings of z0's size.
        assert!(
            (s.z[0] - eq36).abs() <= 4.0 * f32::EPSILON * (z0[0].abs() + eq36.abs()),
            "{} against {eq36}",
            s.z[0]
        );
    }
}

#[test]
fn crossed_bounds_are_infeasible_and_bad_numbers_are_refused() {
    let mut qp = Qp::new(2);
    qp.push_row(&[1.0, 0.0], 1.0, -1.0);
    let z0 = unconstrained_optimum(&qp).unwrap();
    assert_eq!(solve(&qp, &z0, 0.0, 50).status, QpStatus::Infeasible);

    let mut qp = Qp::new(2);
    qp.push_row(&[1.0, 1.0], 1.0, 2.0);
    qp.push_row(&[1.0, 1.0], -2.0, -1.0);
    assert_eq!(
        solve(&qp, &[0.0; QP_N_MAX], 0.0, 50).status,
        QpStatus::Infeasible
    );

    let mut qp = Qp::new(2);
    qp.h[1][1] = -1.0;
    assert!(unconstrained_optimum(&qp).is_none());
    assert_eq!(
        solve(&qp, &[0.0; QP_N_MAX], 0.0, 50).status,
        QpStatus::BadProblem
    );

    let mut qp = Qp::new(2);
    qp.g[0] = f32::NAN;
    assert_eq!(
        solve(&qp, &[0.0; QP_N_MAX], 0.0, 50).status,
        QpStatus::BadProblem
    );
    let mut qp = Qp::new(2);
    qp.push_row(&[1.0, 0.0], f32::NAN, 1.0);
    assert_eq!(
        solve(&qp, &[0.0; QP_N_MAX], 0.0, 50).status,
        QpStatus::BadProblem
    );
}

#[test]
fn the_step_cap_ends_the_solve_and_says_so() {
    let mut qp = Qp::new(2);
    qp.g = [-1.0; QP_N_MAX];
    qp.push_row(&[1.0, 0.0], -0.1, 0.1);
    qp.push_row(&[0.0, 1.0], -0.1, 0.1);
    let z0 = unconstrained_optimum(&qp).unwrap();
    let capped = solve(&qp, &z0, 0.0, 1);
    assert_eq!(capped.status, QpStatus::StepLimit);
    assert_eq!(capped.steps, 1);
    let full = solve(&qp, &z0, 0.0, 10);
    assert_eq!(full.status, QpStatus::Optimal);
    for i in 0..2 {
        assert!((full.z[i] - 0.1).abs() < 1e-6, "{:?}", full.z);
        assert!((full.y[i] + 0.9).abs() < 1e-6, "{:?}", full.y);
    }
}
