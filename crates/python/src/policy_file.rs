//! `check_policy`: a policy file's text checked as a scene's `controller.policy` reads it,
//! so a converter (`ballplate.policy`) refuses what the M4 cannot fly before it is trained.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Checks a policy file's JSON text: `None` when the policy law can fly it, else
/// `ValueError` with the one-line message `ballplate check` would print (the key and what it
/// expects: the observation's names, at most three layers of at most 16 units, linear or tanh).
#[pyfunction]
pub fn check_policy(text: &str) -> PyResult<()> {
    ballplate_lab::policy_file::parse_policy(text.as_bytes())
        .map(drop)
        .map_err(PyValueError::new_err)
}

/// The policy law's limits: `(layers at most, units per layer at most, observation names)`.
#[pyfunction]
pub fn policy_limits() -> (usize, usize, Vec<&'static str>) {
    use ballplate_control::controllers::policy::{LAYERS_MAX, OBSERVATION_NAMES, WIDTH_MAX};
    (LAYERS_MAX, WIDTH_MAX, OBSERVATION_NAMES.to_vec())
}
