//! Steady-state Kalman filter in the predictor–corrector form the control loop runs:
//! x⁻ = A x̂(k−1) + B u(k−1), x̂(k) = x⁻ + L (y(k) − C x⁻).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::discretise::DiscreteModel;
use crate::error::{DesignError, Result};
use crate::lqr::dare_named;
use crate::place::eigenvalues;

/// Noise model of the Kalman design.
///
/// Process: white acceleration of standard deviation `sigma_a` per axis, held over one period
/// (G = [T_s²/2, T_s] per axis). The linear model ignores rolling friction and servo/linkage
/// errors: rolling resistance of a steel ball on the panel is a few 0.01 m/s², and a 0.5° error
/// in the plate tilt is (5/7)·g·sin 0.5° ≈ 0.06 m/s², so 0.1 m/s² covers both.
///
/// Measurement: the mean of 50 panel samples (eq. 37). The 12-bit ADC resolves 0.08 mm
/// (322 mm / 4096) and the resistive panel's single-sample noise is a few mm while the ball
/// rolls; averaged over 50 samples that leaves a few tenths of a millimetre, so 0.4 mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KalmanNoise {
    /// Process noise: white acceleration, m/s².
    pub sigma_a: f64,
    /// Measurement noise of the filtered panel position, m.
    pub sigma_y: f64,
}

impl KalmanNoise {
    /// σ_a = 0.1 m/s², σ_y = 0.4 mm (see the type's documentation).
    pub const DEFAULT: KalmanNoise = KalmanNoise {
        sigma_a: 0.1,
        sigma_y: 0.0004,
    };
}

impl Default for KalmanNoise {
    fn default() -> Self {
        KalmanNoise::DEFAULT
    }
}

/// A designed steady-state Kalman filter.
#[derive(Clone, Debug, PartialEq)]
pub struct KalmanDesign {
    /// Gain L (n_x × n_y) of x̂ = x⁻ + L (y − C x⁻).
    pub l: DMatrix<f64>,
    /// Steady-state a-priori error covariance P⁻.
    pub p_prior: DMatrix<f64>,
    /// Poles of the estimation error e(k) = (I − L C) A e(k−1).
    pub poles: Vec<(f64, f64)>,
    pub noise: KalmanNoise,
}

/// Steady-state Kalman gain for x(k+1) = A x + B u + G w, y = C x + v, E\[wwᵀ\] = Q_N,
/// E\[vvᵀ\] = R_N (python-control's `dlqe(A, G, C, QN, RN)`), by the dual Riccati equation:
/// P⁻ = dare(Aᵀ, Cᵀ, G Q_N Gᵀ, R_N), L = P⁻Cᵀ (C P⁻ Cᵀ + R_N)⁻¹.
/// Returns (L, P⁻).
pub fn dlqe(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    c: &DMatrix<f64>,
    qn: &DMatrix<f64>,
    rn: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    if g.nrows() != n || qn.shape() != (g.ncols(), g.ncols()) || c.ncols() != n {
        return Err(DesignError::DimensionMismatch {
            what: format!(
                "dlqe needs G n×q, Q_N q×q, C p×n with n = {n}; got G {}x{}, Q_N {}x{}, C {}x{}",
                g.nrows(),
                g.ncols(),
                qn.nrows(),
                qn.ncols(),
                c.nrows(),
                c.ncols()
            ),
        });
    }
    let qw = g * qn * g.transpose();
    let qw = (&qw + qw.transpose()) * 0.5;
    let p = dare_named(&a.transpose(), &c.transpose(), &qw, rn, "dlqe")?;
    let s = c * &p * c.transpose() + rn;
    let s_inv = s.try_inverse().ok_or(DesignError::NotPositiveDefinite {
        what: "the innovation covariance C P Cᵀ + R",
    })?;
    Ok((&p * c.transpose() * s_inv, p))
}

/// Poles of the estimation error of the predictor–corrector filter: eig((I − L C) A).
pub fn estimator_poles(a: &DMatrix<f64>, c: &DMatrix<f64>, l: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let n = a.nrows();
    eigenvalues(&((DMatrix::<f64>::identity(n, n) - l * c) * a))
}

/// Noise input G of white acceleration held over one period: [T_s²/2, T_s] on each
/// [position, velocity] pair of the state (the layout of eq. 17).
pub fn white_acceleration_input(nx: usize, ts: f64) -> DMatrix<f64> {
    let axes = nx / 2;
    let mut g = DMatrix::<f64>::zeros(nx, axes);
    for j in 0..axes {
        g[(2 * j, j)] = ts * ts / 2.0;
        g[(2 * j + 1, j)] = ts;
    }
    g
}

/// The Kalman filter of the ball-on-plate model with the given noise.
pub fn kalman(model: &DiscreteModel, noise: &KalmanNoise) -> Result<KalmanDesign> {
    for (name, value) in [
        ("kalman.sigma_a", noise.sigma_a),
        ("kalman.sigma_y", noise.sigma_y),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(DesignError::BadParameter {
                name,
                value,
                expected: "a finite standard deviation > 0",
            });
        }
    }
    let nx = model.nx();
    if !nx.is_multiple_of(2) || model.ny() == 0 {
        return Err(DesignError::DimensionMismatch {
            what: format!("the Kalman noise model needs [position, velocity] pairs; n_x = {nx}"),
        });
    }
    let g = white_acceleration_input(nx, model.ts);
    let axes = g.ncols();
    let qn = DMatrix::<f64>::identity(axes, axes) * noise.sigma_a.powi(2);
    let ny = model.ny();
    let rn = DMatrix::<f64>::identity(ny, ny) * noise.sigma_y.powi(2);
    let (l, p_prior) =
        dlqe(&model.a, &g, &model.c, &qn, &rn).map_err(|e| DesignError::NoKalmanGain {
            sigma_a: noise.sigma_a,
            sigma_y: noise.sigma_y,
            why: e.to_string(),
        })?;
    let poles = estimator_poles(&model.a, &model.c, &l);
    Ok(KalmanDesign {
        l,
        p_prior,
        poles,
        noise: *noise,
    })
}
