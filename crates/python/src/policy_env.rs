//! `ballplate/BallPlate-v1`'s native core: a shell over `ballplate_lab::policy_env` (the
//! observation, action, reward and task are documented there and in `ballplate.env_v1`).

use crate::args::source;
use crate::twin::truth_dict;
use ballplate_control::controllers::policy::{OBSERVATION_NAMES, action_to_target};
use ballplate_lab::policy_env::{EpisodeStart, PolicyEnv, TaskConfig};
use ballplate_lab::policy_file::parse_policy;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The learning environment's core (`ballplate.env_v1.BallPlateEnvV1` wraps it).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct PolicyEnvCore {
    env: PolicyEnv,
    /// Append the period's raw samples (ADC counts, no touch as 0) to the observation.
    observe_raw: bool,
    /// Append the privileged truth [x, y, vx, vy, tilt_phi, tilt_theta, servo_phi,
    /// servo_theta] (m, m/s, rad) to the observation.
    observe_truth: bool,
    /// Raw samples per period (the raw block holds twice this).
    samples: usize,
}

impl PolicyEnvCore {
    /// The observation with the opt-in blocks after it.
    fn extended(&self, obs: &[f32]) -> Vec<f32> {
        let mut out = obs.to_vec();
        let Some(twin) = self.env.twin() else {
            return out;
        };
        if self.observe_raw {
            let start = out.len();
            out.resize(start + 2 * self.samples, 0.0);
            for (slot, s) in out[start..].chunks_mut(2).zip(twin.period().raw) {
                for n in 0..2 {
                    slot[n] = if s[n].is_finite() { s[n] } else { 0.0 };
                }
            }
        }
        if self.observe_truth {
            let t = twin.truth();
            for v in t
                .ball_plate_pos
                .iter()
                .chain(&t.ball_plate_vel)
                .chain(&t.plate_tilt)
                .chain(&t.servo_angle)
            {
                out.push(*v as f32);
            }
        }
        out
    }
}

fn start_dict<'py>(py: Python<'py>, s: &EpisodeStart) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("seed", s.seed)?;
    d.set_item("ball_mm", s.ball_mm.to_vec())?;
    d.set_item("velocity_mm_s", s.velocity_mm_s.to_vec())?;
    let steps: Vec<(f64, f64, f64)> = s
        .setpoints
        .iter()
        .map(|p| (p.t_s, p.x_mm, p.y_mm))
        .collect();
    d.set_item("setpoints", steps)?;
    let r = PyDict::new(py);
    for (k, v) in &s.randomized {
        r.set_item(k, v)?;
    }
    d.set_item("randomized", r)?;
    Ok(d)
}

