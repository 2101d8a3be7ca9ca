//! The gains of the constrained MPC (`ballplate_control::controllers::constrained_mpc`): the
//! reduced law of eq. 34 for every move of the control horizon, not only the first, and the
//! Hessian of eq. 35 per axis, from the same matrices as the explicit law.

use ballplate_control::MpcReduced;
use ballplate_control::controllers::constrained_mpc::MpcQpGains;
use ballplate_control::qp::QP_N_MAX;
use nalgebra::DMatrix;

use crate::error::{DesignError, Result};
use crate::mpc::{MpcMatrices, MpcReducedGains};
use crate::presets::Design;

/// Off-axis Hessian entries up to this fraction of its largest count as zero: the axes are
/// apart when the model is (the paper's), and rounding leaves nothing larger.
const COUPLING_TOLERANCE: f64 = 1e-12;

/// The constrained MPC's gains for the MPC matrices `m` (two inputs, two outputs, four
/// states, N_u ≤ [`QP_N_MAX`], axes kept apart by the model and weights).
pub fn qp_gains(m: &MpcMatrices) -> Result<MpcQpGains> {
    let n_in = m.b.ncols();
    if n_in != 2 || m.i_y.ncols() != 2 || m.a_tilde.ncols() != 4 {
        return Err(DesignError::DimensionMismatch {
            what: "the constrained MPC needs n_u = n_y = 2 and n_x = 4".into(),
        });
    }
    if m.nu > QP_N_MAX {
        return Err(DesignError::DimensionMismatch {
            what: format!(
                "the constrained MPC solves at most {QP_N_MAX} moves per axis, N_u is {}",
                m.nu
            ),
        });
    }
    // Move j of input a is column n_in j + a of the stacked moves (eq. 26).
    let largest = m.hessian.amax();
    for r in 0..m.hessian.nrows() {
        for c in 0..m.hessian.ncols() {
            if r % n_in != c % n_in && m.hessian[(r, c)].abs() > COUPLING_TOLERANCE * largest {
                return Err(DesignError::DimensionMismatch {
                    what:
                        "the constrained MPC solves each axis on its own; this model couples them"
                            .into(),
                });
            }
        }
    }
    let mut hessian = [[[0.0f32; QP_N_MAX]; QP_N_MAX]; 2];
    for (a, h) in hessian.iter_mut().enumerate() {
        for (j, row) in h.iter_mut().enumerate().take(m.nu) {
            for (k, v) in row.iter_mut().enumerate().take(m.nu) {
                *v = m.hessian[(n_in * j + a, n_in * k + a)] as f32;
            }
        }
    }
    let zero = MpcReduced {
        k_sp: [[0.0; 2]; 2],
        k_x: [[0.0; 4]; 2],
        k_v: [[0.0; 4]; 2],
    };
    let mut moves = [zero; QP_N_MAX];
    // Row 0 exactly as the explicit preset computes it, so the unconstrained path is eq. 34's.
    moves[0] = m.reduce().to_control()?;
    let kc = &m.gain * &m.c_tilde;
    let (k_sp, k_x, k_v) = (&m.gain * &m.i_y, &kc * &m.a_tilde, &kc * &m.v);
    for (j, mv) in moves.iter_mut().enumerate().take(m.nu).skip(1) {
        let rows = |k: &DMatrix<f64>| k.rows(n_in * j, n_in).into_owned();
        *mv = MpcReducedGains {
            k_sp: rows(&k_sp),
            k_x: rows(&k_x),
            k_v: rows(&k_v),
        }
        .to_control()?;
    }
    Ok(MpcQpGains {
        n_u: m.nu,
        moves,
        hessian,
    })
}

/// The constrained MPC of an MPC preset's design: the same model, horizons and weights.
pub fn constrained_mpc(design: &Design) -> Result<MpcQpGains> {
    let (n, nu, psi, lambda) = design.mpc_settings()?;
    let m = crate::mpc::mpc(&design.model, n, nu, &psi, &lambda)?;
    qp_gains(&m)
}
