//! The MPC of eq. 26-33 with its limits imposed on every move of the control horizon, solved
//! each period (`crate::qp`), where the paper computes the unconstrained optimum offline
//! (eq. 34) and projects its first move afterwards (eq. 36).
//!
//! Per axis (the paper's model, weights and Kalman gain keep x and y apart) the moves
//! Δu(k|k) … Δu(k+N_u−1|k) minimise J = (Δu − Δu*)ᵀ H (Δu − Δu*) + const, where Δu* is the
//! unconstrained optimum, subject to Δu_min ≤ Δu(k+j|k) ≤ Δu_max and
//! u_min ≤ u(k−1) + Σ_{i≤j} Δu(k+i|k) ≤ u_max. Δu* comes from the same reduced gains as the
//! explicit law, one row per move (the first row is eq. 34 itself, computed by the explicit
//! law's own code), so:
//! - where Δu* meets every limit over the whole control horizon, the law returns the explicit
//!   law's move bit for bit, and no QP is built;
//! - otherwise the QP's first move; and where the solver stops at its step cap or finds the
//!   problem infeasible (limits that cross), the explicit move, which the loop projects (eq. 36):
//!   the paper's law is the fallback.

use crate::config::{Constraints, MpcLaw, MpcReduced};
use crate::controllers::mpc::{ExplicitMpc, explicit_move_given_bu, law_is_decoupled};
use crate::law::{Action, ControlLaw, LawInputs};
use crate::qp::{QP_N_MAX, Qp, QpStatus, solve};

/// A limit counts as broken beyond this (rad): a move over it by less is left to the loop's
/// projection, a float's width at these angles.
pub const LIMIT_TOLERANCE_RAD: f32 = 1e-6;

/// Active-set changes per axis and period at most; the paper's sizes need a few (N_u = 5:
/// at most 2·N_u sides can bind).
pub const MAX_QP_STEPS: u32 = 40;

/// The gains of the constrained MPC, computed offline (`ballplate-design`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcQpGains {
    /// The control horizon N_u, 1 ..= [`QP_N_MAX`].
    pub n_u: usize,
    /// Row j of the reduced law (eq. 34 for the move k + j): Δu*(k+j|k) = K_sp,j (y_sp − d)
    /// − K_x,j x − K_v,j (B u(k−1) + ν). Row 0 is the explicit preset's gains exactly.
    pub moves: [MpcReduced; QP_N_MAX],
    /// Per axis, the Hessian of J over that axis's N_u moves (M_xᵀC̃ᵀΨC̃M_x + Λ, eq. 35).
    pub hessian: [[[f32; QP_N_MAX]; QP_N_MAX]; 2],
}

/// Words of [`MpcQpGains::to_words`]: N_u, every move's reduced gains (20 floats each), the
/// two Hessians.
pub const QP_GAIN_WORDS: usize = 1 + 20 * QP_N_MAX + 2 * QP_N_MAX * QP_N_MAX;

impl MpcQpGains {
    /// The gains as the wire carries them (the PIL link's `G` message): N_u, then each move's
    /// K_sp, K_x, K_v row by row, then the x and the y Hessian row by row, floats as their
    /// bits, so the image runs the very gains the host does.
    pub fn to_words(&self) -> [u32; QP_GAIN_WORDS] {
        let mut w = [0u32; QP_GAIN_WORDS];
        w[0] = self.n_u as u32;
        let mut i = 1;
        let mut put = |v: f32| {
            w[i] = v.to_bits();
            i += 1;
        };
        for m in &self.moves {
            m.k_sp.iter().flatten().for_each(|&v| put(v));
            m.k_x.iter().flatten().for_each(|&v| put(v));
            m.k_v.iter().flatten().for_each(|&v| put(v));
        }
        self.hessian
            .iter()
            .flatten()
            .flatten()
            .for_each(|&v| put(v));
        w
    }

    /// Reads [`MpcQpGains::to_words`]; `None` unless exactly [`QP_GAIN_WORDS`] words with
    /// N_u in 1 ..= [`QP_N_MAX`].
    pub fn from_words(words: &[u32]) -> Option<MpcQpGains> {
        let w: &[u32; QP_GAIN_WORDS] = words.try_into().ok()?;
        let n_u = w[0] as usize;
        if !(1..=QP_N_MAX).contains(&n_u) {
            return None;
        }
        let mut f = w[1..].iter().map(|&b| f32::from_bits(b));
        let mut next = || f.next().unwrap_or(0.0);
        let zero = MpcReduced {
            k_sp: [[0.0; 2]; 2],
            k_x: [[0.0; 4]; 2],
            k_v: [[0.0; 4]; 2],
        };
        let mut g = MpcQpGains {
            n_u,
            moves: [zero; QP_N_MAX],
            hessian: [[[0.0; QP_N_MAX]; QP_N_MAX]; 2],
        };
        for m in g.moves.iter_mut() {
            m.k_sp.iter_mut().flatten().for_each(|v| *v = next());
            m.k_x.iter_mut().flatten().for_each(|v| *v = next());
            m.k_v.iter_mut().flatten().for_each(|v| *v = next());
        }
        g.hessian
            .iter_mut()
            .flatten()
            .flatten()
            .for_each(|v| *v = next());
        Some(g)
    }
}

