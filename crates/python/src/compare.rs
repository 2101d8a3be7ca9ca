//! `ballplate._ballplate.compare`: `ballplate compare` from Python, with Python callables
//! among the laws. A callable runs as `ballplate.run(scene, law=f)` runs it, in the scene's
//! preset's loop, on the comparison's threads (each call takes the GIL, so the callables' runs
//! take turns; the other laws' runs go on beside them).

use crate::args::lab_overrides;
use crate::law::PythonLawLoop;
use crate::run::with_signals;
use crate::studies::{py_err, this_extension};
use ballplate_lab::compare::{
    CompareInput, CompareOptions, OwnLaw, compare as lab_compare, report,
};
use ballplate_lab::controller::loop_settings;
use ballplate_lab::{RunResult, Scene, Twin as LabTwin};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Mutex;

/// One run of the callable `law` named `name` on `scene` with the panel seed `seed`. An
/// exception of the law is kept in `raised` (the first one) and makes the run fail.
fn run_callable(
    scene: &Scene,
    seed: u64,
    name: &str,
    law: &Py<PyAny>,
    raised: &Mutex<Option<PyErr>>,
) -> Result<RunResult, String> {
    let mut twin = LabTwin::new(scene, Some(seed))?;
    twin.set_controller_name(name);
    let settings = loop_settings(scene)?;
    let law = Python::attach(|py| law.clone_ref(py));
    let mut controller = PythonLawLoop::new(settings, law);
    let result = ballplate_lab::drive(&mut twin, &mut controller, None);
    if let Some(e) = controller.take_raised() {
        let line = format!("law `{name}` raised: {e}");
        if let Ok(mut first) = raised.lock() {
            first.get_or_insert(e);
        }
        return Err(line);
    }
    result
}

/// `compare(scene, laws, *, rigs, out, jobs, set, own)`: the laws (names: presets with
/// options, policy files, or keys of `own`, a dict of name → callable) compared on `scene`
/// over the rig set `rigs` into `out`, as `ballplate compare` does (journal and resume
/// included). Returns {"json": `compare.json`'s object, "table": the printed table, "files",
/// "plots": each pair's picture, as the command draws it}.
/// Bad input raises `ValueError`; the first exception a callable raised is raised.
#[pyfunction]
#[pyo3(signature = (scene, laws, *, rigs=PathBuf::from("scenes/rigs/plausible.toml"), out=PathBuf::from("out/compare"), jobs=None, set=None, own=None))]
#[allow(clippy::too_many_arguments)]
pub fn compare<'py>(
    py: Python<'py>,
    scene: PathBuf,
    laws: Vec<String>,
    rigs: PathBuf,
    out: PathBuf,
    jobs: Option<usize>,
    set: Option<&Bound<'py, PyAny>>,
    own: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let sets = lab_overrides(set, None)?;
    let build = this_extension(py)?;
    let mut callables: Vec<(String, Py<PyAny>)> = Vec::new();
    for (k, v) in own.into_iter().flat_map(|d| d.iter()) {
        if !v.is_callable() {
            return Err(PyTypeError::new_err(
                "a law must be a name or a callable law(x, setpoint, u_prev) -> [phi, theta]",
            ));
        }
        callables.push((k.extract()?, v.unbind()));
    }
    let raised = Mutex::new(None);
    let runs: Vec<_> = callables
        .iter()
        .map(|(name, law)| {
            let raised = &raised;
            move |s: &Scene, seed: u64| run_callable(s, seed, name, law, raised)
        })
        .collect();
    let own_laws: Vec<OwnLaw<'_>> = callables
        .iter()
        .zip(&runs)
        .map(|((name, _), run)| OwnLaw { name, run })
        .collect();
    let notices = Mutex::new(Vec::<String>::new());
    let notice = |line: &str| {
        if let Ok(mut n) = notices.lock() {
            n.push(line.to_string());
        }
    };
    let outcome = with_signals(py, |stop| {
        lab_compare(&CompareOptions {
            input: CompareInput {
                scene: &scene,
                laws: &laws,
                rigs: &rigs,
                sets: &sets,
                out: &out,
                jobs,
                own_laws: &own_laws,
                pil: None,
            },
            stop: Some(stop),
            build,
            progress: &|_, _| {},
            notice: &notice,
        })
    })?;
    if let Some(e) = raised.into_inner().ok().flatten() {
        return Err(e);
    }
    let c = outcome.map_err(py_err)?;
    let text = std::fs::read_to_string(&c.files[0]).map_err(|e| {
        pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", c.files[0].display()))
    })?;
    let d = PyDict::new(py);
    d.set_item("json", py.import("json")?.call_method1("loads", (text,))?)?;
    d.set_item("table", report::table(&c))?;
    d.set_item("files", c.files.clone())?;
    let plots = ballplate_plot::plot_comparison(&c, &out).map_err(|e| match e {
        ballplate_plot::PlotError::Input(m) => pyo3::exceptions::PyValueError::new_err(m),
        ballplate_plot::PlotError::Write(m) => pyo3::exceptions::PyOSError::new_err(m),
    })?;
    d.set_item("plots", plots)?;
    d.set_item("notices", notices.into_inner().unwrap_or_default())?;
    Ok(d)
}
