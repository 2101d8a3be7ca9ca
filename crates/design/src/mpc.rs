//! The fast explicit MPC of §3: prediction matrices (eq. 25-27), the unconstrained gain
//! K_nu (eq. 35) and its reduction to the few small gains run online.

use ballplate_control::{MpcLiteral, MpcReduced, N_MAX, OUTPUT_ROWS_MAX, STATE_ROWS_MAX};
use nalgebra::{DMatrix, DVector};

use crate::discretise::DiscreteModel;
use crate::error::{DesignError, Result};
use crate::place::eigenvalues;

/// Every matrix of eq. 25-35 for one model, horizons and weights.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcMatrices {
    /// Prediction horizon N.
    pub n: usize,
    /// Control horizon N_u.
    pub nu: usize,
    /// M_x (eq. 26), n_x N × n_u N_u: block (p, j) = (Σ_{i=0}^{p−j} Aⁱ) B for p ≥ j
    /// (0-based; row block p is the prediction step p+1).
    pub m_x: DMatrix<f64>,
    /// Ã = [A; A²; …; A^N] (eq. 27), n_x N × n_x.
    pub a_tilde: DMatrix<f64>,
    /// V = [I; A + I; …; Σ_{i=0}^{N−1} Aⁱ] (eq. 27), n_x N × n_x.
    pub v: DMatrix<f64>,
    /// C̃ = diag(C, …, C), n_y N × n_x N.
    pub c_tilde: DMatrix<f64>,
    /// Ĩ_y = [I_y; …; I_y], n_y N × n_y: adds d(k) to every predicted output.
    pub i_y: DMatrix<f64>,
    /// Diagonal of Ψ, n_y N.
    pub psi: DVector<f64>,
    /// Diagonal of Λ, n_u N_u.
    pub lambda: DVector<f64>,
    /// The Hessian of the MPC cost over the moves, M_xᵀC̃ᵀΨC̃M_x + Λ, n_u N_u × n_u N_u.
    pub hessian: DMatrix<f64>,
    /// (M_xᵀC̃ᵀΨC̃M_x + Λ)⁻¹ M_xᵀC̃ᵀΨ, n_u N_u × n_y N: the whole unconstrained move sequence.
    pub gain: DMatrix<f64>,
    /// K_nu (eq. 35): the first n_u rows of `gain`.
    pub k_nu: DMatrix<f64>,
    /// The model's B, needed by the law (B u(k−1) + ν).
    pub b: DMatrix<f64>,
}

/// Eq. 34 collapsed for a set-point constant over the horizon (f64):
/// Δu(k|k) = K_sp (y_sp − d) − K_x x − K_v (B u(k−1) + ν).
#[derive(Clone, Debug, PartialEq)]
pub struct MpcReducedGains {
    /// K_nu Ĩ_y, n_u × n_y.
    pub k_sp: DMatrix<f64>,
    /// K_nu C̃ Ã, n_u × n_x.
    pub k_x: DMatrix<f64>,
    /// K_nu C̃ V, n_u × n_x.
    pub k_v: DMatrix<f64>,
}

/// Expands a per-channel weight (length `per`) over `blocks` steps, or accepts a full diagonal
/// (length `per · blocks`), after checking every entry is finite and ≥ 0.
fn expand_weights(
    w: &[f64],
    per: usize,
    blocks: usize,
    name: &'static str,
) -> Result<DVector<f64>> {
    for (index, &value) in w.iter().enumerate() {
        if !(value.is_finite() && value >= 0.0) {
            return Err(DesignError::NegativeWeight { name, index, value });
        }
    }
    if w.len() == per {
        Ok(DVector::from_fn(per * blocks, |i, _| w[i % per]))
    } else if w.len() == per * blocks {
        Ok(DVector::from_column_slice(w))
    } else {
        Err(DesignError::DimensionMismatch {
            what: format!(
                "{name} has {} entries, expected {per} (one per channel) or {} (the whole diagonal)",
                w.len(),
                per * blocks
            ),
        })
    }
}

/// Longest prediction horizon [`mpc`] designs for: 20 s at T_s = 50 ms, five times the paper's
/// longest (N = 80, Table 2) and far past any settling time of this plant. The design's C̃ is
/// (n_y N)×(n_x N), so an unbounded N (a typo in a scene) would ask for memory no host has.
pub const PREDICTION_HORIZON_MAX: usize = 400;

