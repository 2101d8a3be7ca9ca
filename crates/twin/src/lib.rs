//! The plant of the ball-on-plate rig (Zarzycki & Ławryńczuk, Sensors 2021): a Rapier ball on
//! a plate tilted through the servo-arm linkage, with rolling resistance, servos, the timer
//! PWM and the resistive panel with its ADC.
//!
//! The interface is plain data: timer compare values in, raw ADC counts out, plus ground
//! truth for recording. One concept per module:
//! [`params`], [`per_axis`], [`linkage`], [`servo`], [`pwm`], [`panel`], [`rolling_resistance`], [`scene`],
//! [`impact`], [`plant`], [`outcome`], [`step_log`].
// The doc comments double as the scene reference and the JSON Schema text, where `[m]`, `[s]`
// and `[rad]` are units, not links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod impact;
pub mod linkage;
pub mod outcome;
pub mod panel;
pub mod params;
pub mod per_axis;
pub mod plant;
pub mod pwm;
pub mod rolling_resistance;
pub mod scene;
pub mod servo;
pub mod step_log;

pub use outcome::{PeriodReport, RunEnd, Truth};
pub use params::{
    BallParams, LinkageParams, PanelParams, ParamError, PhysicsParams, PlantParams, PlateParams,
    PwmParams, ServoParams,
};
pub use per_axis::PerAxis;
pub use plant::Plant;
/// Rapier, re-exported so tests and benchmarks use the very same version.
pub use rapier3d;
pub use servo::ServoCondition;
pub use step_log::StepSample;
