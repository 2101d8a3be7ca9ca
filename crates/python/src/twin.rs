//! `ballplate.Twin` (the steppable twin) and `ballplate.PresetController` (the firmware's
//! control loop with a scene's preset) as Python objects.

use crate::args::source;
use crate::run::Run;
use ballplate_control::filters::FilteredPosition;
use ballplate_control::{Controller, TickOutput};
use ballplate_lab::controller::PresetController as LabPreset;
use ballplate_lab::session::{Command, PeriodEvents};
use ballplate_lab::{Backend, Scene, Twin as LabTwin};
use ballplate_twin::Truth;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Raw samples as an (n, 2) float32 array of ADC counts.
pub fn raw_array<'py>(py: Python<'py>, raw: &[[f32; 2]]) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = raw.iter().flatten().copied().collect();
    let a = Array2::from_shape_vec((raw.len(), 2), flat).unwrap_or_else(|_| Array2::zeros((0, 2)));
    PyArray2::from_owned_array(py, a)
}

/// Raw samples from any (n, 2) float32 array (what `period()["raw"]` gives).
pub fn raw_from(raw: &PyReadonlyArray2<'_, f32>) -> PyResult<Vec<[f32; 2]>> {
    if raw.shape()[1] != 2 && raw.shape()[0] != 0 {
        return Err(PyValueError::new_err(
            "raw must be an (n, 2) array of ADC counts [x, y]",
        ));
    }
    let a = raw.as_array();
    Ok(a.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// The filtered position [x, y] in m (NaN on an axis with no good sample yet).
pub fn filtered_xy(f: &FilteredPosition) -> [f64; 2] {
    f.position.map(|p| p.map_or(f64::NAN, f64::from))
}

fn filtered_into(d: &Bound<'_, PyDict>, f: &FilteredPosition) -> PyResult<()> {
    let py = d.py();
    d.set_item("filtered", PyArray1::from_slice(py, &filtered_xy(f)))?;
    d.set_item("no_touch", f.no_touch)?;
    d.set_item("rejected", f.rejected)?;
    Ok(())
}

fn events_dict<'py>(py: Python<'py>, e: &PeriodEvents) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("dropouts", e.dropouts)?;
    d.set_item("displaced", e.displaced)?;
    d.set_item("contact_steps", e.contact_steps)?;
    d.set_item("steps", e.steps)?;
    d.set_item("ball_left_plate", e.ball_left_plate)?;
    d.set_item("lift_off", e.lift_off())?;
    Ok(d)
}

/// The privileged truth as a dict of NumPy arrays (SI units).
pub fn truth_dict<'py>(py: Python<'py>, t: &Truth) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", t.t)?;
    d.set_item(
        "ball_plate_pos",
        PyArray1::from_slice(py, &t.ball_plate_pos),
    )?;
    d.set_item(
        "ball_plate_vel",
        PyArray1::from_slice(py, &t.ball_plate_vel),
    )?;
    d.set_item("ball_world", PyArray1::from_slice(py, &t.ball_world))?;
    d.set_item("ball_rotation", PyArray1::from_slice(py, &t.ball_rotation))?;
    d.set_item("plate_tilt", PyArray1::from_slice(py, &t.plate_tilt))?;
    d.set_item("servo_angle", PyArray1::from_slice(py, &t.servo_angle))?;
    d.set_item("normal_force", t.normal_force)?;
    d.set_item("contact", t.contact)?;
    d.set_item("stuck", t.stuck)?;
    Ok(d)
}

/// A scene's twin, stepped one control period at a time (`ballplate_lab::Twin`).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct Twin {
    scene: Scene,
    twin: LabTwin,
}

#[pymethods]
impl Twin {
    /// `Twin(scene, *, seed=None, set=None, plant=None)`: the twin of a scene (a path or TOML
    /// text) at period 0, seeded with `seed` (the scene's own when None).
    #[new]
    #[pyo3(signature = (scene, *, seed=None, set=None, plant=None))]
    fn new(
        scene: &Bound<'_, PyAny>,
        seed: Option<u64>,
        set: Option<&Bound<'_, PyAny>>,
        plant: Option<PathBuf>,
    ) -> PyResult<Twin> {
        let src = source(scene, set, plant)?;
        let scene = src.scene(&[]).map_err(PyValueError::new_err)?;
        let twin = LabTwin::new(&scene, seed).map_err(|e| PyValueError::new_err(src.context(e)))?;
        Ok(Twin { scene, twin })
    }

