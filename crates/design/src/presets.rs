//! The paper's ten controllers and the one entry point that designs any of them.

use std::fmt;
use std::str::FromStr;

use ballplate_control::{
    Constraints, ControllerGains, FilterConfig, KalmanConfig, LoopConfig, MpcLaw, PanelCalibration,
    PidAxis, PidDerivative, PidGains, PidIntegral, PwmScaling, StateFeedbackGains, Supervision,
};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::discretise::{DiscreteModel, Discretisation, discretise};
use crate::error::{DesignError, Result};
use crate::kalman::{KalmanDesign, KalmanNoise, kalman};
use crate::lqr::dlqr;
use crate::mpc::{MpcReducedGains, mpc};
use crate::place::{closed_loop_poles, place};
use crate::plant::{Geometry, continuous_model};

/// One of the paper's controllers (§5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    P,
    Pi,
    Pd,
    Pid,
    Lqr1,
    Lqr2,
    Lqr3,
    Mpc1,
    Mpc2,
    Mpc3,
}

/// The three families of controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    Pid,
    StateFeedback,
    Mpc,
}

impl ControllerKind {
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Pid => "pid",
            ControllerKind::StateFeedback => "state_feedback",
            ControllerKind::Mpc => "mpc",
        }
    }
}

impl Preset {
    pub const ALL: [Preset; 10] = [
        Preset::P,
        Preset::Pi,
        Preset::Pd,
        Preset::Pid,
        Preset::Lqr1,
        Preset::Lqr2,
        Preset::Lqr3,
        Preset::Mpc1,
        Preset::Mpc2,
        Preset::Mpc3,
    ];
    pub const NAMES: [&'static str; 10] = [
        "p", "pi", "pd", "pid", "lqr1", "lqr2", "lqr3", "mpc1", "mpc2", "mpc3",
    ];

    pub fn name(self) -> &'static str {
        Self::NAMES[Self::ALL.iter().position(|&p| p == self).unwrap_or(0)]
    }

    /// The preset of that name (ASCII case ignored); the error lists the valid names.
    pub fn from_name(name: &str) -> Result<Preset> {
        let lower = name.trim().to_ascii_lowercase();
        Self::NAMES
            .iter()
            .position(|&n| n == lower)
            .map(|i| Self::ALL[i])
            .ok_or_else(|| DesignError::UnknownPreset { name: name.into() })
    }

    pub fn kind(self) -> ControllerKind {
        match self {
            Preset::P | Preset::Pi | Preset::Pd | Preset::Pid => ControllerKind::Pid,
            Preset::Lqr1 | Preset::Lqr2 | Preset::Lqr3 => ControllerKind::StateFeedback,
            Preset::Mpc1 | Preset::Mpc2 | Preset::Mpc3 => ControllerKind::Mpc,
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = DesignError;
    fn from_str(s: &str) -> Result<Preset> {
        Preset::from_name(s)
    }
}

/// One PID axis in the paper's units: error in mm, output in degrees, T_i and T_d in s.
/// `ti = f64::INFINITY` means no integral action, `td = 0` no derivative action.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PidAxisSettings {
    pub k: f64,
    pub ti: f64,
    pub td: f64,
}

impl PidAxisSettings {
    pub const fn new(k: f64, ti: f64, td: f64) -> Self {
        PidAxisSettings { k, ti, td }
    }
}

/// Which form of eq. 34 goes into the loop configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MpcForm {
    /// K_sp, K_x, K_v: a few 2×2 and 2×4 products per period.
    #[default]
    Reduced,
    /// Ã, V, K_nu as the paper multiplies them online (N ≤ 80).
    Literal,
}

impl MpcForm {
    pub fn name(self) -> &'static str {
        match self {
            MpcForm::Reduced => "reduced",
            MpcForm::Literal => "literal",
        }
    }
}

