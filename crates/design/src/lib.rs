//! Offline design for ballplate, in f64: the plant from its geometry (eq. 9-18), exact ZOH
//! discretisation (`c2d`), `dlqr`, pole placement (`place`), the steady-state Kalman gain
//! (`dlqe`), the MPC matrices of eq. 25-35 and their reduction to the gains run online, the
//! paper's ten presets, the `ballplate design` report and code generation for the firmware.
//!
//! The entry point is [`design`]: `design(Preset::Lqr2, &DesignOptions::default())` gives a
//! [`Design`] whose [`Design::to_loop_config`] feeds `ballplate_control`.

pub mod codegen;
pub mod discretise;
pub mod error;
pub mod kalman;
pub mod lqr;
pub mod mpc;
pub mod mpc_lag;
pub mod mpc_qp;
pub mod place;
pub mod plant;
pub mod presets;
pub mod report;
pub mod step_response;

pub use codegen::{emit_qp_gains, emit_rust};
pub use discretise::{DiscreteModel, Discretisation, c2d, discretise, euler, expm};
pub use error::{DesignError, Result};
pub use kalman::{KalmanDesign, KalmanNoise, dlqe, estimator_poles, kalman};
pub use lqr::{dare, dlqr};
pub use mpc::{MpcMatrices, MpcReducedGains, mpc};
pub use mpc_lag::lag_aware_mpc;
pub use mpc_qp::{constrained_mpc, qp_gains};
pub use place::{acker, closed_loop_poles, eigenvalues, place, spectral_radius};
pub use plant::{ContinuousModel, Geometry, continuous_model};
pub use presets::{
    ControllerDesign, ControllerKind, DEAD_AXIS_AFTER_S, Design, DesignOptions,
    LEVEL_AFTER_UNSEEN_S, MpcForm, Overrides, PidAxisSettings, Preset, StateFeedbackMethod, design,
    design_named, supervision_for,
};
pub use report::DesignReport;
pub use step_response::{step_overshoot_pct, unit_step_outputs};
