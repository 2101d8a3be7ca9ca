//! `ballplate/BallPlate-v1`'s native cores: a shell over `ballplate_lab::policy_env` (the
//! observation, action, reward and task are documented there and in `ballplate.env_v1`).
//! `PolicyEnvCore` is one environment; `PolicyVecCore` steps N copies of one in lock-step on
//! a few threads (`lockstep`), autoresetting those whose episode ended at the last step.

use crate::args::source;
use crate::lockstep::Lockstep;
use crate::twin::truth_dict;
use ballplate_control::controllers::policy::{OBSERVATION_NAMES, action_to_target};
use ballplate_lab::policy_env::{EpisodeStart, PolicyEnv, PolicyStep, TaskConfig, check_action};
use ballplate_lab::policy_file::parse_policy;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// One environment: the library's, with the opt-in blocks of the observation.
struct Env {
    env: PolicyEnv,
    /// Append the period's raw samples (ADC counts, no touch as 0) to the observation.
    observe_raw: bool,
    /// Append the privileged truth [x, y, vx, vy, tilt_phi, tilt_theta, servo_phi,
    /// servo_theta] (m, m/s, rad) to the observation.
    observe_truth: bool,
    /// Raw samples per period (the raw block holds twice this).
    samples: usize,
}

/// What one step gave, the observation with its opt-in blocks.
struct Stepped {
    obs: Vec<f32>,
    step: PolicyStep,
    /// The servo-arm angles the action asked for [rad] (before the projection).
    u_rad: [f32; 2],
}

impl Env {
    /// The same environment without its episode (a sub-environment of a vector env).
    fn fresh(&self) -> Env {
        Env {
            env: self.env.fresh(),
            ..*self
        }
    }

    fn obs_len(&self) -> usize {
        ballplate_control::controllers::policy::OBSERVATION_LEN
            + if self.observe_raw {
                2 * self.samples
            } else {
                0
            }
            + if self.observe_truth { 8 } else { 0 }
    }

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

    fn reset(&mut self, seed: u64) -> Result<(Vec<f32>, EpisodeStart), String> {
        let (obs, start) = self.env.reset(seed)?;
        Ok((self.extended(&obs), start))
    }

    fn step(&mut self, a: [f32; 2]) -> Result<Stepped, String> {
        let step = self.env.step(a)?;
        let (u, _) = action_to_target(a, &self.env.settings().constraints);
        Ok(Stepped {
            obs: self.extended(&step.obs),
            step,
            u_rad: u,
        })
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

/// A step's error as Python sees it: stepping out of order is a `RuntimeError` (as
/// Gymnasium's order checks raise), anything else bad input.
fn step_error(e: String) -> PyErr {
    if e.contains("reset") {
        PyRuntimeError::new_err(e)
    } else {
        PyValueError::new_err(e)
    }
}

/// The learning environment's core (`ballplate.env_v1.BallPlateEnvV1` wraps it).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct PolicyEnvCore {
    env: Env,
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
            env: Env {
                env,
                observe_raw,
                observe_truth,
                samples,
            },
        })
    }

    /// The observation's entries, in order (the policy's; the opt-in blocks follow).
    #[getter]
    fn observation_names(&self) -> Vec<&'static str> {
        OBSERVATION_NAMES.to_vec()
    }

    /// Largest servo-arm angle per axis [rad]: an action of ±1 asks for it.
    #[getter]
    fn u_max(&self) -> [f32; 2] {
        self.env.env.settings().constraints.u_max
    }

    /// Raw panel samples per period (the raw block of the observation holds twice this).
    #[getter]
    fn samples_per_period(&self) -> usize {
        self.env.samples
    }

    /// The control period T_s [s].
    #[getter]
    fn control_period(&self) -> f32 {
        self.env.env.settings().model.ts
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
        let s = py.detach(|| env.step(a)).map_err(step_error)?;
        let info = PyDict::new(py);
        info.set_item("estimate", s.step.estimate)?;
        info.set_item("distance_m", s.step.distance_m)?;
        info.set_item("u_rad", s.u_rad.to_vec())?;
        if let Some(e) = s.step.end {
            info.set_item("end", e.as_str())?;
        }
        Ok((
            PyArray1::from_vec(py, s.obs),
            s.step.reward,
            s.step.terminated,
            s.step.truncated,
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
        let env = &self.env.env;
        let table = py
            .detach(|| env.evaluate(&nets, &seeds, jobs))
            .map_err(PyValueError::new_err)?;
        let (p, s) = (nets.len(), seeds.len());
        let returns: Vec<f64> = table.iter().flatten().map(|r| r.0).collect();
        let done: Vec<bool> = table.iter().flatten().map(|r| r.1).collect();
        Ok((
            PyArray2::from_owned_array(py, shaped((p, s), returns)?),
            PyArray2::from_owned_array(py, shaped((p, s), done)?),
        ))
    }

    /// Ground truth now (privileged).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let twin = self
            .env
            .env
            .twin()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() first"))?;
        truth_dict(py, &twin.truth())
    }

    /// The episode's scene as TOML (the draw applied; run it with `start["seed"]`).
    fn episode_scene(&self) -> PyResult<String> {
        let scene = self
            .env
            .env
            .episode_scene()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() first"))?;
        scene.to_toml().map_err(|e| PyRuntimeError::new_err(e.0))
    }

    /// Writes the episode so far as a Rerun recording at `path` (through `.partial`).
    fn save_rrd(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let env = &mut self.env.env;
        py.detach(|| {
            let scene = env.episode_scene().cloned().ok_or("call reset() first")?;
            let result = env.result().ok_or("call reset() first")?;
            ballplate_record::write_run_files(&scene, &result, Some(&path), None)
                .map_err(|e| e.to_string())
        })
        .map_err(|e: String| PyOSError::new_err(e))
    }
}

