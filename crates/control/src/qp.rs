//! A small dense quadratic programme solved exactly: minimise ½ zᵀ H z + gᵀ z subject to
//! lᵢ ≤ aᵢᵀ z ≤ uᵢ, with H symmetric positive definite — the condensed MPC problem of eq. 26-33
//! with its limits on every move of the control horizon, which the paper replaces by the
//! explicit law and a projection (eq. 34-36).
//!
//! The method is Goldfarb and Idnani's dual active set ("A numerically stable dual method for
//! solving strictly convex quadratic programs", Math. Programming 27, 1983), as in quadprog:
//! it starts at the unconstrained optimum, adds the most violated constraint, and drops one
//! whose multiplier would turn negative, keeping the factors J = L⁻ᵀ Q and R of the active
//! normals up to date by Givens rotations. Each change of the active set keeps the dual
//! feasible and raises the objective, so it ends in finitely many steps at the exact optimum
//! (up to rounding). An MPC of the paper's sizes ends in a handful; the step count is capped,
//! and a capped or failed solve says so ([`QpStatus`]) for the caller to fall back on.
//!
//! `no_std`, no allocation, no panic whatever the numbers: sizes are clipped to the capacities
//! ([`QP_N_MAX`], [`QP_ROWS_MAX`]), a non-finite or indefinite H is refused, an infinite bound
//! is a side that never binds.

// Matrix factors are updated entry by entry, by row and column index; indices read best there.
#![allow(clippy::needless_range_loop)]

/// Most variables: the moves of one axis over the control horizon.
pub const QP_N_MAX: usize = 8;
/// Most two-sided constraint rows.
pub const QP_ROWS_MAX: usize = 16;
/// One-sided constraints: each row's lower and upper side.
const SIDES_MAX: usize = 2 * QP_ROWS_MAX;

/// The problem: minimise ½ zᵀ H z + gᵀ z subject to `lower[i] ≤ a[i]·z ≤ upper[i]` for the
/// first `rows` rows, in the first `n` variables. A side at ±∞ never binds.
#[derive(Clone, Copy, Debug)]
pub struct Qp {
    /// Variables used, at most [`QP_N_MAX`].
    pub n: usize,
    /// Constraint rows used, at most [`QP_ROWS_MAX`].
    pub rows: usize,
    /// The Hessian, symmetric positive definite (its lower triangle is read).
    pub h: [[f32; QP_N_MAX]; QP_N_MAX],
    /// The linear term.
    pub g: [f32; QP_N_MAX],
    /// The constraint rows aᵢ.
    pub a: [[f32; QP_N_MAX]; QP_ROWS_MAX],
    /// Each row's lower bound (−∞: none).
    pub lower: [f32; QP_ROWS_MAX],
    /// Each row's upper bound (+∞: none).
    pub upper: [f32; QP_ROWS_MAX],
}

impl Qp {
    /// A problem of `n` variables with H = I, g = 0 and no rows, to fill in.
    pub fn new(n: usize) -> Qp {
        let mut h = [[0.0; QP_N_MAX]; QP_N_MAX];
        for (i, row) in h.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        Qp {
            n: n.min(QP_N_MAX),
            rows: 0,
            h,
            g: [0.0; QP_N_MAX],
            a: [[0.0; QP_N_MAX]; QP_ROWS_MAX],
            lower: [f32::NEG_INFINITY; QP_ROWS_MAX],
            upper: [f32::INFINITY; QP_ROWS_MAX],
        }
    }

