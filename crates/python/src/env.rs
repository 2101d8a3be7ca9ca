//! The Gymnasium environment's core, in Rust so the single environment and the vector
//! environment compute the same observation and reward from the same code: one step is one
//! control period of the twin with the action as servo-arm angles.
//!
//! Observation (float32, flat): `[x_f, y_f, x_sp, y_sp, u_ϕ, u_θ]` — the twin's filtered
//! panel position (the paper's filters on the period's samples; 0 before anything was seen),
//! the set-point of the next period and the last action — then, when asked for, the period's
//! raw samples `[x_0, y_0, x_1, …]` (ADC counts, no touch as 0) and the privileged truth
//! `[x, y, ẋ, ẏ, Φ, Θ, ϕ, θ]` (m, m/s, rad). Positions are clipped to the panel's range.
//!
//! Reward: −(e_x² + e_y²) − penalty · (Δu_ϕ² + Δu_θ²), e the filtered position minus the
//! set-point of the period just run (m), Δu the change of action (rad).

use crate::args::SceneSource;
use crate::lockstep::Lockstep;
use crate::run::Run;
use crate::twin::{raw_array, truth_dict};
use ballplate_lab::overrides::Override;
use ballplate_lab::session::Command;
use ballplate_lab::{End, Twin as LabTwin};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Length of the base observation: filtered position, set-point, last action.
const BASE_OBS: usize = 6;
/// Length of the truth block.
const TRUTH_OBS: usize = 8;

/// What the observation holds besides the base block.
#[derive(Clone, Copy, Debug, Default)]
struct Observe {
    raw: bool,
    truth: bool,
}

/// What one step gave.
#[derive(Clone, Debug, Default)]
struct StepOut {
    obs: Vec<f32>,
    reward: f64,
    terminated: bool,
    truncated: bool,
    end: Option<&'static str>,
    error: [f64; 2],
    delta_u: [f64; 2],
}

/// One environment: the twin of a scene, the last action and the observation's layout.
struct Core {
    src: SceneSource,
    twin: LabTwin,
    /// The twin was built with overrides beyond the source's: a plain reset must rebuild it.
    varied: bool,
    u_max: f64,
    penalty: f64,
    clip: bool,
    observe: Observe,
    raw_len: usize,
    pos_low: [f32; 2],
    pos_high: [f32; 2],
    last_u: [f64; 2],
    /// A reset has started an episode: `step` before the first reset is refused.
    started: bool,
}

/// What `step` before any `reset` says (a `RuntimeError`, as Gymnasium's order checks raise).
const NOT_STARTED: &str = "call reset() before step()";

impl Core {
    fn new(src: SceneSource, penalty: f64, clip: bool, observe: Observe) -> Result<Core, String> {
        if !penalty.is_finite() || penalty < 0.0 {
            return Err(format!(
                "action_penalty must be a finite number >= 0, got {penalty}"
            ));
        }
        let scene = src.scene(&[])?;
        let twin = LabTwin::new(&scene, None).map_err(|e| src.context(e))?;
        let cal = twin.panel_calibration();
        let half = [
            scene.plant.plate.width_m / 2.0,
            scene.plant.plate.height_m / 2.0,
        ];
        // What the filters can report (the ADC's range in metres) or a set-point on the plate,
        // whichever is wider, with a millimetre for rounding.
        let range = |n: usize| {
            let a = f64::from(cal.position(n, 0.0));
            let b = f64::from(cal.position(n, cal.full_scale_counts));
            let lo = a.min(b).min(-half[n]) - 1e-3;
            let hi = a.max(b).max(half[n]) + 1e-3;
            (lo as f32, hi as f32)
        };
        let (x, y) = (range(0), range(1));
        Ok(Core {
            u_max: scene.constraints.u_max_deg.to_radians(),
            raw_len: twin.samples_per_period(),
            src,
            twin,
            varied: false,
            penalty,
            clip,
            observe,
            pos_low: [x.0, y.0],
            pos_high: [x.1, y.1],
            last_u: [0.0; 2],
            started: false,
        })
    }