fn shaped<T>(shape: (usize, usize), v: Vec<T>) -> PyResult<Array2<T>> {
    Array2::from_shape_vec(shape, v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// What one sub-environment does in a batch call.
#[derive(Clone, Copy, Debug)]
enum Job {
    /// Nothing (a reset that leaves it out).
    Idle,
    Step([f32; 2]),
    /// A new episode drawn from this seed.
    Reset(u64),
}

/// What a job gave.
enum Done {
    Idle,
    Stepped(Stepped),
    Reset(Vec<f32>, EpisodeStart),
}

fn run_job(e: &mut Env, job: &Job) -> Result<Done, String> {
    match *job {
        Job::Idle => Ok(Done::Idle),
        Job::Step(a) => e.step(a).map(Done::Stepped),
        Job::Reset(seed) => e.reset(seed).map(|(obs, start)| Done::Reset(obs, start)),
    }
}

/// The rows of an (n, 2) float32 or float64 array, whatever its strides, as f32 (as the
/// single env's `step` takes them); a `TypeError` for any other type (the Python side converts
/// those), a `ValueError` for another shape.
fn action_rows(actions: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[f32; 2]>> {
    fn rows<T: Copy>(
        a: numpy::ndarray::ArrayView2<'_, T>,
        n: usize,
        f: impl Fn(T) -> f32,
    ) -> Option<Vec<[f32; 2]>> {
        (a.shape() == [n, 2]).then(|| a.rows().into_iter().map(|r| [f(r[0]), f(r[1])]).collect())
    }
    let rows = if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f32>>() {
        rows(a.as_array(), n, |v| v)
    } else if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
        // The rounding PyO3 gives a Python float taken as f32: the single env's.
        rows(a.as_array(), n, |v| v as f32)
    } else {
        return Err(PyTypeError::new_err(
            "actions must be a float32 or float64 numpy array of shape (num_envs, 2)",
        ));
    };
    rows.ok_or_else(|| {
        PyValueError::new_err(format!(
            "actions must be ({n}, 2) numbers in [-1, 1], got shape {}",
            actions
                .getattr("shape")
                .map_or_else(|_| "none".into(), |s| s.to_string())
        ))
    })
}

/// What `PolicyVecCore.step` returns: `(obs, rewards, terminated, truncated, info, ended,
/// starts)`.
type VecStep<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
    Vec<usize>,
    Vec<(usize, Bound<'py, PyDict>)>,
);

/// N copies of one `PolicyEnvCore` stepped together with the GIL released, each thread owning
/// a fixed share of them (`ballplate.vector.BallPlateVectorEnv` wraps it).
#[pyclass(module = "ballplate._ballplate", unsendable)]
pub struct PolicyVecCore {
    envs: Lockstep<Env, Job, Result<Done, String>>,
    /// Length of one observation.
    obs_len: usize,
    /// Every environment's last observation, row after row: a reset returns the rows it
    /// leaves out as they were.
    obs: Vec<f32>,
    /// The environments whose episode ended at the last step: the next step resets them
    /// (next-step autoreset).
    ended: Vec<bool>,
}

impl PolicyVecCore {
    /// Runs `jobs` (one per environment) on the threads; the outputs in order, or the first
    /// error naming its environment.
    fn run(&mut self, py: Python<'_>, jobs: Vec<Job>) -> PyResult<Vec<Done>> {
        let envs = &self.envs;
        let outs = py.detach(|| envs.step(jobs));
        outs.into_iter()
            .enumerate()
            .map(|(i, o)| o.map_err(|e| step_error(format!("env {i}: {e}"))))
            .collect()
    }
}

#[pymethods]
impl PolicyVecCore {
    /// `PolicyVecCore(env, num_envs, num_threads=None)`: `num_envs` copies of `env`'s
    /// environment (scene, task, observation), stepped on `num_threads` threads, the
    /// caller's among them (default: one per core, at most one per environment).
    #[new]
    #[pyo3(signature = (env, num_envs, num_threads=None))]
    fn new(
        env: PyRef<'_, PolicyEnvCore>,
        num_envs: usize,
        num_threads: Option<usize>,
    ) -> PyResult<PolicyVecCore> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        if num_threads == Some(0) {
            return Err(PyValueError::new_err("num_threads must be at least 1"));
        }
        let obs_len = env.env.obs_len();
        let envs: Vec<Env> = (0..num_envs).map(|_| env.env.fresh()).collect();
        let threads = num_threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        });
        let envs = Lockstep::new(envs, threads, run_job)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the env threads: {e}")))?;
        Ok(PolicyVecCore {
            envs,
            obs_len,
            obs: vec![0.0; num_envs * obs_len],
            ended: vec![false; num_envs],
        })
    }

    /// Number of environments.
    fn __len__(&self) -> usize {
        self.envs.len()
    }

    /// Starts an episode of each environment `i` of `seeds` [(i, seed)], all at once:
    /// `(obs (N, D), starts [(i, start)])`, the rows left out as they were.
    #[allow(clippy::type_complexity)]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<(usize, u64)>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Vec<(usize, Bound<'py, PyDict>)>)> {
        let n = self.envs.len();
        let mut jobs = vec![Job::Idle; n];
        for &(i, seed) in &seeds {
            *jobs
                .get_mut(i)
                .ok_or_else(|| PyValueError::new_err(format!("env {i} of {n}")))? =
                Job::Reset(seed);
        }
        let d = self.obs_len;
        let mut starts = Vec::new();
        for (i, done) in self.run(py, jobs)?.into_iter().enumerate() {
            if let Done::Reset(obs, start) = done {
                self.obs[i * d..(i + 1) * d].copy_from_slice(&obs);
                self.ended[i] = false;
                starts.push((i, start_dict(py, &start)?));
            }
        }
        let obs = shaped((n, d), self.obs.clone())?;
        Ok((PyArray2::from_owned_array(py, obs), starts))
    }

    /// Steps every environment with its row of `actions` ((N, 2) ∈ [−1, 1], float32 or
    /// float64), all in one call — except those whose episode ended at the last step, which
    /// start the episode of their `seeds` entry [(i, seed)] instead (Gymnasium's next-step
    /// autoreset: reward 0, both flags false). Returns `(obs (N, D) float32, rewards (N,),
    /// terminated (N,), truncated (N,), info, ended, starts)`: `info` the single env's step
    /// fields as Gymnasium batches them (`estimate`, `distance_m`, `u_rad`, each with its
    /// `_key` mask of the rows stepped), `ended` the rows whose episode ended at this step,
    /// `starts` [(i, start)] of the rows reset. Every action is checked before any twin moves.
    #[pyo3(signature = (actions, seeds=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        seeds: Option<Vec<(usize, u64)>>,
    ) -> PyResult<VecStep<'py>> {
        let n = self.envs.len();
        let rows = action_rows(actions, n)?;
        let seeds = seeds.unwrap_or_default();
        let mut jobs = Vec::with_capacity(n);
        for (i, a) in rows.into_iter().enumerate() {
            if self.ended[i] {
                let seed = seeds.iter().find(|s| s.0 == i).ok_or_else(|| {
                    PyRuntimeError::new_err(format!(
                        "env {i}: its episode ended: the autoreset needs its seed"
                    ))
                })?;
                jobs.push(Job::Reset(seed.1));
            } else {
                check_action(a).map_err(|e| PyValueError::new_err(format!("env {i}: {e}")))?;
                jobs.push(Job::Step(a));
            }
        }
        let d = self.obs_len;
        let mut reward = vec![0.0; n];
        let mut term = vec![false; n];
        let mut trunc = vec![false; n];
        let mut estimate = vec![false; n];
        let mut distance = vec![0.0; n];
        let mut u_rad = vec![0.0; 2 * n];
        let mut stepped = vec![false; n];
        let mut ended = Vec::new();
        let mut starts = Vec::new();
        let mut ends = Vec::new();
        for (i, done) in self.run(py, jobs)?.into_iter().enumerate() {
            let row = i * d..(i + 1) * d;
            match done {
                Done::Stepped(s) => {
                    self.obs[row].copy_from_slice(&s.obs);
                    let p = s.step;
                    reward[i] = p.reward;
                    term[i] = p.terminated;
                    trunc[i] = p.truncated;
                    estimate[i] = p.estimate;
                    distance[i] = p.distance_m;
                    u_rad[2 * i] = f64::from(s.u_rad[0]);
                    u_rad[2 * i + 1] = f64::from(s.u_rad[1]);
                    stepped[i] = true;
                    self.ended[i] = p.terminated || p.truncated;
                    if self.ended[i] {
                        ended.push(i);
                    }
                    if let Some(e) = p.end {
                        ends.push((i, e.as_str()));
                    }
                }
                Done::Reset(obs, start) => {
                    self.obs[row].copy_from_slice(&obs);
                    self.ended[i] = false;
                    starts.push((i, start_dict(py, &start)?));
                }
                Done::Idle => {}
            }
        }
        // The single env's info, batched as Gymnasium's `VectorEnv._add_info` would: a
        // value per row and a mask of the rows that have it.
        let info = PyDict::new(py);
        let mask = || PyArray1::from_slice(py, &stepped);
        info.set_item("estimate", PyArray1::from_vec(py, estimate))?;
        info.set_item("_estimate", mask())?;
        info.set_item("distance_m", PyArray1::from_vec(py, distance))?;
        info.set_item("_distance_m", mask())?;
        info.set_item(
            "u_rad",
            PyArray2::from_owned_array(py, shaped((n, 2), u_rad)?),
        )?;
        info.set_item("_u_rad", mask())?;
        if !ends.is_empty() {
            let numpy = py.import("numpy")?;
            let end = numpy.call_method1("full", (n, py.None(), "object"))?;
            let mut has = vec![false; n];
            for (i, e) in ends {
                end.set_item(i, e)?;
                has[i] = true;
            }
            info.set_item("end", end)?;
            info.set_item("_end", PyArray1::from_vec(py, has))?;
        }
        let obs = shaped((n, d), self.obs.clone())?;
        Ok((
            PyArray2::from_owned_array(py, obs),
            PyArray1::from_vec(py, reward),
            PyArray1::from_vec(py, term),
            PyArray1::from_vec(py, trunc),
            info,
            ended,
            starts,
        ))
    }
}
