//! `ballplate.run(scene, law=callable)`: a Python function as the control law inside the
//! paper's loop in Rust (filters, supervision, Kalman, projection, PWM), so a law written in
//! a notebook gets the run, metrics, `.rrd` and CSV of `ballplate run`.
//!
//! The callable is `law(x, setpoint, u_prev)`, with `x` the Kalman estimate [x, ẋ, y, ẏ] (m,
//! m/s), `setpoint` [x, y] (m) and `u_prev` u(k−1) [ϕ, θ] (rad), each a float64 NumPy array,
//! and returns the servo-arm angles [ϕ, θ] in rad (any sequence of two numbers), or `None` to
//! have the loop level the plate. It is called only while an estimate exists: before the ball
//! is seen, while it is lost and on a dead axis the loop levels the plate by itself. A
//! non-finite angle holds u(k−1) on its axis (the projection's rule), so the servos never get
//! a NaN. An exception ends the run and is raised from `ballplate.run`; nothing is written.

use ballplate_control::law::{Action, ControlLaw, LawInputs};
use ballplate_control::{ControlLoop, Controller, LoopSettings, TickOutput};
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

/// The Python callable as a [`ControlLaw`].
pub struct PythonLaw {
    law: Py<PyAny>,
    /// The first exception the callable raised (or its unreadable answer); the run ends on it.
    raised: Option<PyErr>,
}

impl PythonLaw {
    pub fn new(law: Py<PyAny>) -> PythonLaw {
        PythonLaw { law, raised: None }
    }

    fn call(&self, py: Python<'_>, x: &[f32; 4], i: &LawInputs<'_>) -> PyResult<Option<[f64; 2]>> {
        let f = |v: &[f32]| PyArray1::from_iter(py, v.iter().map(|&a| f64::from(a)));
        let answer = self.law.call1(py, (f(x), f(&i.setpoint), f(&i.u_prev)))?;
        if answer.is_none(py) {
            return Ok(None);
        }
        answer.extract::<[f64; 2]>(py).map(Some).map_err(|_| {
            let shown = answer
                .bind(py)
                .repr()
                .map_or_else(|_| "?".to_string(), |r| r.to_string());
            PyTypeError::new_err(format!(
                "law must return two servo-arm angles [phi, theta] in rad (or None), got {shown}"
            ))
        })
    }
}

impl ControlLaw for PythonLaw {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        if self.raised.is_some() {
            return None;
        }
        let x = i.estimate?;
        let answer = Python::attach(|py| self.call(py, &x, i));
        match answer {
            Ok(u) => u.map(|u| Action::Target(u.map(|v| v as f32))),
            Err(e) => {
                self.raised = Some(e);
                None
            }
        }
    }
}

/// The paper's loop around a Python law; a raised exception is the controller's failure,
/// which ends the run.
pub struct PythonLawLoop(ControlLoop<PythonLaw>);

impl PythonLawLoop {
    pub fn new(settings: LoopSettings, law: Py<PyAny>) -> PythonLawLoop {
        PythonLawLoop(ControlLoop::with_law(settings, PythonLaw::new(law)))
    }

    /// The exception the law raised, if it did.
    pub fn take_raised(&mut self) -> Option<PyErr> {
        self.0.law_mut().raised.take()
    }
}

impl Controller for PythonLawLoop {
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        self.0.tick(raw, setpoint)
    }

    fn reset(&mut self) {
        Controller::reset(&mut self.0);
    }

    fn failure(&self) -> Option<&str> {
        self.0
            .law()
            .raised
            .as_ref()
            .map(|_| "the law raised an exception")
    }
}