    /// Appends the row `lower ≤ a·z ≤ upper`; false (and nothing added) when the rows are full.
    pub fn push_row(&mut self, a: &[f32], lower: f32, upper: f32) -> bool {
        if self.rows >= QP_ROWS_MAX {
            return false;
        }
        let r = self.rows;
        self.a[r] = [0.0; QP_N_MAX];
        for (dst, src) in self.a[r].iter_mut().zip(a.iter()).take(self.n) {
            *dst = *src;
        }
        self.lower[r] = lower;
        self.upper[r] = upper;
        self.rows += 1;
        true
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// The optimum: every row holds (within the tolerance) and every multiplier has its sign.
    Optimal,
    /// The step cap was reached first; `z` is the last iterate, which may break a row.
    StepLimit,
    /// No point meets every row (or the active normals became dependent).
    Infeasible,
    /// H is not positive definite, or a number of the problem is not finite.
    BadProblem,
}

/// The answer of [`solve`].
#[derive(Clone, Copy, Debug)]
pub struct QpSolution {
    /// How the solve ended; `z` is the optimum only for [`QpStatus::Optimal`].
    pub status: QpStatus,
    /// The point reached.
    pub z: [f32; QP_N_MAX],
    /// Each row's multiplier yᵢ, with H z + g = Σ yᵢ aᵢ: positive where the lower side binds,
    /// negative where the upper side binds, zero where neither does.
    pub y: [f32; QP_ROWS_MAX],
    /// Changes of the active set made: constraints added plus constraints dropped.
    pub steps: u32,
}

/// A side of a row: its normal is +aᵢ (lower, aᵢ·z − lᵢ ≥ 0) or −aᵢ (upper, uᵢ − aᵢ·z ≥ 0).
#[derive(Clone, Copy)]
struct Side(usize);

impl Side {
    fn row(self) -> usize {
        self.0 / 2
    }
    fn is_upper(self) -> bool {
        self.0 % 2 == 1
    }
    /// The slack aᵢ·z − lᵢ or uᵢ − aᵢ·z: negative where the side is broken.
    fn slack(self, qp: &Qp, z: &[f32; QP_N_MAX]) -> f32 {
        let az = dot(&qp.a[self.row()], z, qp.n);
        if self.is_upper() {
            qp.upper[self.row()] - az
        } else {
            az - qp.lower[self.row()]
        }
    }
    fn bound(self, qp: &Qp) -> f32 {
        if self.is_upper() {
            qp.upper[self.row()]
        } else {
            qp.lower[self.row()]
        }
    }
    fn normal(self, qp: &Qp) -> [f32; QP_N_MAX] {
        let mut n = qp.a[self.row()];
        if self.is_upper() {
            for v in n.iter_mut() {
                *v = -*v;
            }
        }
        n
    }
}

fn dot(a: &[f32; QP_N_MAX], b: &[f32; QP_N_MAX], n: usize) -> f32 {
    let mut s = 0.0;
    for i in 0..n {
        s += a[i] * b[i];
    }
    s
}

/// √(a² + b²): the rotations' entries are far from f32's overflow (a QP of moves in radians
/// and a Hessian of tens), so the plain form serves, at a fraction of `hypotf`'s cost.
fn hypot(a: f32, b: f32) -> f32 {
    libm::sqrtf(a * a + b * b)
}

/// The problem's unconstrained optimum −H⁻¹ g, or `None` when H is not positive definite.
pub fn unconstrained_optimum(qp: &Qp) -> Option<[f32; QP_N_MAX]> {
    let j = inverse_factor(qp)?;
    // z = −J Jᵀ g.
    let n = qp.n.min(QP_N_MAX);
    let mut jt_g = [0.0f32; QP_N_MAX];
    for (c, v) in jt_g.iter_mut().enumerate().take(n) {
        for r in 0..n {
            *v += j[r][c] * qp.g[r];
        }
    }
    let mut z = [0.0f32; QP_N_MAX];
    for (r, v) in z.iter_mut().enumerate().take(n) {
        for c in 0..n {
            *v -= j[r][c] * jt_g[c];
        }
    }
    Some(z)
}

/// J = L⁻ᵀ for the Cholesky factor H = L Lᵀ (upper triangular), so that J Jᵀ = H⁻¹.
fn inverse_factor(qp: &Qp) -> Option<[[f32; QP_N_MAX]; QP_N_MAX]> {
    let n = qp.n.min(QP_N_MAX);
    let mut l = [[0.0f32; QP_N_MAX]; QP_N_MAX];
    for i in 0..n {
        for k in 0..=i {
            let mut s = qp.h[i][k];
            for p in 0..k {
                s -= l[i][p] * l[k][p];
            }
            if i == k {
                // Refuses NaN too.
                if !(s.is_finite() && s > 0.0) {
                    return None;
                }
                l[i][i] = libm::sqrtf(s);
            } else {
                l[i][k] = s / l[k][k];
            }
        }
    }
    // L⁻¹ by forward substitution, column by column; J is its transpose.
    let mut j = [[0.0f32; QP_N_MAX]; QP_N_MAX];
    for c in 0..n {
        for r in c..n {
            let mut s = if r == c { 1.0 } else { 0.0 };
            for p in c..r {
                s -= l[r][p] * j[c][p];
            }
            j[c][r] = s / l[r][r];
        }
    }
    if j.iter().flatten().all(|v| v.is_finite()) {
        Some(j)
    } else {
        None
    }
}

/// Solves `qp` from its unconstrained optimum `z0` (−H⁻¹ g: the caller's explicit law, or
/// [`unconstrained_optimum`]), changing the active set at most `max_steps` times. A side is
/// broken when its slack is below −`tolerance`. When `z0` breaks no side it is returned as it
/// is, bit for bit, with no step made.
///
/// Never inlined: every image then runs the one body whose pieces `tick_bench_qp_worst`
/// measures for the bound on its cost (and it is the faster layout on the M4).
#[inline(never)]
pub fn solve(qp: &Qp, z0: &[f32; QP_N_MAX], tolerance: f32, max_steps: u32) -> QpSolution {
    let mut out = QpSolution {
        status: QpStatus::BadProblem,
        z: *z0,
        y: [0.0; QP_ROWS_MAX],
        steps: 0,
    };
    let n = qp.n.min(QP_N_MAX);
    let rows = qp.rows.min(QP_ROWS_MAX);
    let finite_problem = z0.iter().take(n).all(|v| v.is_finite())
        && qp.g.iter().take(n).all(|v| v.is_finite())
        && qp.a.iter().take(rows).flatten().all(|v| v.is_finite())
        && (0..rows).all(|i| !qp.lower[i].is_nan() && !qp.upper[i].is_nan());
    if !finite_problem {
        return out;
    }
    let Some(mut j) = inverse_factor(qp) else {
        return out;
    };
    // The active set: sides active[0..q] with multipliers u[0..q] ≥ 0, the side being added
    // at index q; R (upper triangular, q×q) with J's first q columns spans their normals.
    let mut active = [Side(0); SIDES_MAX + 1];
    let mut u = [0.0f32; SIDES_MAX + 1];
    let mut r = [[0.0f32; QP_N_MAX]; QP_N_MAX];
    let mut r_norm = 1.0f32;
    let mut q = 0usize;
    let mut is_active = [false; SIDES_MAX];
    let mut z = *z0;
    let sides = 2 * rows;

    loop {
        // The most broken side that is not active, by slack.
        let mut worst: Option<(Side, f32)> = None;
        for k in 0..sides {
            let side = Side(k);
            if is_active[k] || side.bound(qp).is_infinite() {
                continue;
            }
            let s = side.slack(qp, &z);
            if s < -tolerance && worst.is_none_or(|(_, w)| s < w) {
                worst = Some((side, s));
            }
        }
        let Some((p, _)) = worst else {
            out.status = QpStatus::Optimal;
            break;
        };
        let np = p.normal(qp);
        active[q] = p;
        u[q] = 0.0;
        // Add p, dropping the sides that block it, until it is active.
        loop {
            if out.steps >= max_steps {
                out.status = QpStatus::StepLimit;
                out.z = z;
                return out;
            }
            // d = Jᵀ n_p; the primal step direction is the part of J d outside the active
            // span, the dual one R⁻¹ d over the active sides.
            let mut d = [0.0f32; QP_N_MAX];
            for (c, dc) in d.iter_mut().enumerate().take(n) {
                for row in 0..n {
                    *dc += j[row][c] * np[row];
                }
            }
            let mut step = [0.0f32; QP_N_MAX];
            for (row, s) in step.iter_mut().enumerate().take(n) {
                for c in q..n {
                    *s += j[row][c] * d[c];
                }
            }
            let mut dual = [0.0f32; QP_N_MAX];
            for i in (0..q).rev() {
                let mut s = d[i];
                for k in i + 1..q {
                    s -= r[i][k] * dual[k];
                }
                dual[i] = s / r[i][i];
            }
            // t1: the longest step that keeps the active multipliers ≥ 0 (which one blocks).
            let mut t1 = f32::INFINITY;
            let mut blocking = 0usize;
            for i in 0..q {
                if dual[i] > 0.0 && u[i] / dual[i] < t1 {
                    t1 = u[i] / dual[i];
                    blocking = i;
                }
            }
            // t2: the step that makes p's slack zero.
            let curvature = dot(&step, &np, n);
            let t2 = if dot(&step, &step, n) > f32::EPSILON * f32::EPSILON && curvature > 0.0 {
                -p.slack(qp, &z) / curvature
            } else {
                f32::INFINITY
            };
            let t = t1.min(t2);
            if !t.is_finite() {
                out.status = QpStatus::Infeasible;
                out.z = z;
                return out;
            }
            for i in 0..q {
                u[i] -= t * dual[i];
            }
            u[q] += t;
            if t2.is_finite() {
                for (zi, si) in z.iter_mut().zip(step.iter()).take(n) {
                    *zi += t * si;
                }
            }
            out.steps += 1;
            if t2.is_finite() && t2 <= t1 {
                // Full step: p joins the active set.
                if !add_side(&mut j, &mut r, &mut r_norm, &mut d, q, n) {
                    out.status = QpStatus::Infeasible;
                    out.z = z;
                    return out;
                }
                is_active[p.0] = true;
                q += 1;
                break;
            }
            // Partial step: the blocking side leaves, and p is tried again.
            is_active[active[blocking].0] = false;
            drop_side(&mut j, &mut r, &mut active, &mut u, blocking, q, n);
            q -= 1;
        }
    }
    out.z = z;
    for i in 0..q {
        let side = active[i];
        out.y[side.row()] += if side.is_upper() { -u[i] } else { u[i] };
    }
    out
}

/// Rotates J so that its column q carries the new normal's part outside the active span and
/// the columns after it none, and appends d's first q + 1 entries to R as its column q.
/// False when the normal lies in the active span (the active set would become dependent).
fn add_side(
    j: &mut [[f32; QP_N_MAX]; QP_N_MAX],
    r: &mut [[f32; QP_N_MAX]; QP_N_MAX],
    r_norm: &mut f32,
    d: &mut [f32; QP_N_MAX],
    q: usize,
    n: usize,
) -> bool {
    if q >= n {
        return false;
    }
    for c in (q + 1..n).rev() {
        let (cc, ss) = (d[c - 1], d[c]);
        let h = hypot(cc, ss);
        if h == 0.0 {
            continue;
        }
        d[c] = 0.0;
        let (mut cc, mut ss) = (cc / h, ss / h);
        if cc < 0.0 {
            cc = -cc;
            ss = -ss;
            d[c - 1] = -h;
        } else {
            d[c - 1] = h;
        }
        let xny = ss / (1.0 + cc);
        for row in j.iter_mut().take(n) {
            let (t1, t2) = (row[c - 1], row[c]);
            row[c - 1] = t1 * cc + t2 * ss;
            row[c] = xny * (t1 + row[c - 1]) - t2;
        }
    }
    for i in 0..=q {
        r[i][q] = d[i];
    }
    if libm::fabsf(d[q]) <= f32::EPSILON * *r_norm {
        return false;
    }
    *r_norm = r_norm.max(libm::fabsf(d[q]));
    true
}

/// Removes the active side at index `k` of q (with its multiplier and R's column; the side
/// being added, at index q, moves down with them) and restores R's triangle by rotations,
/// applied to J's columns too.
fn drop_side(
    j: &mut [[f32; QP_N_MAX]; QP_N_MAX],
    r: &mut [[f32; QP_N_MAX]; QP_N_MAX],
    active: &mut [Side; SIDES_MAX + 1],
    u: &mut [f32; SIDES_MAX + 1],
    k: usize,
    q: usize,
    n: usize,
) {
    for i in k..q {
        active[i] = active[i + 1];
        u[i] = u[i + 1];
        if i + 1 < q {
            for row in r.iter_mut().take(n) {
                row[i] = row[i + 1];
            }
        }
    }
    u[q] = 0.0;
    for row in r.iter_mut().take(n) {
        row[q - 1] = 0.0;
    }
    let q = q - 1;
    for c in k..q {
        let (cc, ss) = (r[c][c], r[c + 1][c]);
        let h = hypot(cc, ss);
        if h == 0.0 {
            continue;
        }
        let (mut cc, mut ss) = (cc / h, ss / h);
        r[c + 1][c] = 0.0;
        if cc < 0.0 {
            r[c][c] = -h;
            cc = -cc;
            ss = -ss;
        } else {
            r[c][c] = h;
        }
        let xny = ss / (1.0 + cc);
        for col in c + 1..q {
            let (t1, t2) = (r[c][col], r[c + 1][col]);
            r[c][col] = t1 * cc + t2 * ss;
            r[c + 1][col] = xny * (t1 + r[c][col]) - t2;
        }
        for row in j.iter_mut().take(n) {
            let (t1, t2) = (row[c], row[c + 1]);
            row[c] = t1 * cc + t2 * ss;
            row[c + 1] = xny * (row[c] + t1) - t2;
        }
    }
}
