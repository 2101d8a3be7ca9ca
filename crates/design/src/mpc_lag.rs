//! The gains of the lag-aware MPC (`ballplate_control::controllers::lag_aware_mpc`): an MPC
//! preset's horizons and weights (eq. 25-35) on each axis's model augmented with the servo's
//! first-order lag, and a steady-state Kalman filter (`dlqe`) on the same model.
//!
//! Per axis, state [x, ẋ, ϕ] with ϕ the arm's actual angle: ẋ = v, v̇ = C ϕ (eq. 13-14),
//! ϕ̇ = (u − ϕ) / τ; discretised with the exact zero-order hold, as the paper's gains are.

use ballplate_control::controllers::lag_aware_mpc::{LagAwareMpcGains, LagAxisGains};
use nalgebra::DMatrix;

use crate::discretise::c2d;
use crate::error::{DesignError, Result};
use crate::kalman::dlqe;
use crate::plant::ContinuousModel;
use crate::presets::Design;

/// The arm's unmodelled motion for the Kalman design: white noise on ϕ̇ of this standard
/// deviation [rad/s], 0.3° per 50 ms period, about the calibrated rig's dead band and backlash
/// (8 µs ≈ 0.8° of arm, 0.4°) that the lag model leaves out.
pub const SIGMA_ARM_RATE: f64 = 0.1;

/// Lag time constants the design takes [s]: above 1 ms (below that the lag is no lag at this
/// period and the model turns stiff) and at most 1 s (the scene's own bound for the servo).
pub const LAG_RANGE_S: (f64, f64) = (1e-3, 1.0);

/// One axis's augmented model, continuous: ẋ = A_c x + B_c u, y = x₀.
pub fn lag_model(c_gain: f64, tau: f64) -> ContinuousModel {
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, 0.0,
        0.0, 0.0, c_gain,
        0.0, 0.0, -1.0 / tau,
    ]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0 / tau]);
    let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
    ContinuousModel { a, b, c }
}

/// The lag-aware MPC of an MPC preset's design: the same C_x, C_y, T_s, horizons, weights and
/// Kalman noise, the servo lag `lag_s` [x, y] in the model.
pub fn lag_aware_mpc(design: &Design, lag_s: [f64; 2]) -> Result<LagAwareMpcGains> {
    let (n, nu, psi, lambda) = design.mpc_settings()?;
    let axis = |a: usize| axis_gains(design, a, lag_s[a], n, nu, psi[a], lambda[a]);
    Ok(LagAwareMpcGains {
        axes: [axis(0)?, axis(1)?],
    })
}

fn axis_gains(
    design: &Design,
    a: usize,
    tau: f64,
    n: usize,
    nu: usize,
    psi: f64,
    lambda: f64,
) -> Result<LagAxisGains> {
    let c_gain = [design.geometry.c_x(), design.geometry.c_y()][a];
    let ts = design.ts;
    let noise = design.kalman.noise;
    if !(LAG_RANGE_S.0..=LAG_RANGE_S.1).contains(&tau) {
        return Err(DesignError::BadParameter {
            name: "lag_s",
            value: tau,
            expected: "a servo lag between 0.001 and 1 s",
        });
    }
    let model = c2d(&lag_model(c_gain, tau), ts)?;
    // Process noise: white acceleration held over the period, as the paper's filter
    // (`kalman::white_acceleration_input`), and white arm rate.
    #[rustfmt::skip]
    let g = DMatrix::from_row_slice(3, 2, &[
        ts * ts / 2.0, 0.0,
        ts, 0.0,
        0.0, ts,
    ]);
    let qn = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        noise.sigma_a * noise.sigma_a,
        SIGMA_ARM_RATE * SIGMA_ARM_RATE,
    ]));
    let rn = DMatrix::from_element(1, 1, noise.sigma_y * noise.sigma_y);
    let (l, _) = dlqe(&model.a, &g, &model.c, &qn, &rn)?;
    let m = crate::mpc::mpc(&model, n, nu, &[psi], &[lambda])?;
    let r = m.reduce();
    let f = |v: f64| v as f32;
    let row = |k: &DMatrix<f64>| [f(k[(0, 0)]), f(k[(0, 1)]), f(k[(0, 2)])];
    let gains = LagAxisGains {
        a: [
            [f(model.a[(0, 0)]), f(model.a[(0, 1)]), f(model.a[(0, 2)])],
            [f(model.a[(1, 0)]), f(model.a[(1, 1)]), f(model.a[(1, 2)])],
            [f(model.a[(2, 0)]), f(model.a[(2, 1)]), f(model.a[(2, 2)])],
        ],
        b: [f(model.b[(0, 0)]), f(model.b[(1, 0)]), f(model.b[(2, 0)])],
        l: [f(l[(0, 0)]), f(l[(1, 0)]), f(l[(2, 0)])],
        k_sp: f(r.k_sp[(0, 0)]),
        k_x: row(&r.k_x),
        k_v: row(&r.k_v),
    };
    let finite = gains
        .a
        .iter()
        .flatten()
        .chain(&gains.b)
        .chain(&gains.l)
        .chain(&gains.k_x)
        .chain(&gains.k_v)
        .all(|v| v.is_finite())
        && gains.k_sp.is_finite();
    if !finite {
        return Err(DesignError::DimensionMismatch {
            what: "the lag-aware MPC's gains are not finite in f32".into(),
        });
    }
    Ok(gains)
}