/// Builds M_x, Ã, V, C̃, Ĩ_y and the gains of eq. 35 for horizons N, N_u and diagonal weights
/// Ψ (`psi`: one per output, or n_y N entries) and Λ (`lambda`: one per input, or n_u N_u).
pub fn mpc(
    model: &DiscreteModel,
    n: usize,
    nu: usize,
    psi: &[f64],
    lambda: &[f64],
) -> Result<MpcMatrices> {
    if n == 0 {
        return Err(DesignError::ZeroPredictionHorizon);
    }
    if n > PREDICTION_HORIZON_MAX {
        return Err(DesignError::PredictionHorizonTooLong {
            n,
            max: PREDICTION_HORIZON_MAX,
        });
    }
    if nu == 0 {
        return Err(DesignError::ZeroControlHorizon);
    }
    if nu > n {
        return Err(DesignError::ControlHorizonTooLong { n, nu });
    }
    let (nx, n_in, ny) = (model.nx(), model.nu(), model.ny());
    let (a, b, c) = (&model.a, &model.b, &model.c);
    if a.ncols() != nx || b.nrows() != nx || c.ncols() != nx {
        return Err(DesignError::DimensionMismatch {
            what: "the model's A, B, C do not fit together".into(),
        });
    }
    let psi = expand_weights(psi, ny, n, "psi")?;
    let lambda = expand_weights(lambda, n_in, nu, "lambda")?;

    // S_p = Σ_{i=0}^{p} Aⁱ and A^{p+1}, p = 0..N−1.
    let mut sums = Vec::with_capacity(n);
    let mut powers = Vec::with_capacity(n);
    let mut power = DMatrix::<f64>::identity(nx, nx); // A^p
    let mut sum = DMatrix::<f64>::zeros(nx, nx);
    for _ in 0..n {
        sum += &power;
        power = a * &power;
        sums.push(sum.clone());
        powers.push(power.clone());
    }

    let mut a_tilde = DMatrix::<f64>::zeros(nx * n, nx);
    let mut v = DMatrix::<f64>::zeros(nx * n, nx);
    let mut c_tilde = DMatrix::<f64>::zeros(ny * n, nx * n);
    let mut i_y = DMatrix::<f64>::zeros(ny * n, ny);
    let mut m_x = DMatrix::<f64>::zeros(nx * n, n_in * nu);
    let sum_b: Vec<DMatrix<f64>> = sums.iter().map(|s| s * b).collect();
    for p in 0..n {
        a_tilde
            .view_mut((p * nx, 0), (nx, nx))
            .copy_from(&powers[p]);
        v.view_mut((p * nx, 0), (nx, nx)).copy_from(&sums[p]);
        c_tilde.view_mut((p * ny, p * nx), (ny, nx)).copy_from(c);
        i_y.view_mut((p * ny, 0), (ny, ny))
            .copy_from(&DMatrix::<f64>::identity(ny, ny));
        // Δu(k+j) acts from step j+1 on and stays applied (u is held after the control
        // horizon, so the last column collects it for every remaining step).
        for j in 0..nu.min(p + 1) {
            m_x.view_mut((p * nx, j * n_in), (nx, n_in))
                .copy_from(&sum_b[p - j]);
        }
    }

    let cm = &c_tilde * &m_x;
    let psi_cm = DMatrix::from_diagonal(&psi) * &cm;
    let hessian = cm.transpose() * &psi_cm + DMatrix::from_diagonal(&lambda);
    let hessian = (&hessian + hessian.transpose()) * 0.5;
    let eig = hessian.clone().symmetric_eigen().eigenvalues;
    let (min, max) = (eig.min(), eig.max());
    // Below 1e-12 of the largest eigenvalue the inverse has lost every significant digit.
    if !(max > 0.0 && min > 1e-12 * max) {
        return Err(DesignError::SingularHessian {
            min_eigenvalue: min,
        });
    }
    let chol = hessian
        .clone()
        .cholesky()
        .ok_or(DesignError::SingularHessian {
            min_eigenvalue: min,
        })?;
    let gain = chol.solve(&psi_cm.transpose());
    let k_nu = gain.rows(0, n_in).into_owned();
    Ok(MpcMatrices {
        n,
        nu,
        m_x,
        a_tilde,
        v,
        c_tilde,
        i_y,
        psi,
        lambda,
        hessian,
        gain,
        k_nu,
        b: b.clone(),
    })
}

impl MpcMatrices {
    /// The part of the prediction (eq. 25) that does not depend on Δu:
    /// Ĩ_y d + C̃ (Ã x + V (B u(k−1) + ν)).
    pub fn free_response(
        &self,
        x: &DVector<f64>,
        u_prev: &DVector<f64>,
        nu: &DVector<f64>,
        d: &DVector<f64>,
    ) -> DVector<f64> {
        &self.i_y * d + &self.c_tilde * (&self.a_tilde * x + &self.v * (&self.b * u_prev + nu))
    }

    /// The literal law (eq. 34) for a set-point trajectory `y_sp` of length n_y N:
    /// Δu(k|k) = K_nu (y_sp − C̃(Ã x + V(B u(k−1) + ν)) − Ĩ_y d).
    pub fn delta_u_literal(
        &self,
        y_sp: &DVector<f64>,
        x: &DVector<f64>,
        u_prev: &DVector<f64>,
        nu: &DVector<f64>,
        d: &DVector<f64>,
    ) -> DVector<f64> {
        &self.k_nu * (y_sp - self.free_response(x, u_prev, nu, d))
    }

