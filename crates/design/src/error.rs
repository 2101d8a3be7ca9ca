//! Design errors: every failure of an offline design step, as one readable sentence.

use std::fmt;

/// Why a design step failed.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignError {
    /// A scalar parameter is out of its valid range (name, value, what was expected).
    BadParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// Matrix dimensions do not fit together.
    DimensionMismatch { what: String },
    /// The prediction horizon N is zero.
    ZeroPredictionHorizon,
    /// The control horizon N_u is zero.
    ZeroControlHorizon,
    /// N_u > N: more moves than predicted steps (eq. 22-26 need N_u ≤ N).
    ControlHorizonTooLong { n: usize, nu: usize },
    /// The literal law has fixed storage for N ≤ `max` (`ballplate_control::N_MAX`).
    HorizonTooLongForLiteral { n: usize, max: usize },
    /// The Kalman filter's Riccati equation has no solution for these noise levels (one
    /// dwarfs the other by many orders of magnitude).
    NoKalmanGain {
        sigma_a: f64,
        sigma_y: f64,
        why: String,
    },
    /// N beyond `mpc::PREDICTION_HORIZON_MAX`: the design's matrices grow as N².
    PredictionHorizonTooLong { n: usize, max: usize },
    /// A weight is negative or not finite.
    NegativeWeight {
        name: &'static str,
        index: usize,
        value: f64,
    },
    /// The MPC Hessian M_xᵀC̃ᵀΨC̃M_x + Λ (eq. 35) cannot be inverted.
    SingularHessian { min_eigenvalue: f64 },
    /// A weight or covariance matrix that must be positive definite is not.
    NotPositiveDefinite { what: &'static str },
    /// A matrix that must be symmetric positive semi-definite is not.
    NotPositiveSemidefinite { what: &'static str },
    /// The Riccati equation has no stabilising solution.
    NotStabilisable { what: &'static str },
    /// The Riccati iteration did not converge.
    RiccatiNotConverged {
        what: &'static str,
        iterations: usize,
    },
    /// Pole placement impossible (uncontrollable axis, non-conjugate poles, coupled axes).
    Placement { reason: String },
    /// The preset name is not one of the paper's controllers.
    UnknownPreset { name: String },
    /// An override was given that the preset's controller does not use.
    InapplicableOverride {
        name: &'static str,
        preset: &'static str,
    },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::BadParameter {
                name,
                value,
                expected,
            } => write!(f, "parameter `{name}` is {value}, expected {expected}"),
            DesignError::DimensionMismatch { what } => write!(f, "dimension mismatch: {what}"),
            DesignError::ZeroPredictionHorizon => {
                write!(f, "the prediction horizon N is 0, expected at least 1")
            }
            DesignError::ZeroControlHorizon => {
                write!(f, "the control horizon N_u is 0, expected at least 1")
            }
            DesignError::ControlHorizonTooLong { n, nu } => write!(
                f,
                "the control horizon N_u = {nu} exceeds the prediction horizon N = {n}, expected N_u <= N"
            ),
            DesignError::NoKalmanGain {
                sigma_a,
                sigma_y,
                why,
            } => write!(
                f,
                "no Kalman gain for the noise σ_a = {sigma_a} m/s², σ_y = {sigma_y} m: {why}"
            ),
            DesignError::PredictionHorizonTooLong { n, max } => write!(
                f,
                "the prediction horizon N = {n} is too long, expected N <= {max}"
            ),
            DesignError::HorizonTooLongForLiteral { n, max } => write!(
                f,
                "the prediction horizon N = {n} is too long for the literal MPC law, which holds at most N = {max}; use the reduced law"
            ),
            DesignError::NegativeWeight { name, index, value } => write!(
                f,
                "weight {name}[{index}] is {value}, expected a finite value >= 0"
            ),
            DesignError::SingularHessian { min_eigenvalue } => write!(
                f,
                "the MPC Hessian M_x'C'ΨCM_x + Λ is singular (smallest eigenvalue {min_eigenvalue:e}); give positive move weights λ or output weights ψ"
            ),
            DesignError::NotPositiveDefinite { what } => {
                write!(f, "{what} is not symmetric positive definite")
            }
            DesignError::NotPositiveSemidefinite { what } => {
                write!(f, "{what} is not symmetric positive semi-definite")
            }
            DesignError::NotStabilisable { what } => write!(
                f,
                "{what}: the Riccati equation has no stabilising solution (the pair is not stabilisable or the weights are not detectable)"
            ),
            DesignError::RiccatiNotConverged { what, iterations } => write!(
                f,
                "{what}: the Riccati iteration did not converge in {iterations} iterations"
            ),
            DesignError::Placement { reason } => write!(f, "pole placement failed: {reason}"),
            DesignError::UnknownPreset { name } => write!(
                f,
                "unknown preset `{name}`, expected one of: {}",
                crate::presets::Preset::NAMES.join(", ")
            ),
            DesignError::InapplicableOverride { name, preset } => {
                write!(f, "override `{name}` does not apply to preset `{preset}`")
            }
        }
    }
}

impl std::error::Error for DesignError {}

/// Result of a design step.
pub type Result<T> = std::result::Result<T, DesignError>;
