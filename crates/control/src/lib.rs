//! The online controller core of ballplate: the code the STM32 firmware runs, and the twin
//! runs too (software in the loop).
//!
//! One control period: raw panel samples in, timer compare values out — the paper's loop,
//! written once ([`ControlLoop`]), around a control law ([`law::ControlLaw`]): filters →
//! supervision → Kalman filter → law (PID | LQR | MPC | open loop | a user's own) → dead-axis
//! levelling → projection (eq. 36) → PWM scaling.
//! `#![no_std]`, no allocation, `f32` (the Cortex-M4F has a single-precision FPU), and no
//! panics on any sensor input. Gains arrive as plain data ([`LoopConfig`]), computed offline by
//! `ballplate-design`.
#![no_std]
#![forbid(unsafe_code)]
// Every public item says what it is (CI's clippy turns the warning into an error).
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

pub mod config;
pub mod controller;
pub mod controllers;
pub mod filters;
pub mod kalman;
pub mod law;
pub mod linalg;
pub mod projection;
pub mod pwm;
pub mod qp;
pub mod supervision;
pub mod telemetry;
pub mod tick;
pub mod wire;

pub use config::*;
pub use controller::Controller;
pub use controllers::preset::PresetLaw;
pub use law::{Action, Applied, ControlLaw, LawInputs};
pub use supervision::LoopFlags;
pub use tick::{ControlLoop, TickOutput};