    fn obs_len(&self) -> usize {
        BASE_OBS
            + if self.observe.raw {
                2 * self.raw_len
            } else {
                0
            }
            + if self.observe.truth { TRUTH_OBS } else { 0 }
    }

    fn bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let u = self.u_max as f32;
        let mut lo = vec![
            self.pos_low[0],
            self.pos_low[1],
            self.pos_low[0],
            self.pos_low[1],
            -u,
            -u,
        ];
        let mut hi = vec![
            self.pos_high[0],
            self.pos_high[1],
            self.pos_high[0],
            self.pos_high[1],
            u,
            u,
        ];
        let extra = self.obs_len() - BASE_OBS;
        lo.extend(std::iter::repeat_n(f32::NEG_INFINITY, extra));
        hi.extend(std::iter::repeat_n(f32::INFINITY, extra));
        (lo, hi)
    }

    fn observation(&self) -> Vec<f32> {
        let p = self.twin.period();
        let mut obs = Vec::with_capacity(self.obs_len());
        for n in 0..2 {
            let f = p.filtered.position[n].unwrap_or(0.0);
            obs.push(f.clamp(self.pos_low[n], self.pos_high[n]));
        }
        for n in 0..2 {
            obs.push((p.setpoint[n] as f32).clamp(self.pos_low[n], self.pos_high[n]));
        }
        obs.push(self.last_u[0] as f32);
        obs.push(self.last_u[1] as f32);
        if self.observe.raw {
            let start = obs.len();
            obs.resize(start + 2 * self.raw_len, 0.0);
            for (slot, s) in obs[start..].chunks_mut(2).zip(p.raw) {
                for n in 0..2 {
                    slot[n] = if s[n].is_finite() { s[n] } else { 0.0 };
                }
            }
        }
        if self.observe.truth {
            let t = self.twin.truth();
            for v in t
                .ball_plate_pos
                .iter()
                .chain(&t.ball_plate_vel)
                .chain(&t.plate_tilt)
                .chain(&t.servo_angle)
            {
                obs.push(*v as f32);
            }
        }
        obs
    }

    /// Starts an episode with the twin seeded `seed` and `extra` overrides on the scene.
    fn reset(&mut self, seed: u64, extra: &[Override]) -> Result<Vec<f32>, String> {
        if extra.is_empty() && !self.varied {
            self.twin.reset(Some(seed))?;
        } else {
            let scene = self.src.scene(extra)?;
            let twin = LabTwin::new(&scene, Some(seed)).map_err(|e| self.src.context(e))?;
            if twin.samples_per_period() != self.raw_len && self.observe.raw {
                return Err(format!(
                    "filters.samples_per_period: the observation holds {} raw samples, this scene gives {}",
                    self.raw_len,
                    twin.samples_per_period()
                ));
            }
            self.twin = twin;
            self.varied = !extra.is_empty();
        }
        self.last_u = [0.0; 2];
        self.started = true;
        Ok(self.observation())
    }

    /// The action as it will be applied: refused when not finite, clipped to ±u_max or
    /// refused beyond it.
    fn check_action(&self, a: [f64; 2]) -> Result<[f64; 2], String> {
        if !a.iter().all(|v| v.is_finite()) {
            return Err(format!(
                "action must be finite servo-arm angles [rad], got {a:?}"
            ));
        }
        if self.clip {
            return Ok(a.map(|v| v.clamp(-self.u_max, self.u_max)));
        }
        if a.iter().any(|v| v.abs() > self.u_max) {
            return Err(format!(
                "action {a:?} rad is outside ±{} rad (constraints.u_max_deg); clip=True clips it",
                self.u_max
            ));
        }
        Ok(a)
    }

    fn step(&mut self, action: [f64; 2]) -> Result<StepOut, String> {
        let u = self.check_action(action)?;
        if !self.started {
            return Err(NOT_STARTED.into());
        }
        if self.twin.is_done() {
            return Err("the episode is over: call reset() first".into());
        }
        let setpoint = self.twin.period().setpoint;
        let out = self.twin.step(Command::ServoAngles(u), None);
        let error: [f64; 2] = std::array::from_fn(|n| {
            out.filtered.position[n].map_or(0.0, |p| f64::from(p) - setpoint[n])
        });
        let delta_u = [u[0] - self.last_u[0], u[1] - self.last_u[1]];
        let reward = -(error[0] * error[0] + error[1] * error[1])
            - self.penalty * (delta_u[0] * delta_u[0] + delta_u[1] * delta_u[1]);
        let end = out.end;
        self.last_u = u;
        Ok(StepOut {
            obs: self.observation(),
            reward,
            terminated: matches!(end, Some(End::Plant(_))),
            truncated: matches!(end, Some(End::Completed | End::Interrupted)),
            end: end.map(|e| e.as_str()),
            error,
            delta_u,
        })
    }
}