    /// Eq. 34 for a set-point constant over the horizon: K_sp = K_nu Ĩ_y, K_x = K_nu C̃ Ã,
    /// K_v = K_nu C̃ V.
    pub fn reduce(&self) -> MpcReducedGains {
        let kc = &self.k_nu * &self.c_tilde;
        MpcReducedGains {
            k_sp: &self.k_nu * &self.i_y,
            k_x: &kc * &self.a_tilde,
            k_v: &kc * &self.v,
        }
    }

    /// The literal law as the control crate stores it (f32, rows past N zero).
    pub fn to_literal(&self) -> Result<MpcLiteral> {
        if self.n > N_MAX {
            return Err(DesignError::HorizonTooLongForLiteral {
                n: self.n,
                max: N_MAX,
            });
        }
        let (nx, ny, n_in) = (self.a_tilde.ncols(), self.i_y.ncols(), self.b.ncols());
        if nx != 4 || ny != 2 || n_in != 2 {
            return Err(DesignError::DimensionMismatch {
                what: format!(
                    "the literal law holds n_x = 4, n_y = n_u = 2; got n_x = {nx}, n_y = {ny}, n_u = {n_in}"
                ),
            });
        }
        let mut lit = MpcLiteral {
            n: self.n,
            a_tilde: [[0.0; 4]; STATE_ROWS_MAX],
            v: [[0.0; 4]; STATE_ROWS_MAX],
            k_nu: [[0.0; OUTPUT_ROWS_MAX]; 2],
        };
        for r in 0..self.a_tilde.nrows() {
            for c in 0..4 {
                lit.a_tilde[r][c] = self.a_tilde[(r, c)] as f32;
                lit.v[r][c] = self.v[(r, c)] as f32;
            }
        }
        for r in 0..2 {
            for c in 0..self.k_nu.ncols() {
                lit.k_nu[r][c] = self.k_nu[(r, c)] as f32;
            }
        }
        Ok(lit)
    }
}

impl MpcReducedGains {
    /// Δu(k|k) = K_sp (y_sp − d) − K_x x − K_v (B u(k−1) + ν).
    pub fn delta_u(
        &self,
        y_sp: &DVector<f64>,
        d: &DVector<f64>,
        x: &DVector<f64>,
        b: &DMatrix<f64>,
        u_prev: &DVector<f64>,
        nu: &DVector<f64>,
    ) -> DVector<f64> {
        &self.k_sp * (y_sp - d) - &self.k_x * x - &self.k_v * (b * u_prev + nu)
    }

    /// The f32 form the control crate runs. Needs n_u = n_y = 2, n_x = 4.
    pub fn to_control(&self) -> Result<MpcReduced> {
        if self.k_sp.shape() != (2, 2) || self.k_x.shape() != (2, 4) || self.k_v.shape() != (2, 4) {
            return Err(DesignError::DimensionMismatch {
                what: "the online MPC gains need n_u = n_y = 2 and n_x = 4".into(),
            });
        }
        let mut out = MpcReduced {
            k_sp: [[0.0; 2]; 2],
            k_x: [[0.0; 4]; 2],
            k_v: [[0.0; 4]; 2],
        };
        for r in 0..2 {
            for c in 0..2 {
                out.k_sp[r][c] = self.k_sp[(r, c)] as f32;
            }
            for c in 0..4 {
                out.k_x[r][c] = self.k_x[(r, c)] as f32;
                out.k_v[r][c] = self.k_v[(r, c)] as f32;
            }
        }
        Ok(out)
    }

    /// Poles of the unconstrained loop with the state measured exactly (ν = 0, d = 0):
    /// z(k) = [x(k); u(k−1)], u(k) = (I − K_v B) u(k−1) − K_x x(k) + K_sp y_sp, so
    /// z(k+1) = [[A − B K_x, B (I − K_v B)], [−K_x, I − K_v B]] z(k) + … .
    pub fn closed_loop_poles(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<(f64, f64)> {
        let (nx, n_in) = (a.nrows(), b.ncols());
        let hold = DMatrix::<f64>::identity(n_in, n_in) - &self.k_v * b;
        let mut m = DMatrix::<f64>::zeros(nx + n_in, nx + n_in);
        m.view_mut((0, 0), (nx, nx)).copy_from(&(a - b * &self.k_x));
        m.view_mut((0, nx), (nx, n_in)).copy_from(&(b * &hold));
        m.view_mut((nx, 0), (n_in, nx)).copy_from(&(-&self.k_x));
        m.view_mut((nx, nx), (n_in, n_in)).copy_from(&hold);
        eigenvalues(&m)
    }
}
