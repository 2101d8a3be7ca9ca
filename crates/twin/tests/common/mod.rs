//! Helpers shared by the plant tests.
#![allow(dead_code)]
// Index loops read closer to the 3×3 elimination they implement.
#![allow(clippy::needless_range_loop)]

use ballplate_twin::{Plant, PlantParams, Truth};

/// Samples of one 50 ms control period at 1 ms physics.
pub const PERIOD: usize = 50;

/// Runs `steps` physics steps without new compare writes, one truth per step.
pub fn hold(plant: &mut Plant, steps: usize) -> Vec<Truth> {
    let mut out = Vec::with_capacity(steps);
    let mut sample = [[0.0f32; 2]; 1];
    for _ in 0..steps {
        let report = plant.step_hold(&mut sample);
        assert!(
            report.end.is_none(),
            "run ended early: {:?} at t = {}",
            report.end,
            plant.time()
        );
        out.push(plant.truth());
    }
    out
}

/// Least-squares fit of x(t) = c0 + c1 t + c2 t²/2; returns [c0, c1, c2] (c2 = acceleration).
pub fn fit_quadratic(t: &[f64], x: &[f64]) -> [f64; 3] {
    let t0 = t[0];
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for (&ti, &xi) in t.iter().zip(x) {
        let dt = ti - t0;
        let basis = [1.0, dt, 0.5 * dt * dt];
        for i in 0..3 {
            v[i] += basis[i] * xi;
            for j in 0..3 {
                m[i][j] += basis[i] * basis[j];
            }
        }
    }
    solve3(m, v)
}

fn solve3(mut m: [[f64; 3]; 3], mut v: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let pivot = (col..3)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .unwrap();
        m.swap(col, pivot);
        v.swap(col, pivot);
        for row in col + 1..3 {
            let f = m[row][col] / m[col][col];
            for k in col..3 {
                m[row][k] -= f * m[col][k];
            }
            v[row] -= f * v[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let mut s = v[row];
        for k in row + 1..3 {
            s -= m[row][k] * x[k];
        }
        x[row] = s / m[row][row];
    }
    x
}

/// Acceleration along `axis` of the plate frame, fitted over the given truths.
pub fn fitted_acceleration(truths: &[Truth], axis: usize) -> f64 {
    let t: Vec<f64> = truths.iter().map(|s| s.t).collect();
    let x: Vec<f64> = truths.iter().map(|s| s.ball_plate_pos[axis]).collect();
    fit_quadratic(&t, &x)[2]
}

/// Asserts that the ball's fitted acceleration on `axis` (after the first 10 steps) is within
/// 2 % of the closed form `expected` (the bound), and prints the ratio.
pub fn assert_rolls_at(truths: &[Truth], axis: usize, expected: f64, what: &str) {
    let a = fitted_acceleration(&truths[10..], axis);
    eprintln!(
        "measured: {what}: a/expected − 1 = {:.2e}",
        a / expected - 1.0
    );
    assert!(
        (a / expected - 1.0).abs() < 0.02,
        "{what}: a = {a}, expected {expected}"
    );
}

/// Default parameters without rolling resistance.
pub fn frictionless() -> PlantParams {
    let mut p = PlantParams::default();
    p.ball.rolling_resistance = 0.0;
    p
}

/// (5/7) g: the rolling solid sphere's share of gravity (eq. 9-10).
pub fn five_sevenths_g(p: &PlantParams) -> f64 {
    5.0 / 7.0 * p.physics.gravity_m_s2
}