/// Replacements for a preset's own settings. An override the preset does not use is an error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Overrides {
    /// MPC prediction horizon N.
    pub n: Option<usize>,
    /// MPC control horizon N_u.
    pub nu: Option<usize>,
    /// MPC move weights λ per input.
    pub lambda: Option<[f64; 2]>,
    /// MPC output weights ψ per output.
    pub psi: Option<[f64; 2]>,
    /// LQR2/3 state weights, diagonal of Q (SI: m, m/s).
    pub q: Option<[f64; 4]>,
    /// LQR2/3 input weights, diagonal of R (rad).
    pub r: Option<[f64; 2]>,
    /// LQR1 closed-loop poles [re, im]: two for x, then two for y.
    pub poles: Option<[[f64; 2]; 4]>,
    /// P/PI/PD/PID settings per axis.
    pub pid: Option<[PidAxisSettings; 2]>,
}

/// Everything a design may vary. `Default` is the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignOptions {
    pub geometry: Geometry,
    pub discretisation: Discretisation,
    /// Sampling time T_s, s (the paper: 50 ms).
    pub ts: f64,
    pub kalman: KalmanNoise,
    pub mpc_form: MpcForm,
    pub overrides: Overrides,
    /// Loop settings passed through to the [`LoopConfig`]; `None` = the paper's.
    pub calibration: Option<PanelCalibration>,
    pub filters: Option<FilterConfig>,
    pub constraints: Option<Constraints>,
    pub pwm: Option<PwmScaling>,
    /// The supervision rules; `None` = [`supervision_for`] at T_s.
    pub supervision: Option<Supervision>,
}

/// A ball unseen this long levels the plate: far beyond the panel's dropouts in normal
/// running (a bounce or a lost contact lasts a few 1 ms samples), and short beside the second
/// or more a ball takes to roll off a plate tilted a few degrees (chosen).
pub const LEVEL_AFTER_UNSEEN_S: f64 = 0.5;
/// An axis silent this long while the other reads is flagged dead (chosen: five periods at
/// 50 ms, so a dead axis is flagged well within a second).
pub const DEAD_AXIS_AFTER_S: f64 = 0.25;

/// The supervision limits in periods of `ts` for times in seconds (0 s turns a rule off; a
/// nonzero time is at least one period).
pub fn supervision_for(ts: f64, level_after_unseen_s: f64, dead_axis_after_s: f64) -> Supervision {
    let periods = |s: f64| {
        if s > 0.0 && ts > 0.0 {
            (s / ts).round().clamp(1.0, f64::from(u16::MAX)) as u16
        } else {
            0
        }
    };
    Supervision {
        level_after_unseen_periods: periods(level_after_unseen_s),
        dead_axis_after_periods: periods(dead_axis_after_s),
    }
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            geometry: Geometry::PAPER,
            discretisation: Discretisation::Zoh,
            ts: 0.05,
            kalman: KalmanNoise::DEFAULT,
            mpc_form: MpcForm::Reduced,
            overrides: Overrides::default(),
            calibration: None,
            filters: None,
            constraints: None,
            pwm: None,
            supervision: None,
        }
    }
}

/// The paper's settings (PAPER-FACTS.md).
pub mod paper {
    use super::PidAxisSettings;