#[pymethods]
impl PolicyEnvCore {
    /// `PolicyEnvCore(scene, *, set=None, plant=None, duration_s=20, start_fraction=0.5,
    /// start_speed_mm_s=100, setpoint_mm=(80, 60), hold_s=(2, 6), randomize=[],
    /// distance_scale_m=0.02, smoothness=0.5, fall_penalty=10, observe_raw=False,
    /// observe_truth=False)`.
    #[new]
    #[pyo3(signature = (scene, *, set=None, plant=None, duration_s=20.0, start_fraction=0.5, start_speed_mm_s=100.0, setpoint_mm=(80.0, 60.0), hold_s=(2.0, 6.0), randomize=Vec::new(), distance_scale_m=0.02, smoothness=0.5, fall_penalty=10.0, observe_raw=false, observe_truth=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        set: Option<&Bound<'_, PyAny>>,
        plant: Option<PathBuf>,
        duration_s: f64,
        start_fraction: f64,
        start_speed_mm_s: f64,
        setpoint_mm: (f64, f64),
        hold_s: (f64, f64),
        randomize: Vec<(String, f64, f64)>,
        distance_scale_m: f64,
        smoothness: f64,
        fall_penalty: f64,
        observe_raw: bool,
        observe_truth: bool,
    ) -> PyResult<PolicyEnvCore> {
        let src = source(scene, set, plant)?;
        let task = TaskConfig {
            duration_s,
            start_fraction,
            start_speed_mm_s,
            setpoint_mm: [setpoint_mm.0, setpoint_mm.1],
            hold_s: [hold_s.0, hold_s.1],
            randomize,
            distance_scale_m,
            smoothness,
            fall_penalty,
        };
        let (env, samples) = py
            .detach(|| {
                let scene = src.scene(&[])?;
                // What the twin samples a period: the raw block's length.
                let samples = ballplate_lab::Twin::new(&scene, None)
                    .map_err(|e| src.context(e))?
                    .samples_per_period();
                PolicyEnv::new(scene, task)
                    .map(|e| (e, samples))
                    .map_err(|e| src.context(e))
            })
            .map_err(PyValueError::new_err)?;
        Ok(PolicyEnvCore {
            env,
            observe_raw,
            observe_truth,
            samples,
        })
    }

    /// The observation's entries, in order.
    #[getter]
    fn observation_names(&self) -> Vec<&'static str> {
        OBSERVATION_NAMES.to_vec()
    }

    /// Largest servo-arm angle per axis [rad]: an action of ±1 asks for it.
    #[getter]
    fn u_max(&self) -> [f32; 2] {
        self.env.settings().constraints.u_max
    }

    /// Raw panel samples per period (the raw block of the observation holds twice this).
    #[getter]
    fn samples_per_period(&self) -> usize {
        self.samples
    }

    /// The control period T_s [s].
    #[getter]
    fn control_period(&self) -> f32 {
        self.env.settings().model.ts
    }

    /// Starts an episode drawn from a generator seeded `seed`: `(obs, start)`, `start` the
    /// draw (twin seed, ball start, set-points, randomised keys).
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let env = &mut self.env;
        let (obs, start) = py
            .detach(|| env.reset(seed))
            .map_err(PyValueError::new_err)?;
        let obs = self.extended(&obs);
        Ok((PyArray1::from_vec(py, obs), start_dict(py, &start)?))
    }

    /// One period with action `a` ∈ [−1, 1]² (clipped): `(obs, reward, terminated,
    /// truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        a: [f32; 2],
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let env = &mut self.env;
        let s = py.detach(|| env.step(a)).map_err(|e| {
            if e.contains("reset") {
                PyRuntimeError::new_err(e)
            } else {
                PyValueError::new_err(e)
            }
        })?;
        let info = PyDict::new(py);
        info.set_item("estimate", s.estimate)?;
        info.set_item("distance_m", s.distance_m)?;
        let (u, _) = action_to_target(a, &self.env.settings().constraints);
        info.set_item("u_rad", u.to_vec())?;
        if let Some(e) = s.end {
            info.set_item("end", e.as_str())?;
        }
        Ok((
            PyArray1::from_vec(py, self.extended(&s.obs)),
            s.reward,
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The return of each policy (policy-file JSON text) on each seed's episode, flown by
    /// the policy law in Rust on every core: `(returns (P, S), completed (P, S))`.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (policies, seeds, jobs=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        policies: Vec<String>,
        seeds: Vec<u64>,
        jobs: Option<usize>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<bool>>)> {
        let nets = policies
            .iter()
            .enumerate()
            .map(|(i, text)| {
                parse_policy(text.as_bytes())
                    .map(|n| *n)
                    .map_err(|e| PyValueError::new_err(format!("policies[{i}]: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let env = &self.env;
        let table = py
            .detach(|| env.evaluate(&nets, &seeds, jobs))
            .map_err(PyValueError::new_err)?;
        let (p, s) = (nets.len(), seeds.len());
        let returns: Vec<f64> = table.iter().flatten().map(|r| r.0).collect();
        let done: Vec<bool> = table.iter().flatten().map(|r| r.1).collect();
        let shape = |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(e.to_string());
        Ok((
            PyArray2::from_owned_array(py, Array2::from_shape_vec((p, s), returns).map_err(shape)?),
            PyArray2::from_owned_array(py, Array2::from_shape_vec((p, s), done).map_err(shape)?),
        ))
    }

    /// Ground truth now (privileged).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let twin = self
            .env
            .twin()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() first"))?;
        truth_dict(py, &twin.truth())
    }

    /// The episode's scene as TOML (the draw applied; run it with `start["seed"]`).
    fn episode_scene(&self) -> PyResult<String> {
        let scene = self
            .env
            .episode_scene()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() first"))?;
        scene.to_toml().map_err(|e| PyRuntimeError::new_err(e.0))
    }

    /// Writes the episode so far as a Rerun recording at `path` (through `.partial`).
    fn save_rrd(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let env = &mut self.env;
        py.detach(|| {
            let scene = env.episode_scene().cloned().ok_or("call reset() first")?;
            let result = env.result().ok_or("call reset() first")?;
            ballplate_record::write_run_files(&scene, &result, Some(&path), None)
                .map_err(|e| e.to_string())
        })
        .map_err(|e: String| PyOSError::new_err(e))
    }
}