/// Steps `c` with `a` when `m`, else only reads its observation (a row the batch skips).
fn step_or_observe(c: &mut Core, a: [f64; 2], m: bool) -> Result<StepOut, String> {
    if m {
        c.step(a)
    } else {
        Ok(StepOut {
            obs: c.observation(),
            ..StepOut::default()
        })
    }
}

/// The rows of an (n, 2) float32 or float64 array, whatever its strides; a `TypeError` for
/// any other type (the Python side converts those), a `ValueError` for another shape.
fn action_rows(actions: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[f64; 2]>> {
    let rows = if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f32>>() {
        rows_of(a.as_array(), n)
    } else if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
        rows_of(a.as_array(), n)
    } else {
        return Err(PyTypeError::new_err(
            "actions must be a float32 or float64 numpy array of shape (num_envs, 2)",
        ));
    };
    rows.ok_or_else(|| {
        value_error(format!(
            "actions must be ({n}, 2) servo-arm angles, got {:?}",
            actions
                .getattr("shape")
                .map_or_else(|_| "no shape".into(), |s| s.to_string())
        ))
    })
}

fn rows_of<T: Copy + Into<f64>>(
    a: numpy::ndarray::ArrayView2<'_, T>,
    n: usize,
) -> Option<Vec<[f64; 2]>> {
    (a.shape() == [n, 2]).then(|| {
        a.rows()
            .into_iter()
            .map(|r| [r[0].into(), r[1].into()])
            .collect()
    })
}

fn shape_f64(v: Vec<f64>, n: usize) -> PyResult<Array2<f64>> {
    Array2::from_shape_vec((n, 2), v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

fn value_error(e: String) -> PyErr {
    PyValueError::new_err(e)
}

fn step_dict<'py>(py: Python<'py>, s: &StepOut) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("error", PyArray1::from_slice(py, &s.error))?;
    d.set_item("delta_u", PyArray1::from_slice(py, &s.delta_u))?;
    if let Some(e) = s.end {
        d.set_item("end", e)?;
    }
    Ok(d)
}

/// Starts an episode of `core` (seed, `set` overrides) with the GIL released; the first
/// observation. Shared by the single env's and the vector env's resets.
fn reset_core<'py>(
    py: Python<'py>,
    core: &mut Core,
    seed: u64,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let extra = overrides_from(set)?;
    let obs = py
        .detach(|| core.reset(seed, &extra))
        .map_err(value_error)?;
    Ok(PyArray1::from_vec(py, obs))
}