    /// Starts again from the scene's initial state with `seed` (the last seed when None).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, seed: Option<u64>) -> PyResult<()> {
        self.twin.reset(seed).map_err(PyValueError::new_err)
    }

    /// The current period's inputs: `k`, `t` [s], `setpoint` [x, y] m, `raw` (the last
    /// period's samples, (n, 2) float32 ADC counts, NaN or 0 = no touch), `reset_controller`
    /// (a `controller_reset` fault strikes now), and the paper's filters on `raw`:
    /// `filtered` [x, y] m (NaN: nothing good seen yet), `no_touch`, `rejected`.
    fn period<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.twin.period();
        let d = PyDict::new(py);
        d.set_item("k", p.k)?;
        d.set_item("t", p.t)?;
        d.set_item("setpoint", PyArray1::from_slice(py, &p.setpoint))?;
        d.set_item("raw", raw_array(py, p.raw))?;
        d.set_item("reset_controller", p.reset_controller)?;
        filtered_into(&d, &p.filtered)?;
        Ok(d)
    }

    /// Runs one control period. Give exactly one of `angles` (servo-arm angles [ϕ, θ] rad,
    /// sent as the firmware would: scaled and truncated to timer ticks) or `compare` (the
    /// timer compare values [x, y]); `record` is a `PresetController.tick` record for the
    /// trace. Returns `(measured, truth)`: `measured` has `raw`, `filtered`, `no_touch`,
    /// `rejected`, `events` and `end` (None while the run goes on); `truth` the privileged
    /// state (not available on a rig).
    #[pyo3(signature = (angles=None, *, compare=None, record=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        angles: Option<[f64; 2]>,
        compare: Option<[u16; 2]>,
        record: Option<PyRef<'_, TickRecord>>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let command = match (angles, compare) {
            (Some(a), None) if !a.iter().all(|v| v.is_finite()) => {
                return Err(PyValueError::new_err(format!(
                    "step: angles must be finite servo-arm angles [phi, theta] (rad), got {a:?}"
                )));
            }
            (Some(a), None) => Command::ServoAngles(a),
            (None, Some(c)) => Command::Compare(c),
            _ => {
                return Err(PyValueError::new_err(
                    "step: give exactly one of angles=[phi, theta] (rad) or compare=[x, y] (ticks)",
                ));
            }
        };
        let record = record.map(|r| r.out);
        let twin = &mut self.twin;
        // The period's physics runs with the GIL released; what it returns is copied out.
        let (raw, filtered, events, end, truth) = py.detach(|| {
            let o = twin.step(command, record.as_ref());
            (o.raw.to_vec(), o.filtered, o.events, o.end, o.truth)
        });
        let d = PyDict::new(py);
        d.set_item("raw", raw_array(py, &raw))?;
        filtered_into(&d, &filtered)?;
        d.set_item("events", events_dict(py, &events)?)?;
        d.set_item("end", end.map(|e| e.as_str()))?;
        let truth = truth_dict(py, &truth)?;
        Ok((d, truth))
    }

    /// Ground truth now (not available on a rig).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        truth_dict(py, &self.twin.truth())
    }

    /// True once the run is over.
    fn is_done(&self) -> bool {
        self.twin.is_done()
    }

    /// How the run ended (`completed`, `ball_left_plate`, …), None while it goes on.
    #[getter]
    fn end(&self) -> Option<&'static str> {
        self.twin.end().map(|e| e.as_str())
    }

    /// The seed of the panel noise and the faults' draws.
    #[getter]
    fn seed(&self) -> u64 {
        self.twin.seed()
    }

    /// The control period T_s [s].
    #[getter]
    fn control_period(&self) -> f64 {
        self.twin.control_period()
    }

    /// Periods in the scene's duration.
    #[getter]
    fn periods(&self) -> usize {
        self.twin.periods()
    }

    /// Panel samples per period the controller is given.
    #[getter]
    fn samples_per_period(&self) -> usize {
        self.twin.samples_per_period()
    }

    /// Names the controller in the result (the scene's preset unless set).
    fn set_controller_name(&mut self, name: &str) {
        self.twin.set_controller_name(name);
    }

    /// The run so far as a `Run` (trace, metrics, files), as `ballplate.run` returns it.
    fn result(&mut self) -> Run {
        Run {
            scene: self.scene.clone(),
            result: self.twin.result(),
        }
    }
}