    /// P alone cannot stabilise the ball (§5); we take PD's gains without T_d, so the P run
    /// shows the same loop gain with the damping removed.
    pub const P: [PidAxisSettings; 2] = [
        PidAxisSettings::new(0.09, f64::INFINITY, 0.0),
        PidAxisSettings::new(0.07, f64::INFINITY, 0.0),
    ];
    pub const PI: [PidAxisSettings; 2] = [
        PidAxisSettings::new(0.06, 5.0, 0.0),
        PidAxisSettings::new(0.06, 5.0, 0.0),
    ];
    pub const PD: [PidAxisSettings; 2] = [
        PidAxisSettings::new(0.09, f64::INFINITY, 0.6),
        PidAxisSettings::new(0.07, f64::INFINITY, 0.6),
    ];
    pub const PID: [PidAxisSettings; 2] = [
        PidAxisSettings::new(0.09, 1.5, 0.6),
        PidAxisSettings::new(0.08, 1.5, 0.6),
    ];
    /// LQR1: the poles the paper names, 0.9404 ± 0.0019i on both axes.
    pub const LQR1_POLES: [[f64; 2]; 4] = [
        [0.9404, 0.0019],
        [0.9404, -0.0019],
        [0.9404, 0.0019],
        [0.9404, -0.0019],
    ];
    /// LQR1's gain as printed, K_1.
    pub const K1: [[f64; 4]; 2] = [[1.3960, 2.3049, 0.0, 0.0], [0.0, 0.0, 1.1422, 1.8859]];
    /// LQR2's gain as printed, K_2.
    pub const K2: [[f64; 4]; 2] = [[2.4966, 2.2137, 0.0, 0.0], [0.0, 0.0, 2.4813, 1.9963]];
    /// LQR3's gain as printed.
    pub const K3: [[f64; 4]; 2] = [[3.6104, 2.6621, 0.0, 0.0], [0.0, 0.0, 3.5837, 2.3991]];
    pub const LQR2_Q: [f64; 4] = [7.0, 0.0, 7.0, 0.0];
    pub const LQR3_Q: [f64; 4] = [15.0, 0.0, 15.0, 0.0];
    pub const LQR_R: [f64; 2] = [1.0, 1.0];
    pub const MPC_N: usize = 40;
    pub const MPC_NU: usize = 5;
    pub const MPC_PSI: [f64; 2] = [1.0, 1.0];
    pub const MPC1_LAMBDA: [f64; 2] = [0.35, 1.1];
    pub const MPC2_LAMBDA: [f64; 2] = [500.0, 500.0];
    pub const MPC3_LAMBDA: [f64; 2] = [0.8, 5.0];
}

/// How a state-feedback gain was obtained.
#[derive(Clone, Debug, PartialEq)]
pub enum StateFeedbackMethod {
    /// Pole placement at these poles (LQR1).
    Place { poles: Vec<(f64, f64)> },
    /// dlqr with these weights (LQR2, LQR3).
    Lqr { q: DMatrix<f64>, r: DMatrix<f64> },
}

/// The designed controller, in f64.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerDesign {
    Pid {
        axes: [PidAxisSettings; 2],
    },
    StateFeedback {
        /// u = −K (x − x_sp), 2×4.
        k: DMatrix<f64>,
        method: StateFeedbackMethod,
        /// eig(A − B K).
        closed_loop_poles: Vec<(f64, f64)>,
    },
    Mpc {
        n: usize,
        nu: usize,
        psi: [f64; 2],
        lambda: [f64; 2],
        /// K_nu (eq. 35), 2 × 2N.
        k_nu: DMatrix<f64>,
        reduced: MpcReducedGains,
        form: MpcForm,
        /// Unconstrained loop with exact state (see `MpcReducedGains::closed_loop_poles`).
        closed_loop_poles: Vec<(f64, f64)>,
    },
}

/// A complete design: model, estimator, controller, and the loop settings around them.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    pub preset: Preset,
    pub ts: f64,
    pub geometry: Geometry,
    pub discretisation: Discretisation,
    pub model: DiscreteModel,
    pub kalman: KalmanDesign,
    pub controller: ControllerDesign,
    /// The controller's gains in the control crate's f32 form.
    pub gains: ControllerGains,
    pub calibration: PanelCalibration,
    pub filters: FilterConfig,
    pub constraints: Constraints,
    pub pwm: PwmScaling,
    pub supervision: Supervision,
}

fn inapplicable(name: &'static str, preset: Preset) -> DesignError {
    DesignError::InapplicableOverride {
        name,
        preset: preset.name(),
    }
}

