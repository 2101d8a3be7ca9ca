//! `ballplate._ballplate`: the native half of the `ballplate` Python package. Every function
//! here is a thin shell over the library the `ballplate` command calls (`ballplate-lab`,
//! `ballplate-record`): it converts Python arguments, calls one library function with the GIL
//! released, and maps errors to Python exceptions (bad input → `ValueError` with the
//! command line's one-line message). The pure-Python package (`python/ballplate`) wraps it.

// PyO3's generated glue for `#[pymethods]` trips this lint on `PyResult` returns.
#![allow(clippy::useless_conversion)]

mod args;
mod compare;
mod law;
mod lockstep;
mod policy_env;
mod policy_file;
mod run;
mod studies;
mod table;
mod twin;

use pyo3::prelude::*;

/// The native module: classes and functions the Python package re-exports.
#[pymodule]
fn _ballplate(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CSV_HEADER", ballplate_lab::trace::CSV_HEADER)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(args::load_scene, m)?)?;
    m.add_class::<run::Run>()?;
    m.add_function(wrap_pyfunction!(studies::replay_paper, m)?)?;
    m.add_class::<studies::Replay>()?;
    m.add_function(wrap_pyfunction!(studies::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep_point, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep_table, m)?)?;
    m.add_function(wrap_pyfunction!(studies::calibrate_plant, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_class::<twin::Twin>()?;
    m.add_class::<twin::PresetController>()?;
    m.add_class::<twin::TickRecord>()?;
    m.add_function(wrap_pyfunction!(policy_file::check_policy, m)?)?;
    m.add_function(wrap_pyfunction!(policy_file::policy_limits, m)?)?;
    m.add_class::<policy_env::PolicyEnvCore>()?;
    m.add_class::<policy_env::PolicyVecCore>()?;
    Ok(())
}