fn overrides_from(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Override>> {
    match set {
        Some(s) if !s.is_none() => crate::args::overrides_of(s),
        _ => Ok(Vec::new()),
    }
}

fn source_of(
    scene: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<SceneSource> {
    crate::args::source(scene, set, plant)
}

/// The single environment's core (`ballplate.envs.BallPlateEnv` wraps it).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct EnvCore {
    core: Core,
}

#[pymethods]
impl EnvCore {
    /// `EnvCore(scene, *, set=None, plant=None, action_penalty=0.1, clip=True,
    /// observe_raw=False, observe_truth=False)`.
    #[new]
    #[pyo3(signature = (scene, *, set=None, plant=None, action_penalty=0.1, clip=true, observe_raw=false, observe_truth=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scene: &Bound<'_, PyAny>,
        set: Option<&Bound<'_, PyAny>>,
        plant: Option<PathBuf>,
        action_penalty: f64,
        clip: bool,
        observe_raw: bool,
        observe_truth: bool,
    ) -> PyResult<EnvCore> {
        let src = source_of(scene, set, plant)?;
        let observe = Observe {
            raw: observe_raw,
            truth: observe_truth,
        };
        let core = Core::new(src, action_penalty, clip, observe).map_err(value_error)?;
        Ok(EnvCore { core })
    }

    /// Checks overrides against the scene exactly as `--set` would (builds the scene).
    fn check_set(&self, py: Python<'_>, set: &Bound<'_, PyAny>) -> PyResult<()> {
        let extra = overrides_from(Some(set))?;
        let src = &self.core.src;
        py.detach(|| {
            let scene = src.scene(&extra)?;
            ballplate_lab::controller::plan(&scene).map_err(|e| src.context(e))?;
            Ok::<(), String>(())
        })
        .map_err(value_error)
    }

    /// Largest servo-arm angle [rad] (the scene's `constraints.u_max_deg`).
    #[getter]
    fn u_max(&self) -> f64 {
        self.core.u_max
    }

    /// The observation's (low, high) bounds.
    fn bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.core.bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// The control period T_s [s].
    #[getter]
    fn control_period(&self) -> f64 {
        self.core.twin.control_period()
    }

    /// Raw panel samples per period (the length of the `raw` block is twice this).
    #[getter]
    fn samples_per_period(&self) -> usize {
        self.core.raw_len
    }

    /// Periods in the scene's duration (the episode's length unless it ends early).
    #[getter]
    fn periods(&self) -> usize {
        self.core.twin.periods()
    }

    /// The twin's seed this episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.core.twin.seed()
    }

    /// The scene's name.
    #[getter]
    fn scene_name(&self) -> String {
        self.core.twin.scene().name.clone()
    }

    /// Starts an episode: the twin seeded `seed`, `set` overrides on the scene. Returns the
    /// first observation.
    #[pyo3(signature = (seed, set=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        reset_core(py, &mut self.core, seed, set)
    }

    /// One control period with `action` (servo-arm angles [rad]). Returns
    /// `(obs, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: [f64; 2],
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let s = py.detach(|| self.core.step(action)).map_err(|e| {
            if e.starts_with("the episode is over") || e == NOT_STARTED {
                PyRuntimeError::new_err(e)
            } else {
                PyValueError::new_err(e)
            }
        })?;
        let info = step_dict(py, &s)?;
        Ok((
            PyArray1::from_vec(py, s.obs),
            s.reward,
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The current observation.
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.core.observation())
    }

    /// The period's raw samples ((n, 2) float32 ADC counts).
    fn raw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        raw_array(py, self.core.twin.period().raw)
    }

    /// Ground truth now (privileged).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        truth_dict(py, &self.core.twin.truth())
    }

    /// The episode so far as a `Run` (trace, metrics, `.save()`).
    fn result(&mut self) -> Run {
        Run {
            scene: self.core.twin.scene().clone(),
            result: self.core.twin.result(),
        }
    }

    /// Writes the episode so far as a Rerun recording at `path` (through `.partial`).
    fn save_rrd(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let core = &mut self.core;
        py.detach(|| {
            let result = core.twin.result();
            ballplate_record::write_run_files(core.twin.scene(), &result, Some(&path), None)
        })
        .map_err(|e| PyOSError::new_err(e.to_string()))
    }
}

