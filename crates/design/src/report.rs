//! The `ballplate design` report: JSON (serde) and a short text rendering.
//!
//! JSON contract (DESIGN.md): `preset`, `kind`, `ts`, `model` {`a`, `b`, `c`} row-major, and
//! per kind — state feedback: `k` (2×4), `closed_loop_poles`; MPC: `k_nu` (2×2N), `n`, `nu`,
//! `lambda`, `psi`, `reduced` {`k_sp`, `k_x`, `k_v`} (the equivalent gains of eq. 34 for a
//! constant set-point), `closed_loop_poles` of the unconstrained loop with exact state; PID:
//! `k`, `ti`, `td` per axis [x, y] (`ti` is `null` for no integral action). State feedback and
//! MPC also: `step_overshoot_pct` [x, y], the unconstrained loop's overshoot of a set-point step
//! on the design model with exact state (`crate::step_response`). Always: `kalman`.

use std::fmt;

use nalgebra::DMatrix;
use serde::Serialize;

use crate::presets::{ControllerDesign, Design, StateFeedbackMethod};

/// Row-major matrix.
pub type Rows = Vec<Vec<f64>>;

fn rows(m: &DMatrix<f64>) -> Rows {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn poles(p: &[(f64, f64)]) -> Vec<[f64; 2]> {
    p.iter().map(|&(re, im)| [re, im]).collect()
}

/// `k`: a 2×4 matrix for state feedback, one gain per axis for PID.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Gain {
    Matrix(Rows),
    PerAxis(Vec<f64>),
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelReport {
    pub a: Rows,
    pub b: Rows,
    pub c: Rows,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReducedReport {
    pub k_sp: Rows,
    pub k_x: Rows,
    pub k_v: Rows,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KalmanReport {
    /// Gain of x̂ = x⁻ + L (y − C x⁻), 4×2.
    pub l: Rows,
    pub sigma_a: f64,
    pub sigma_y: f64,
    /// eig((I − L C) A).
    pub poles: Vec<[f64; 2]>,
}

/// One object for `ballplate design --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignReport {
    pub preset: String,
    /// "pid", "state_feedback" or "mpc".
    pub kind: String,
    pub ts: f64,
    /// "zoh" or "euler".
    pub discretisation: String,
    pub model: ModelReport,
    /// State feedback: "place" or "dlqr".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<Gain>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ti: Option<Vec<Option<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub td: Option<Vec<f64>>,
    /// LQR1: the requested poles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placed_poles: Option<Vec<[f64; 2]>>,
    /// LQR2/3: diagonals of Q and R.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub r: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop_poles: Option<Vec<[f64; 2]>>,
    /// Overshoot [x, y] in % of a set-point step on the design model, state exact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_overshoot_pct: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nu: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_nu: Option<Rows>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduced: Option<ReducedReport>,
    /// MPC: "reduced" or "literal" — the form put into the loop configuration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mpc_form: Option<String>,
    pub kalman: KalmanReport,
}

impl DesignReport {
    pub fn new(d: &Design) -> DesignReport {
        let mut r = DesignReport {
            preset: d.name().into(),
            kind: d.kind().name().into(),
            ts: d.ts,
            discretisation: d.discretisation.name().into(),
            model: ModelReport {
                a: rows(&d.model.a),
                b: rows(&d.model.b),
                c: rows(&d.model.c),
            },
            method: None,
            k: None,
            ti: None,
            td: None,
            placed_poles: None,
            q: None,
            r: None,
            closed_loop_poles: None,
            step_overshoot_pct: crate::step_response::step_overshoot_pct(d),
            n: None,
            nu: None,
            lambda: None,
            psi: None,
            k_nu: None,
            reduced: None,
            mpc_form: None,
            kalman: KalmanReport {
                l: rows(&d.kalman.l),
                sigma_a: d.kalman.noise.sigma_a,
                sigma_y: d.kalman.noise.sigma_y,
                poles: poles(&d.kalman.poles),
            },
        };
        match &d.controller {
            ControllerDesign::Pid { axes } => {
                r.k = Some(Gain::PerAxis(axes.iter().map(|a| a.k).collect()));
                r.ti = Some(
                    axes.iter()
                        .map(|a| a.ti.is_finite().then_some(a.ti))
                        .collect(),
                );
                r.td = Some(axes.iter().map(|a| a.td).collect());
            }
            ControllerDesign::StateFeedback {
                k,
                method,
                closed_loop_poles,
            } => {
                r.k = Some(Gain::Matrix(rows(k)));
                r.closed_loop_poles = Some(poles(closed_loop_poles));
                match method {
                    StateFeedbackMethod::Place { poles: p } => {
                        r.method = Some("place".into());
                        r.placed_poles = Some(poles(p));
                    }
                    StateFeedbackMethod::Lqr { q, r: rr } => {
                        r.method = Some("dlqr".into());
                        r.q = Some(q.diagonal().iter().copied().collect());
                        r.r = Some(rr.diagonal().iter().copied().collect());
                    }
                }
            }
            ControllerDesign::Mpc {
                n,
                nu,
                psi,
                lambda,
                k_nu,
                reduced,
                form,
                closed_loop_poles,
            } => {
                r.n = Some(*n);
                r.nu = Some(*nu);
                r.psi = Some(psi.to_vec());
                r.lambda = Some(lambda.to_vec());
                r.k_nu = Some(rows(k_nu));
                r.reduced = Some(ReducedReport {
                    k_sp: rows(&reduced.k_sp),
                    k_x: rows(&reduced.k_x),
                    k_v: rows(&reduced.k_v),
                });
                r.mpc_form = Some(form.name().into());
                r.closed_loop_poles = Some(poles(closed_loop_poles));
            }
        }
        r
    }
}

impl Design {
    /// The report of this design.
    pub fn report(&self) -> DesignReport {
        DesignReport::new(self)
    }
}

fn write_matrix(f: &mut fmt::Formatter<'_>, name: &str, m: &Rows) -> fmt::Result {
    writeln!(f, "{name} =")?;
    for row in m {
        write!(f, "  [")?;
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{v:10.4}")?;
        }
        writeln!(f, "]")?;
    }
    Ok(())
}

fn write_poles(f: &mut fmt::Formatter<'_>, name: &str, p: &[[f64; 2]]) -> fmt::Result {
    write!(f, "{name}:")?;
    for [re, im] in p {
        let sign = if *im < 0.0 { '-' } else { '+' };
        write!(f, " {re:.4}{sign}{:.4}i", im.abs())?;
    }
    writeln!(f)
}

/// Short human-readable rendering: model, gains, poles. K_nu is summarised, not printed.
impl fmt::Display for DesignReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "preset {} ({}), T_s = {} s, {} model",
            self.preset, self.kind, self.ts, self.discretisation
        )?;
        write_matrix(f, "A", &self.model.a)?;
        write_matrix(f, "B", &self.model.b)?;
        match &self.k {
            Some(Gain::Matrix(k)) => {
                if let Some(m) = &self.method {
                    writeln!(f, "method: {m}")?;
                }
                if let (Some(q), Some(r)) = (&self.q, &self.r) {
                    writeln!(f, "Q = diag{q:?}, R = diag{r:?}")?;
                }
                write_matrix(f, "K", k)?;
            }
            Some(Gain::PerAxis(k)) => {
                let ti = self.ti.clone().unwrap_or_default();
                let td = self.td.clone().unwrap_or_default();
                for (i, axis) in ["x", "y"].iter().enumerate() {
                    let ti = match ti.get(i).copied().flatten() {
                        Some(t) => format!("{t} s"),
                        None => "inf".into(),
                    };
                    writeln!(
                        f,
                        "{axis}: K = {} deg/mm, T_i = {ti}, T_d = {} s",
                        k[i],
                        td.get(i).copied().unwrap_or(0.0)
                    )?;
                }
            }
            None => {}
        }
        if let (Some(n), Some(nu)) = (self.n, self.nu) {
            writeln!(
                f,
                "N = {n}, N_u = {nu}, psi = {:?}, lambda = {:?}, online form: {}",
                self.psi.clone().unwrap_or_default(),
                self.lambda.clone().unwrap_or_default(),
                self.mpc_form.clone().unwrap_or_default()
            )?;
            if let Some(k_nu) = &self.k_nu {
                let cols = k_nu.first().map_or(0, |r| r.len());
                writeln!(f, "K_nu: {}x{cols}", k_nu.len())?;
            }
            if let Some(red) = &self.reduced {
                write_matrix(f, "K_sp", &red.k_sp)?;
                write_matrix(f, "K_x", &red.k_x)?;
                write_matrix(f, "K_v", &red.k_v)?;
            }
        }
        if let Some(p) = &self.closed_loop_poles {
            write_poles(f, "closed-loop poles", p)?;
        }
        if let Some([x, y]) = self.step_overshoot_pct {
            writeln!(
                f,
                "set-point step on the design model (state exact): overshoot {x:.1} / {y:.1} %"
            )?;
        }
        write_matrix(f, "Kalman L", &self.kalman.l)?;
        write_poles(f, "estimator poles", &self.kalman.poles)
    }
}
