//! The LQI's offline design (std, f64): dlqr on the per-axis model augmented with the
//! integral of the tracking error, from the scene's own plant model.
//!
//! Per axis the design model is the ZOH discretisation of eq. 15-18 at T_s (the one the paper's
//! gains come from, PAPER-FACTS.md), here [p, ṗ] with input the servo-arm angle, augmented with
//! z(k+1) = z(k) + T_s p(k):
//!
//! ```text
//! [p ]        [a11 a12 0] [p ]   [b1]
//! [ṗ ]      = [a21 a22 0] [ṗ ] + [b2] u(k)
//! [z ](k+1)   [T_s  0  1] [z ](k) [0 ]
//! ```
//!
//! With p measured from the set-point, dlqr on (A_a, B_a, Q, R) gives the row
//! [k_e, k_v, k_z] of u = −K [e, ṗ, z].
//!
//! **Weights** ([`WEIGHTS`]): Q = diag(7, 0, 4), R = 1, both axes.
//! - 7 on the position error and R = 1 are LQR2's (eq. 41, Q = diag(7, 0, 7, 0), R = I), so
//!   the LQI answers a set-point change much as LQR2, the paper's best LQR, does: the two can be
//!   compared on the error that remains, not on a different tuning.
//! - 0 on the velocity, as in the paper's Q.
//! - 4 (m·s)⁻² on z: an error e held for t seconds weighs 4 e²t² against the proportional
//!   term's 7 e², so the integral takes over after about √(7/4) ≈ 1.3 s, well inside a
//!   set-point's 10 s hold, yet slowly enough that a 0.15 m step (whose integral grows to a few
//!   cm·s before the ball arrives) overshoots little more than LQR2 does; larger weights
//!   remove the offset faster and overshoot more.

use crate::LqiGains;
use ballplate_control::{ControllerGains, LoopConfig};
use ballplate_design::{
    DesignError, DesignOptions, DiscreteModel, Overrides, Preset, closed_loop_poles, dare, design,
    dlqr,
};
use nalgebra::DMatrix;
use std::vec::Vec;

/// The LQI's weights, the same on both axes: Q = diag(q) on [e, ṗ, z], R = r.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqiWeights {
    /// Weights of e (m⁻²), ṗ ((m/s)⁻²) and z ((m·s)⁻²).
    pub q: [f64; 3],
    /// Weight of u (rad⁻²).
    pub r: f64,
}

/// The chosen weights (see the module's doc for why).
pub const WEIGHTS: LqiWeights = LqiWeights {
    q: [7.0, 0.0, 4.0],
    r: 1.0,
};

/// One axis' augmented design model and its gain.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisDesign {
    /// A_a (3×3).
    pub a: DMatrix<f64>,
    /// B_a (3×1).
    pub b: DMatrix<f64>,
    /// Q (3×3).
    pub q: DMatrix<f64>,
    /// R (1×1).
    pub r: DMatrix<f64>,
    /// The Riccati solution P (3×3).
    pub p: DMatrix<f64>,
    /// The gain K (1×3) of u = −K [e, ṗ, z].
    pub k: DMatrix<f64>,
    /// Eigenvalues of A_a − B_a K, as (re, im).
    pub closed_loop_poles: Vec<(f64, f64)>,
}

/// A complete LQI design: the loop around it and the gains.
#[derive(Clone, Debug, PartialEq)]
pub struct LqiDesign {
    /// Model, panel calibration, filters, Kalman gain, constraints, PWM scaling and supervision
    /// of the scene; `controller` is [`ControllerGains::OpenLoop`] (the LQI does not read it).
    pub loop_config: LoopConfig,
    /// The gains in f32, as the controller runs them.
    pub gains: LqiGains,
    /// The x and y axes' designs in f64.
    pub axes: [AxisDesign; 2],
}