/// What one sub-environment's step takes: its action, and whether it steps at all.
type VecInput = ([f64; 2], bool);

/// N environments stepped together with the GIL released, each thread owning a fixed share
/// of them (`lockstep`; `ballplate.vector.BallPlateVectorEnv` wraps it).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct VecCore {
    cores: Lockstep<Core, VecInput, Result<StepOut, String>>,
    /// Length of one observation.
    obs_len: usize,
    /// The environments whose episode ended at the last step: the next step leaves them out
    /// (next-step autoreset), and `reset_one` clears the flag.
    ended: Vec<bool>,
}

/// One sub-environment's part of a batch step (a row the batch skips only reads its
/// observation).
fn vec_step(c: &mut Core, input: &VecInput) -> Result<StepOut, String> {
    step_or_observe(c, input.0, input.1)
}

#[pymethods]
impl VecCore {
    /// `VecCore(num_envs, scene, *, set=None, plant=None, action_penalty=0.1, clip=True,
    /// observe_raw=False, observe_truth=False, num_threads=None)`: `num_threads` threads step
    /// the environments, the caller's among them (default: one per core, at most one per
    /// environment).
    #[new]
    #[pyo3(signature = (num_envs, scene, *, set=None, plant=None, action_penalty=0.1, clip=true, observe_raw=false, observe_truth=false, num_threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        scene: &Bound<'_, PyAny>,
        set: Option<&Bound<'_, PyAny>>,
        plant: Option<PathBuf>,
        action_penalty: f64,
        clip: bool,
        observe_raw: bool,
        observe_truth: bool,
        num_threads: Option<usize>,
    ) -> PyResult<VecCore> {
        if num_envs == 0 {
            return Err(value_error("num_envs must be at least 1".into()));
        }
        if num_threads == Some(0) {
            return Err(value_error("num_threads must be at least 1".into()));
        }
        let src = source_of(scene, set, plant)?;
        let observe = Observe {
            raw: observe_raw,
            truth: observe_truth,
        };
        let cores = py
            .detach(|| {
                (0..num_envs)
                    .map(|_| Core::new(src.clone(), action_penalty, clip, observe))
                    .collect::<Result<Vec<_>, _>>()
            })
            .map_err(value_error)?;
        let obs_len = cores[0].obs_len();
        let threads = num_threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        });
        let cores = Lockstep::new(cores, threads, vec_step)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the env threads: {e}")))?;
        Ok(VecCore {
            cores,
            obs_len,
            ended: vec![false; num_envs],
        })
    }

    /// Number of environments.
    fn __len__(&self) -> usize {
        self.cores.len()
    }

    /// Starts an episode of environment `i` (see `EnvCore.reset`); returns its observation.
    #[pyo3(signature = (i, seed, set=None))]
    fn reset_one<'py>(
        &mut self,
        py: Python<'py>,
        i: usize,
        seed: u64,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let n = self.cores.len();
        let extra = overrides_from(set)?;
        let obs = py
            .detach(|| self.cores.with(i, |core| core.reset(seed, &extra)))
            .ok_or_else(|| value_error(format!("environment {i} of {n}")))?
            .map_err(value_error)?;
        self.ended[i] = false;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// Steps every environment with its row of `actions` ((N, 2) rad, float32 or float64),
    /// all in one call, except those whose episode ended at the last step: Gymnasium's
    /// next-step autoreset leaves them to the caller, who resets them (`reset_one`).
    /// Returns `(obs (N, D) float32, reward (N,), terminated (N,), truncated (N,), details,
    /// ends, restart)`: rows not stepped hold the current observation and zeros, `ends` lists
    /// (i, end) of the environments whose episode ended, `restart` the rows left out. `details`
    /// is `(error (N, 2), delta_u (N, 2))` when asked for (a reward function's inputs), else
    /// `None`. The flags live here, not in Python, because the batch step is the hot loop:
    /// each array operation on the Python side costs about as much as this whole conversion.
    #[pyo3(signature = (actions, details=false))]
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        details: bool,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Option<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)>,
        Vec<(usize, &'static str)>,
        Vec<usize>,
    )> {
        let n = self.cores.len();
        let rows = action_rows(actions, n)?;
        let inputs: Vec<VecInput> = rows
            .into_iter()
            .zip(&self.ended)
            .map(|(r, &ended)| (r, !ended))
            .collect();
        // Every action is checked before any twin moves: an error leaves all as they were.
        for (i, (a, m)) in inputs.iter().enumerate() {
            if !*m {
                continue;
            }
            let checked = self
                .cores
                .with(i, |c| c.check_action(*a).map(|_| c.twin.is_done()));
            match checked {
                Some(Ok(false)) => {}
                Some(Ok(true)) => {
                    return Err(PyRuntimeError::new_err(format!(
                        "env {i}: the episode is over: reset it first"
                    )));
                }
                Some(Err(e)) => return Err(value_error(format!("env {i}: {e}"))),
                None => return Err(value_error(format!("env {i} of {n}"))),
            }
        }
        let restart: Vec<usize> = (0..n).filter(|&i| self.ended[i]).collect();
        let cores = &self.cores;
        let outs = py.detach(|| cores.step(inputs));
        let d = self.obs_len;
        let mut obs = Vec::with_capacity(n * d);
        let mut reward = Vec::with_capacity(n);
        let mut term = Vec::with_capacity(n);
        let mut trunc = Vec::with_capacity(n);
        let mut ends = Vec::new();
        let mut error = Vec::with_capacity(2 * n);
        let mut delta_u = Vec::with_capacity(2 * n);
        for (i, o) in outs.into_iter().enumerate() {
            let o = o.map_err(|e| value_error(format!("env {i}: {e}")))?;
            obs.extend_from_slice(&o.obs);
            error.extend_from_slice(&o.error);
            delta_u.extend_from_slice(&o.delta_u);
            reward.push(o.reward);
            term.push(o.terminated);
            trunc.push(o.truncated);
            self.ended[i] = o.terminated || o.truncated;
            if let Some(e) = o.end {
                ends.push((i, e));
            }
        }
        let obs = Array2::from_shape_vec((n, d), obs)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let details = if details {
            Some((
                PyArray2::from_owned_array(py, shape_f64(error, n)?),
                PyArray2::from_owned_array(py, shape_f64(delta_u, n)?),
            ))
        } else {
            None
        };
        Ok((
            PyArray2::from_owned_array(py, obs),
            PyArray1::from_vec(py, reward),
            PyArray1::from_vec(py, term),
            PyArray1::from_vec(py, trunc),
            details,
            ends,
            restart,
        ))
    }

    /// The twin seed of environment `i` this episode.
    fn seed(&self, i: usize) -> Option<u64> {
        self.cores.with(i, |c| c.twin.seed())
    }
}

/// `native_steps(scene, steps, *, set=None, seed=0)`: steps the environment's core `steps`
/// times in Rust with a zero action, resetting at each episode's end, and returns the wall
/// time [s]: the Rust loop the benchmark measures `env.step` against.
#[pyfunction]
#[pyo3(signature = (scene, steps, *, set=None, seed=0))]
pub fn native_steps(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    steps: usize,
    set: Option<&Bound<'_, PyAny>>,
    seed: u64,
) -> PyResult<f64> {
    let src = source_of(scene, set, None)?;
    let mut core = Core::new(src, 0.1, true, Observe::default()).map_err(value_error)?;
    py.detach(|| {
        core.reset(seed, &[])?;
        let start = std::time::Instant::now();
        for _ in 0..steps {
            let s = core.step([0.0; 2])?;
            if s.terminated || s.truncated {
                core.reset(seed, &[])?;
            }
        }
        Ok::<f64, String>(start.elapsed().as_secs_f64())
    })
    .map_err(value_error)
}
