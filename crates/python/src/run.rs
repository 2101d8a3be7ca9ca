//! `ballplate.run`: one scene run as `ballplate run` runs it, and its result.

use crate::args::{SceneSource, source};
use crate::law::PythonLawLoop;
use crate::table;
use ballplate_lab::controller::{PresetController, loop_settings};
use ballplate_lab::{Backend, End, RunResult, Scene, Twin as LabTwin};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// A finished run: its metrics (the dict `ballplate run --json` prints), its table and its
/// files.
#[pyclass(module = "ballplate._ballplate", frozen)]
pub struct Run {
    pub scene: Scene,
    pub result: RunResult,
}

/// A JSON value as the Python object `json.loads` would give (floats exact: serde_json
/// prints the shortest text that reads back to the same f64).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let json = py.import("json")?;
    json.call_method1("loads", (v.to_string(),))
}

#[pymethods]
impl Run {
    /// The dict `ballplate run --json` prints for this run.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.result.to_json())
    }

    /// How the run ended: `completed`, `ball_left_plate`, …
    #[getter]
    fn end(&self) -> &'static str {
        self.result.end.as_str()
    }

    /// The seed the run used.
    #[getter]
    fn seed(&self) -> u64 {
        self.result.seed
    }

    /// The scene as it ran (TOML, every default spelled out).
    #[getter]
    fn scene_toml(&self) -> PyResult<String> {
        self.scene.to_toml().map_err(|e| PyValueError::new_err(e.0))
    }

    /// The run CSV's columns {name: float64 array | list of str}, in the CSV's order.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table::columns(py, &self.result.trace)
    }

    /// The run's table: a pandas DataFrame with the run CSV's columns (positions mm, angles
    /// degrees; a missing value is NaN; `fault` is text), or the dict of `columns()` (NumPy
    /// arrays) when pandas is not installed.
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let cols = table::columns(py, &self.result.trace)?;
        match py.import("pandas") {
            Ok(pd) => pd.call_method1("DataFrame", (cols,)),
            Err(_) => Ok(cols.into_any()),
        }
    }

    /// The run CSV's text, exactly what `ballplate run --csv` writes.
    fn csv_text(&self, py: Python<'_>) -> String {
        py.detach(|| ballplate_record::csv::csv_text(&self.result.trace))
    }

    /// Writes the recording (`.rrd`) and the table (CSV), each when given, as `ballplate run
    /// --rrd --csv` does (each through `<path>.partial`, renamed when complete).
    #[pyo3(signature = (rrd=None, csv=None))]
    fn save(&self, py: Python<'_>, rrd: Option<PathBuf>, csv: Option<PathBuf>) -> PyResult<()> {
        py.detach(|| {
            ballplate_record::write_run_files(
                &self.scene,
                &self.result,
                rrd.as_deref(),
                csv.as_deref(),
            )
        })
        .map_err(|e| PyOSError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Run(scene={:?}, controller={:?}, seed={}, end={:?}, duration_s={})",
            self.result.scene,
            self.result.controller,
            self.result.seed,
            self.result.end.as_str(),
            self.result.duration_s
        )
    }
}

/// Stop flags of the calls in progress and of those that ended, for reuse: the library's
/// runs take a `&'static` flag (the command line's is a static), and a call may run on any
/// Python thread, so each call takes its own flag from here and gives it back at its end.
static FLAGS: Mutex<Vec<&'static AtomicBool>> = Mutex::new(Vec::new());