/// The augmented model (A_a, B_a) of `axis` (0 = x, 1 = y) of the discrete model.
pub fn augmented_axis(model: &DiscreteModel, axis: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let (i, ts) = (2 * axis.min(1), model.ts);
    let a = DMatrix::from_row_slice(
        3,
        3,
        &[
            model.a[(i, i)],
            model.a[(i, i + 1)],
            0.0,
            model.a[(i + 1, i)],
            model.a[(i + 1, i + 1)],
            0.0,
            ts,
            0.0,
            1.0,
        ],
    );
    let b = DMatrix::from_column_slice(
        3,
        1,
        &[
            model.b[(i, axis.min(1))],
            model.b[(i + 1, axis.min(1))],
            0.0,
        ],
    );
    (a, b)
}

/// Designs the LQI on the plant of `options` (a scene's: `ballplate_lab::controller::
/// design_options`) with `weights`. The loop around the controller (model, Kalman gain,
/// filters, constraints, PWM, supervision) is the one `options` give the paper's LQR2; the
/// options' controller overrides (MPC weights, PID gains) do not apply and are ignored.
pub fn design_lqi(options: &DesignOptions, weights: &LqiWeights) -> Result<LqiDesign, DesignError> {
    let options = DesignOptions {
        overrides: Overrides::default(),
        ..*options
    };
    let base = design(Preset::Lqr2, &options)?;
    let mut loop_config = base.to_loop_config();
    loop_config.controller = ControllerGains::OpenLoop;
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&weights.q));
    let r = DMatrix::from_element(1, 1, weights.r);
    let axis = |n: usize| -> Result<AxisDesign, DesignError> {
        let (a, b) = augmented_axis(&base.model, n);
        let p = dare(&a, &b, &q, &r)?;
        let k = dlqr(&a, &b, &q, &r)?;
        let closed_loop_poles = closed_loop_poles(&a, &b, &k);
        Ok(AxisDesign {
            a,
            b,
            q: q.clone(),
            r: r.clone(),
            p,
            k,
            closed_loop_poles,
        })
    };
    let axes = [axis(0)?, axis(1)?];
    let row = |d: &AxisDesign| [d.k[(0, 0)] as f32, d.k[(0, 1)] as f32, d.k[(0, 2)] as f32];
    Ok(LqiDesign {
        loop_config,
        gains: LqiGains {
            k: [row(&axes[0]), row(&axes[1])],
        },
        axes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> LqiDesign {
        design_lqi(&DesignOptions::default(), &WEIGHTS).unwrap()
    }

    #[test]
    fn closed_loop_poles_are_inside_the_unit_circle() {
        for d in paper().axes {
            assert_eq!(d.closed_loop_poles.len(), 3);
            for (re, im) in &d.closed_loop_poles {
                assert!(re.hypot(*im) < 1.0, "{:?}", d.closed_loop_poles);
            }
        }
    }

    #[test]
    fn gains_solve_the_riccati_equation() {
        for d in paper().axes {
            let (a, b, p) = (&d.a, &d.b, &d.p);
            // P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q, and K = (R + BᵀPB)⁻¹ BᵀPA.
            let s = &d.r + b.transpose() * p * b;
            let s_inv = s.try_inverse().unwrap();
            let k = &s_inv * b.transpose() * p * a;
            assert!((&k - &d.k).amax() < 1e-9 * d.k.amax(), "{k} vs {}", d.k);
            let residual = a.transpose() * p * a - a.transpose() * p * b * &k + &d.q - p;
            assert!(residual.amax() < 1e-9 * p.amax(), "{residual}");
            // The integral gain has the sign that removes the offset: u = −k_z z pushes back.
            assert!(d.k[(0, 2)] > 0.0 && d.k[(0, 0)] > 0.0, "{}", d.k);
        }
    }

    #[test]
    fn a_longer_servo_arm_changes_the_gains() {
        let mut options = DesignOptions::default();
        options.geometry.d *= 1.5;
        let longer = design_lqi(&options, &WEIGHTS).unwrap();
        let base = paper();
        // B grows with d/L (eq. 11-14), so the same weights ask for less angle per error.
        for n in 0..2 {
            assert!(longer.gains.k[n][0] < base.gains.k[n][0], "{longer:?}");
        }
    }
}