/// What the last period's solve did, per axis, for the studies; with the unconstrained
/// optimum and u(k−1), [`axis_problem`] rebuilds the problem solved.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct QpReport {
    /// The unconstrained optimum broke a limit, so a QP was solved.
    pub solved: [bool; 2],
    /// Active-set changes made.
    pub steps: [u32; 2],
    /// The solve fell back on the explicit move (step cap, crossed limits, a bad number).
    pub fell_back: [bool; 2],
    /// The unconstrained optimum Δu* over the control horizon, per axis.
    pub unconstrained: [[f32; QP_N_MAX]; 2],
    /// u(k−1).
    pub u_prev: [f32; 2],
}

/// The constrained MPC law.
#[derive(Clone, Copy, Debug)]
pub struct ConstrainedMpc {
    explicit: ExplicitMpc,
    gains: MpcQpGains,
    last: QpReport,
}

impl ConstrainedMpc {
    /// The law of `gains`, no disturbance seen yet.
    pub fn new(gains: MpcQpGains) -> ConstrainedMpc {
        ConstrainedMpc {
            explicit: ExplicitMpc::new(MpcLaw::Reduced(gains.moves[0])),
            gains,
            last: QpReport::default(),
        }
    }

    /// What the last period's solve did.
    pub fn last_report(&self) -> QpReport {
        self.last
    }
}

/// Whether the moves `z` of one axis break a limit: a move beyond Δu's, or the input they
/// add up to beyond u's.
fn breaks_a_limit(z: &[f32; QP_N_MAX], n_u: usize, u_prev: f32, c: &Constraints, a: usize) -> bool {
    let mut u = u_prev;
    for &dz in z.iter().take(n_u) {
        u += dz;
        if dz < c.du_min[a] - LIMIT_TOLERANCE_RAD
            || dz > c.du_max[a] + LIMIT_TOLERANCE_RAD
            || u < c.u_min[a] - LIMIT_TOLERANCE_RAD
            || u > c.u_max[a] + LIMIT_TOLERANCE_RAD
        {
            return true;
        }
    }
    false
}

/// The QP of axis `a`: J's Hessian, g = −H Δu* (so that `z0` = Δu* is its unconstrained
/// optimum), the Δu rows and the cumulative u rows.
pub fn axis_problem(
    g: &MpcQpGains,
    z0: &[f32; QP_N_MAX],
    u_prev: f32,
    c: &Constraints,
    a: usize,
) -> Qp {
    let n = g.n_u.clamp(1, QP_N_MAX);
    let mut qp = Qp::new(n);
    qp.h = g.hessian[a];
    for (g, h_row) in qp.g.iter_mut().zip(qp.h.iter()).take(n) {
        let mut s = 0.0;
        for (h, z) in h_row.iter().zip(z0.iter()).take(n) {
            s -= h * z;
        }
        *g = s;
    }
    let mut row = [0.0f32; QP_N_MAX];
    for j in 0..n {
        let mut unit = [0.0f32; QP_N_MAX];
        unit[j] = 1.0;
        qp.push_row(&unit[..n], c.du_min[a], c.du_max[a]);
        row[j] = 1.0;
        qp.push_row(&row[..n], c.u_min[a] - u_prev, c.u_max[a] - u_prev);
    }
    qp
}

impl ControlLaw for ConstrainedMpc {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let (inputs, b_u) = self.explicit.period_inputs(i)?;
        let n_u = self.gains.n_u.clamp(1, QP_N_MAX);
        // Δu* for every move, per axis; row 0 is eq. 34 as the explicit law computes it.
        let mut z = [[0.0f32; QP_N_MAX]; 2];
        for (j, gains) in self.gains.moves.iter().enumerate().take(n_u) {
            let m = explicit_move_given_bu(
                &MpcLaw::Reduced(*gains),
                i.model,
                &inputs,
                &b_u,
                i.decoupled,
            );
            z[0][j] = m[0];
            z[1][j] = m[1];
        }
        let mut out = [z[0][0], z[1][0]];
        self.last = QpReport {
            unconstrained: z,
            u_prev: i.u_prev,
            ..QpReport::default()
        };
        for a in 0..2 {
            if !breaks_a_limit(&z[a], n_u, i.u_prev[a], i.constraints, a) {
                continue;
            }
            let qp = axis_problem(&self.gains, &z[a], i.u_prev[a], i.constraints, a);
            let s = solve(&qp, &z[a], LIMIT_TOLERANCE_RAD, MAX_QP_STEPS);
            self.last.solved[a] = true;
            self.last.steps[a] = s.steps;
            if s.status == QpStatus::Optimal {
                out[a] = s.z[0];
            } else {
                self.last.fell_back[a] = true;
            }
        }
        Some(Action::Move(out))
    }

    fn reset(&mut self) {
        self.explicit.reset();
        self.last = QpReport::default();
    }

    fn is_decoupled(&self) -> bool {
        self.gains
            .moves
            .iter()
            .take(self.gains.n_u.clamp(1, QP_N_MAX))
            .all(|m| law_is_decoupled(&MpcLaw::Reduced(*m)))
    }
}