/// A lowered stop flag for one call, given back to [`FLAGS`] when dropped.
struct Flag(&'static AtomicBool);

impl Flag {
    fn take() -> Self {
        let free = FLAGS.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let flag = free.unwrap_or_else(|| Box::leak(Box::new(AtomicBool::new(false))));
        flag.store(false, Ordering::SeqCst);
        Flag(flag)
    }
}

impl Drop for Flag {
    fn drop(&mut self) {
        FLAGS.lock().unwrap_or_else(|e| e.into_inner()).push(self.0);
    }
}

/// Runs `f` with `stop` on a worker thread with the GIL released, checking for signals
/// (Ctrl-C) on this thread meanwhile: a signal raises `stop`, waits for `f` to end (within
/// one control period) and returns the signal's exception (`KeyboardInterrupt`).
pub fn with_signals<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&'static AtomicBool) -> T + Send,
) -> PyResult<T> {
    // Dropped after the worker has ended (the scope below joins it): nothing holds it then.
    let flag = Flag::take();
    let stop = flag.0;
    // Set by the worker when `f` returns; a condition variable wakes this thread at once.
    let done = (Mutex::new(false), Condvar::new());
    let wait = |timeout: Option<Duration>| {
        let (lock, cv) = &done;
        let guard = lock.lock().unwrap_or_else(|e| e.into_inner());
        match timeout {
            Some(t) => {
                let (g, _) = cv
                    .wait_timeout_while(guard, t, |d| !*d)
                    .unwrap_or_else(|e| e.into_inner());
                *g
            }
            None => *cv
                .wait_while(guard, |d| !*d)
                .unwrap_or_else(|e| e.into_inner()),
        }
    };
    std::thread::scope(|s| {
        let worker = s.spawn(|| {
            // Marks the end even if `f` panics, so the wait below always returns.
            struct Finish<'a>(&'a (Mutex<bool>, Condvar));
            impl Drop for Finish<'_> {
                fn drop(&mut self) {
                    *self.0.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
                    self.0.1.notify_all();
                }
            }
            let _finish = Finish(&done);
            f(stop)
        });
        let mut signal = None;
        while !py.detach(|| wait(Some(Duration::from_millis(50)))) {
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                signal = Some(e);
                py.detach(|| wait(None));
                break;
            }
        }
        let out = py.detach(|| worker.join());
        match (signal, out) {
            (Some(e), _) => Err(e),
            (None, Ok(v)) => Ok(v),
            (None, Err(_)) => Err(pyo3::exceptions::PyRuntimeError::new_err(
                "the run panicked (a bug in ballplate)",
            )),
        }
    })
}

/// Runs a scene with the software-in-the-loop preset controller, as `ballplate run` does.
pub fn run_source(py: Python<'_>, src: &SceneSource, seed: Option<u64>) -> PyResult<Run> {
    let scene = src.scene(&[]).map_err(PyValueError::new_err)?;
    let result = with_signals(py, |stop| -> Result<RunResult, String> {
        let mut twin = LabTwin::new(&scene, seed).map_err(|e| src.context(e))?;
        let mut controller =
            PresetController::start(&scene, &Backend::Sil).map_err(|e| src.context(e))?;
        ballplate_lab::drive(&mut twin, &mut controller, Some(stop)).map_err(|e| src.context(e))
    })?
    .map_err(PyValueError::new_err)?;
    if result.end == End::Interrupted {
        // Only a signal stops a run early, and with_signals has raised it already.
        return Err(PyKeyboardInterrupt::new_err("run stopped"));
    }
    Ok(Run { scene, result })
}

/// Runs a scene with a Python callable as the law inside the paper's loop (see `law.rs`). An
/// exception in the law ends the run and is raised; a signal stops it as any run.
pub fn run_law(
    py: Python<'_>,
    src: &SceneSource,
    seed: Option<u64>,
    law: &Bound<'_, PyAny>,
) -> PyResult<Run> {
    if !law.is_callable() {
        return Err(PyTypeError::new_err(
            "law must be a callable law(x, setpoint, u_prev) -> [phi, theta]",
        ));
    }
    let name = law
        .getattr("__name__")
        .and_then(|n| n.extract::<String>())
        .unwrap_or_else(|_| "law".to_string());
    let scene = src.scene(&[]).map_err(PyValueError::new_err)?;
    let law = law.clone().unbind();
    // On this thread, the GIL released around the physics and taken again for each call of
    // the law: Python code (and its garbage collector) then runs where it was called from, and
    // Ctrl-C reaches the law as KeyboardInterrupt, which ends the run like any exception.
    let outcome = py
        .detach(|| -> Result<Result<RunResult, PyErr>, String> {
            let mut twin = LabTwin::new(&scene, seed).map_err(|e| src.context(e))?;
            twin.set_controller_name(&name);
            let settings = loop_settings(&scene).map_err(|e| src.context(e))?;
            let mut controller = PythonLawLoop::new(settings, law);
            let result = ballplate_lab::drive(&mut twin, &mut controller, None);
            Ok(match (controller.take_raised(), result) {
                (Some(raised), _) => Err(raised),
                (None, Ok(r)) => Ok(r),
                (None, Err(e)) => return Err(src.context(e)),
            })
        })
        .map_err(PyValueError::new_err)?;
    let result = outcome?;
    Ok(Run { scene, result })
}

/// `ballplate.run(scene, *, seed=None, set=None, plant=None, law=None)`: see the Python
/// package.
#[pyfunction]
#[pyo3(signature = (scene, *, seed=None, set=None, plant=None, law=None))]
pub fn run(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    seed: Option<u64>,
    set: Option<&Bound<'_, PyAny>>,
    plant: Option<PathBuf>,
    law: Option<&Bound<'_, PyAny>>,
) -> PyResult<Run> {
    let src = source(scene, set, plant)?;
    match law {
        Some(law) => run_law(py, &src, seed, law),
        None => run_source(py, &src, seed),
    }
}