fn check_overrides(preset: Preset, o: &Overrides) -> Result<()> {
    let kind = preset.kind();
    let used = |name: &'static str, given: bool, applies: bool| {
        if given && !applies {
            Err(inapplicable(name, preset))
        } else {
            Ok(())
        }
    };
    let mpc = kind == ControllerKind::Mpc;
    used("n", o.n.is_some(), mpc)?;
    used("nu", o.nu.is_some(), mpc)?;
    used("lambda", o.lambda.is_some(), mpc)?;
    used("psi", o.psi.is_some(), mpc)?;
    let lqr = matches!(preset, Preset::Lqr2 | Preset::Lqr3);
    used("q", o.q.is_some(), lqr)?;
    used("r", o.r.is_some(), lqr)?;
    used("poles", o.poles.is_some(), preset == Preset::Lqr1)?;
    used("pid", o.pid.is_some(), kind == ControllerKind::Pid)?;
    Ok(())
}

fn check_pid(axes: &[PidAxisSettings; 2]) -> Result<()> {
    for a in axes {
        if !a.k.is_finite() {
            return Err(DesignError::BadParameter {
                name: "pid.k",
                value: a.k,
                expected: "a finite gain",
            });
        }
        if a.ti.is_nan() || a.ti <= 0.0 {
            return Err(DesignError::BadParameter {
                name: "pid.ti",
                value: a.ti,
                expected: "an integral time > 0 s (infinity for no integral action)",
            });
        }
        if !(a.td.is_finite() && a.td >= 0.0) {
            return Err(DesignError::BadParameter {
                name: "pid.td",
                value: a.td,
                expected: "a finite derivative time >= 0 s",
            });
        }
    }
    Ok(())
}

/// Converts an f64 matrix into a fixed-size f32 array (the shapes are fixed by the plant).
pub(crate) fn to_f32<const R: usize, const C: usize>(m: &DMatrix<f64>) -> [[f32; C]; R] {
    assert_eq!(m.shape(), (R, C), "matrix shape");
    let mut out = [[0.0f32; C]; R];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = m[(r, c)] as f32;
        }
    }
    out
}

