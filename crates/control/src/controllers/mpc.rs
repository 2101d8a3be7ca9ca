//! The fast explicit MPC law (eq. 34) with the state and output disturbance model of
//! eq. 28-29, in its two equivalent forms:
//!
//! - literal: Δu(k|k) = K_nu (y_sp − C̃(Ã x(k) + V(B u(k−1) + ν(k))) − Ĩ_y d(k)), multiplying
//!   the full Ã, V and K_nu online as the paper's firmware does;
//! - reduced: with the set-point constant over the horizon, y_sp = Ĩ_y y_sp(k), and the same
//!   law collapses to Δu = K_sp (y_sp − d) − K_x x − K_v (B u(k−1) + ν).

use crate::config::{DiscreteModel, MpcLaw, MpcLiteral, MpcReduced};
use crate::kalman::Kalman;
use crate::law::{Action, ControlLaw, LawInputs};
use crate::linalg::{add, is_decoupled, mat_vec, mat_vec_if, sub};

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
    output_disturbance_if(model, y, x, false)
}

/// [`output_disturbance`], by axis when `decoupled` (C then must be).
pub(crate) fn output_disturbance_if(
    model: &DiscreteModel,
    y: &[f32; 2],
    x: &[f32; 4],
    decoupled: bool,
) -> [f32; 2] {
    sub(y, &mat_vec_if(&model.c, x, decoupled))
}

/// Whether the law's gains keep the axes apart, so that [`explicit_move_given_bu`] may
/// multiply them by axis (the literal law is always multiplied in full).
pub fn law_is_decoupled(law: &MpcLaw) -> bool {
    match law {
        MpcLaw::Reduced(r) => is_decoupled(&r.k_sp) && is_decoupled(&r.k_x) && is_decoupled(&r.k_v),
        MpcLaw::Literal(_) => true,
    }
}

/// The unconstrained first move Δu(k|k) of eq. 34.
pub fn explicit_move(law: &MpcLaw, model: &DiscreteModel, inp: &MpcInputs) -> [f32; 2] {
    explicit_move_given_bu(law, model, inp, &mat_vec(&model.b, &inp.u_prev), false)
}

/// [`explicit_move`] given B u(k−1), which the tick takes from the Kalman prediction; the
/// reduced law's products by axis when `decoupled` ([`law_is_decoupled`] and C decoupled).
pub fn explicit_move_given_bu(
    law: &MpcLaw,
    model: &DiscreteModel,
    inp: &MpcInputs,
    b_u: &[f32; 4],
    decoupled: bool,
) -> [f32; 2] {
    // V (B u(k−1) + ν(k)) in eq. 34.
    let w = add(b_u, &inp.state_disturbance);
    match law {
        MpcLaw::Reduced(r) => reduced_move(r, inp, &w, decoupled),
        MpcLaw::Literal(l) => literal_move(l, model, inp, &w),
    }
}

fn reduced_move(r: &MpcReduced, inp: &MpcInputs, w: &[f32; 4], by_axis: bool) -> [f32; 2] {
    let error = sub(&inp.setpoint, &inp.output_disturbance);
    let target = mat_vec_if(&r.k_sp, &error, by_axis);
    let free_x = mat_vec_if(&r.k_x, &inp.x, by_axis);
    let free_v = mat_vec_if(&r.k_v, w, by_axis);
    [
        target[0] - free_x[0] - free_v[0],
        target[1] - free_x[1] - free_v[1],
    ]
}

// Out of line: inlined into the law, LLVM lays the horizon's walk out some 1 900 instructions
// longer on the M4 (firmware/README.md).
#[inline(never)]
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

/// The explicit MPC law (eq. 34) with its disturbance model (eq. 28-29): the move Δu(k|k),
/// which the loop projects (eq. 36).
#[derive(Clone, Copy, Debug)]
pub struct ExplicitMpc {
    law: MpcLaw,
    /// The last output disturbance, held while a period has no measurement.
    d_prev: [f32; 2],
}

impl ExplicitMpc {
    /// The law of gains `law`, no disturbance seen yet.
    #[inline(always)]
    pub fn new(law: MpcLaw) -> ExplicitMpc {
        ExplicitMpc {
            law,
            d_prev: [0.0; 2],
        }
    }
}

impl ExplicitMpc {
    /// Eq. 34's inputs for this period — the estimate, ν(k) (eq. 28), d(k) (eq. 29, held
    /// while a period has no measurement), u(k−1), the set-point — and B u(k−1); `None`
    /// without an estimate. Every MPC law of the crate starts here, so they all see one
    /// disturbance model.
    #[inline]
    pub(crate) fn period_inputs(&mut self, i: &LawInputs<'_>) -> Option<(MpcInputs, [f32; 4])> {
        let x = i.estimate?;
        // ν(k) = x(k) − A x(k−1) − B u(k−1) (eq. 28), where x(k−1) is the last tick's
        // estimate, the state the Kalman step started from: its prediction x⁻ is exactly
        // A x(k−1) + B u(k−1). When the filter started this tick there is no x(k−1), and
        // x(k) stands in for it.
        let (nu, b_u) = match i.prediction {
            Some(p) => (sub(&x, &p.x), p.b_u),
            None => (
                Kalman::state_disturbance(i.model, &x, &x, &i.u_prev),
                mat_vec(&i.model.b, &i.u_prev),
            ),
        };
        let d = match i.measured {
            [Some(px), Some(py)] => output_disturbance_if(i.model, &[px, py], &x, i.decoupled),
            _ => self.d_prev,
        };
        self.d_prev = d;
        let inputs = MpcInputs {
            x,
            u_prev: i.u_prev,
            state_disturbance: nu,
            output_disturbance: d,
            setpoint: i.setpoint,
        };
        Some((inputs, b_u))
    }
}

impl ControlLaw for ExplicitMpc {
    #[inline]
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let (inputs, b_u) = self.period_inputs(i)?;
        Some(Action::Move(explicit_move_given_bu(
            &self.law,
            i.model,
            &inputs,
            &b_u,
            i.decoupled,
        )))
    }

    #[inline]
    fn reset(&mut self) {
        self.d_prev = [0.0; 2];
    }

    #[inline]
    fn is_decoupled(&self) -> bool {
        law_is_decoupled(&self.law)
    }
}
