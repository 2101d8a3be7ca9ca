//! The fast explicit MPC law (eq. 34) with the state and output disturbance model of
//! eq. 28-29, in its two equivalent forms:
//!
//! - literal: Δu(k|k) = K_nu (y_sp − C̃(Ã x(k) + V(B u(k−1) + ν(k))) − Ĩ_y d(k)), multiplying
//!   the full Ã, V and K_nu online as the paper's firmware does;
//! - reduced: with the set-point constant over the horizon, y_sp = Ĩ_y y_sp(k), and the same
//!   law collapses to Δu = K_sp (y_sp − d) − K_x x − K_v (B u(k−1) + ν).

use crate::config::{DiscreteModel, MpcLaw, MpcLiteral, MpcReduced};
use crate::linalg::{add, mat_vec, sub};

/// Inputs of eq. 34 at instant k.
#[derive(Clone, Copy, Debug)]
pub struct MpcInputs {
    /// Estimated state x(k).
    pub x: [f32; 4],
    /// Applied input u(k−1).
    pub u_prev: [f32; 2],
    /// State disturbance ν(k) (eq. 28).
    pub state_disturbance: [f32; 4],
    /// Output disturbance d(k) (eq. 29).
    pub output_disturbance: [f32; 2],
    /// Set-point, held over the horizon.
    pub setpoint: [f32; 2],
}

/// The output disturbance d(k) = y(k) − C x(k) (eq. 29).
pub fn output_disturbance(model: &DiscreteModel, y: &[f32; 2], x: &[f32; 4]) -> [f32; 2] {
    sub(y, &mat_vec(&model.c, x))
}

/// The unconstrained first move Δu(k|k) of eq. 34.
pub fn explicit_move(law: &MpcLaw, model: &DiscreteModel, inp: &MpcInputs) -> [f32; 2] {
    explicit_move_given_bu(law, model, inp, &mat_vec(&model.b, &inp.u_prev))
}

/// [`explicit_move`] given B u(k−1), which the tick takes from the Kalman prediction.
pub fn explicit_move_given_bu(
    law: &MpcLaw,
    model: &DiscreteModel,
    inp: &MpcInputs,
    b_u: &[f32; 4],
) -> [f32; 2] {
    // V (B u(k−1) + ν(k)) in eq. 34.
    let w = add(b_u, &inp.state_disturbance);
    match law {
        MpcLaw::Reduced(r) => reduced_move(r, inp, &w),
        MpcLaw::Literal(l) => literal_move(l, model, inp, &w),
    }
}

fn reduced_move(r: &MpcReduced, inp: &MpcInputs, w: &[f32; 4]) -> [f32; 2] {
    let target = mat_vec(&r.k_sp, &sub(&inp.setpoint, &inp.output_disturbance));
    let free_x = mat_vec(&r.k_x, &inp.x);
    let free_v = mat_vec(&r.k_v, w);
    [
        target[0] - free_x[0] - free_v[0],
        target[1] - free_x[1] - free_v[1],
    ]
}

fn literal_move(l: &MpcLiteral, model: &DiscreteModel, inp: &MpcInputs, w: &[f32; 4]) -> [f32; 2] {
    let n = l.n.min(crate::config::N_MAX);
    let mut du = [0.0f32; 2];
    // Walk the horizon block by block: predicted state of step p+1, its output, the error
    // y_sp − ŷ − d, and its contribution through the matching two columns of K_nu.
    for p in 0..n {
        let mut x_pred = [0.0f32; 4];
        for (i, xp) in x_pred.iter_mut().enumerate() {
            let row = 4 * p + i;
            *xp = crate::linalg::dot(&l.a_tilde[row], &inp.x) + crate::linalg::dot(&l.v[row], w);
        }
        let y_pred = mat_vec(&model.c, &x_pred);
        let e = sub(&sub(&inp.setpoint, &y_pred), &inp.output_disturbance);
        for (d, k_row) in du.iter_mut().zip(l.k_nu.iter()) {
            *d += k_row[2 * p] * e[0] + k_row[2 * p + 1] * e[1];
        }
    }
    du
}