/// Designs the preset on the plant of `options`.
pub fn design(preset: Preset, options: &DesignOptions) -> Result<Design> {
    check_overrides(preset, &options.overrides)?;
    let cont = continuous_model(&options.geometry)?;
    let model = discretise(&cont, options.ts, options.discretisation)?;
    let kf = kalman(&model, &options.kalman)?;
    let o = &options.overrides;

    let (controller, gains) = match preset.kind() {
        ControllerKind::Pid => {
            let axes = o.pid.unwrap_or(match preset {
                Preset::P => paper::P,
                Preset::Pi => paper::PI,
                Preset::Pd => paper::PD,
                _ => paper::PID,
            });
            check_pid(&axes)?;
            let gains = ControllerGains::Pid(PidGains {
                axes: axes.map(|a| PidAxis {
                    k: a.k as f32,
                    ti: a.ti as f32,
                    td: a.td as f32,
                }),
                // The firmware's choice (§5); a scene asks for another reading.
                derivative: PidDerivative::Estimate,
                integral: PidIntegral::ConditionalIntegration,
            });
            (ControllerDesign::Pid { axes }, gains)
        }
        ControllerKind::StateFeedback => {
            let (k, method) = if preset == Preset::Lqr1 {
                let poles: Vec<(f64, f64)> = o
                    .poles
                    .unwrap_or(paper::LQR1_POLES)
                    .iter()
                    .map(|p| (p[0], p[1]))
                    .collect();
                (
                    place(&model.a, &model.b, &poles)?,
                    StateFeedbackMethod::Place { poles },
                )
            } else {
                let qd = o.q.unwrap_or(if preset == Preset::Lqr2 {
                    paper::LQR2_Q
                } else {
                    paper::LQR3_Q
                });
                let rd = o.r.unwrap_or(paper::LQR_R);
                let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&qd));
                let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&rd));
                (
                    dlqr(&model.a, &model.b, &q, &r)?,
                    StateFeedbackMethod::Lqr { q, r },
                )
            };
            let poles = closed_loop_poles(&model.a, &model.b, &k);
            let gains = ControllerGains::StateFeedback(StateFeedbackGains { k: to_f32(&k) });
            (
                ControllerDesign::StateFeedback {
                    k,
                    method,
                    closed_loop_poles: poles,
                },
                gains,
            )
        }
        ControllerKind::Mpc => {
            let n = o.n.unwrap_or(paper::MPC_N);
            let nu = o.nu.unwrap_or(paper::MPC_NU);
            let psi = o.psi.unwrap_or(paper::MPC_PSI);
            let lambda = o.lambda.unwrap_or(match preset {
                Preset::Mpc1 => paper::MPC1_LAMBDA,
                Preset::Mpc2 => paper::MPC2_LAMBDA,
                _ => paper::MPC3_LAMBDA,
            });
            let m = mpc(&model, n, nu, &psi, &lambda)?;
            let reduced = m.reduce();
            let law = match options.mpc_form {
                MpcForm::Reduced => MpcLaw::Reduced(reduced.to_control()?),
                MpcForm::Literal => MpcLaw::Literal(m.to_literal()?),
            };
            let poles = reduced.closed_loop_poles(&model.a, &model.b);
            (
                ControllerDesign::Mpc {
                    n,
                    nu,
                    psi,
                    lambda,
                    k_nu: m.k_nu,
                    reduced,
                    form: options.mpc_form,
                    closed_loop_poles: poles,
                },
                ControllerGains::Mpc(law),
            )
        }
    };

    Ok(Design {
        preset,
        ts: options.ts,
        geometry: options.geometry,
        discretisation: options.discretisation,
        model,
        kalman: kf,
        controller,
        gains,
        calibration: options.calibration.unwrap_or_else(PanelCalibration::paper),
        filters: options.filters.unwrap_or_else(FilterConfig::paper),
        constraints: options.constraints.unwrap_or_else(Constraints::paper),
        pwm: options.pwm.unwrap_or(PwmScaling::PAPER),
        supervision: options.supervision.unwrap_or_else(|| {
            supervision_for(options.ts, LEVEL_AFTER_UNSEEN_S, DEAD_AXIS_AFTER_S)
        }),
    })
}

/// [`design`] by preset name.
pub fn design_named(name: &str, options: &DesignOptions) -> Result<Design> {
    design(Preset::from_name(name)?, options)
}

impl Design {
    /// An MPC preset's horizons N, N_u and weights ψ, λ per axis; an error for another preset.
    pub fn mpc_settings(&self) -> Result<(usize, usize, [f64; 2], [f64; 2])> {
        match &self.controller {
            ControllerDesign::Mpc {
                n, nu, psi, lambda, ..
            } => Ok((*n, *nu, *psi, *lambda)),
            _ => Err(DesignError::DimensionMismatch {
                what: format!("{} is not an MPC preset", self.name()),
            }),
        }
    }

    pub fn name(&self) -> &'static str {
        self.preset.name()
    }

    pub fn kind(&self) -> ControllerKind {
        self.preset.kind()
    }

    /// The discrete model in the control crate's f32 form.
    pub fn control_model(&self) -> ballplate_control::DiscreteModel {
        ballplate_control::DiscreteModel {
            a: to_f32(&self.model.a),
            b: to_f32(&self.model.b),
            c: to_f32(&self.model.c),
            ts: self.ts as f32,
        }
    }

    /// Everything the control loop needs, in f32.
    pub fn to_loop_config(&self) -> LoopConfig {
        LoopConfig {
            model: self.control_model(),
            calibration: self.calibration,
            filters: self.filters,
            kalman: KalmanConfig {
                l: to_f32(&self.kalman.l),
            },
            controller: self.gains,
            constraints: self.constraints,
            pwm: self.pwm,
            supervision: self.supervision,
        }
    }
}
