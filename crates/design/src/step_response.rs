//! The design's own answer to a set-point step: the unconstrained loop on the design model
//! (eq. 19-20) with the state measured exactly, as the closed-loop poles assume. What a
//! controller does on this model it does on any plant close to it, so a claim it breaks here
//! no plant model near the design can hold (§5's "no overshoot" of MPC3: `scenes/paper/README.md`).

use nalgebra::{DMatrix, DVector};

use crate::discretise::DiscreteModel;
use crate::mpc::MpcReducedGains;
use crate::presets::{ControllerDesign, Design};

/// Periods simulated: 20 s at 50 ms, long past the slowest preset's settling.
const PERIODS: usize = 400;

/// The outputs [x, y] of periods 1..=`periods` after a unit set-point step on both axes at
/// period 0, from rest; `None` for a PID (its loop is not a state feedback of the model's
/// state). The loop is linear: a step of size s gives s times these.
pub fn unit_step_outputs(d: &Design, periods: usize) -> Option<Vec<[f64; 2]>> {
    Some(match &d.controller {
        ControllerDesign::StateFeedback { k, .. } => state_feedback_step(&d.model, k, periods),
        ControllerDesign::Mpc { reduced, .. } => mpc_step(&d.model, reduced, periods),
        ControllerDesign::Pid { .. } => return None,
    })
}

/// Overshoot per axis [x, y] in % of a set-point step on both axes at once, or `None` for a
/// PID.
pub fn step_overshoot_pct(d: &Design) -> Option<[f64; 2]> {
    let y = unit_step_outputs(d, PERIODS)?;
    Some(std::array::from_fn(|axis| {
        let peak = y.iter().map(|y| y[axis]).fold(f64::NEG_INFINITY, f64::max);
        100.0 * (peak - 1.0).max(0.0)
    }))
}

/// u = −K (x − x_sp), x_sp = [1, 0, 1, 0]: the outputs of each period.
fn state_feedback_step(m: &DiscreteModel, k: &DMatrix<f64>, periods: usize) -> Vec<[f64; 2]> {
    let x_sp = DVector::from_column_slice(&[1.0, 0.0, 1.0, 0.0]);
    let mut x = DVector::zeros(4);
    (0..periods)
        .map(|_| {
            let u = -(k * (&x - &x_sp));
            x = &m.a * &x + &m.b * u;
            output(m, &x)
        })
        .collect()
}

/// Eq. 34 reduced, with ν = 0 and d = 0 (exact state):
/// u(k) = u(k−1) + K_sp y_sp − K_x x(k) − K_v B u(k−1).
fn mpc_step(m: &DiscreteModel, g: &MpcReducedGains, periods: usize) -> Vec<[f64; 2]> {
    let y_sp = DVector::from_column_slice(&[1.0, 1.0]);
    let mut x = DVector::zeros(4);
    let mut u = DVector::zeros(2);
    (0..periods)
        .map(|_| {
            let du = &g.k_sp * &y_sp - &g.k_x * &x - &g.k_v * (&m.b * &u);
            u += du;
            x = &m.a * &x + &m.b * &u;
            output(m, &x)
        })
        .collect()
}

fn output(m: &DiscreteModel, x: &DVector<f64>) -> [f64; 2] {
    let y = &m.c * x;
    [y[0], y[1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::{DesignOptions, Preset, design};

    #[test]
    fn a_critically_damped_double_integrator_does_not_overshoot_and_a_light_one_does() {
        // One axis of eq. 19 (x'' = C u) under u = −k1 (x − 1) − k2 ẋ: continuous closed
        // loop s² + C k2 s + C k1. Placed as the design's ZOH model with T_s = 0.05 s, the
        // gains below give discrete damping ≈ 1 and ≈ 0.2; a second-order loop's overshoot
        // is exp(−πζ/√(1−ζ²)): 0 % and about 53 %.
        let d = design(Preset::Lqr2, &DesignOptions::default()).unwrap();
        let c = d.model.b[(1, 0)] / d.ts;
        let wn: f64 = 2.0;
        for (zeta, low, high) in [(1.0, 0.0, 0.5), (0.2, 45.0, 60.0)] {
            let (k1, k2) = (wn * wn / c, 2.0 * zeta * wn / c);
            let k = DMatrix::from_row_slice(2, 4, &[k1, k2, 0.0, 0.0, 0.0, 0.0, k1, k2]);
            let y = state_feedback_step(&d.model, &k, PERIODS);
            let peak = y.iter().map(|y| y[0]).fold(f64::NEG_INFINITY, f64::max);
            let os = 100.0 * (peak - 1.0).max(0.0);
            assert!((low..=high).contains(&os), "ζ {zeta}: overshoot {os:.2} %");
            // And it gets there: after 20 s the envelope exp(−ζ ω_n t) is below 4e-4.
            assert!((y.last().unwrap()[0] - 1.0).abs() < 1e-2);
        }
    }

    #[test]
    fn a_pid_has_no_state_feedback_step() {
        let d = design(Preset::Pid, &DesignOptions::default()).unwrap();
        assert!(step_overshoot_pct(&d).is_none());
    }
}