/// What one tick of a preset controller computed, for the twin's trace (`Twin.step(record=)`).
#[pyclass(module = "ballplate._ballplate", frozen)]
pub struct TickRecord {
    pub out: TickOutput,
}

#[pymethods]
impl TickRecord {
    /// Compare values [x, y] for the servo timer.
    #[getter]
    fn compare(&self) -> (u16, u16) {
        (self.out.compare[0], self.out.compare[1])
    }

    /// Servo-arm angles [ϕ, θ] after projection, rad.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.out.u.map(f64::from))
    }

    /// The tick's filtered position [x, y] m (NaN while the ball is lost).
    #[getter]
    fn filtered<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &filtered_xy(&self.out.filtered))
    }

    /// Kalman estimate [x, ẋ, y, ẏ] (m, m/s), None until the ball was first seen.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.out
            .estimate
            .map(|x| PyArray1::from_slice(py, &x.map(f64::from)))
    }

    /// Supervision: the ball is lost (the loop levels the plate).
    #[getter]
    fn ball_lost(&self) -> bool {
        self.out.flags.ball_lost
    }

    /// Supervision: dead panel axes [x, y].
    #[getter]
    fn dead_axis(&self) -> (bool, bool) {
        (self.out.flags.dead_axis[0], self.out.flags.dead_axis[1])
    }

    fn __repr__(&self) -> String {
        format!(
            "TickRecord(compare={:?}, u={:?})",
            self.out.compare, self.out.u
        )
    }
}

/// The firmware's control loop with a scene's preset (software in the loop).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct PresetController {
    inner: LabPreset,
}

#[pymethods]
impl PresetController {
    /// `PresetController(scene, *, set=None, plant=None)`: designs the scene's preset.
    #[new]
    #[pyo3(signature = (scene, *, set=None, plant=None))]
    fn new(
        scene: &Bound<'_, PyAny>,
        set: Option<&Bound<'_, PyAny>>,
        plant: Option<PathBuf>,
    ) -> PyResult<PresetController> {
        let src = source(scene, set, plant)?;
        let scene = src.scene(&[]).map_err(PyValueError::new_err)?;
        let inner = LabPreset::start(&scene, &Backend::Sil)
            .map_err(|e| PyValueError::new_err(src.context(e)))?;
        Ok(PresetController { inner })
    }

    /// One tick: `raw` the period's panel samples ((n, 2) float32 ADC counts, as
    /// `Twin.period()["raw"]`), `setpoint` [x, y] m. Returns `(compare, record)`: the timer
    /// compare values and what the tick computed (pass it to `Twin.step(record=)`).
    fn tick(
        &mut self,
        raw: PyReadonlyArray2<'_, f32>,
        setpoint: [f64; 2],
    ) -> PyResult<((u16, u16), TickRecord)> {
        let raw = raw_from(&raw)?;
        // The set-point reaches the firmware as f32, as in the runner.
        let out = self
            .inner
            .tick(&raw, [setpoint[0] as f32, setpoint[1] as f32]);
        if let Some(e) = self.inner.failure() {
            return Err(PyRuntimeError::new_err(e.to_string()));
        }
        Ok(((out.compare[0], out.compare[1]), TickRecord { out }))
    }

    /// Back to the power-up state (a watchdog reset; call it when `period()` says
    /// `reset_controller`).
    fn reset(&mut self) {
        self.inner.reset();
    }
}
