//! The learning environment (`ballplate/BallPlate-v1`): one step is one tick of the paper's
//! loop with the agent's action as its law — filters, supervision and the Kalman step, the
//! policy's observation, then the action through the projection (eq. 36), ball-lost
//! levelling and the PWM ([`ControlLoop::tick_with`]) — so what an agent is trained on is what
//! the policy law (`controllers::policy`) flies. The observation shown before a step is read
//! on a copy of the loop, which the step's own tick then repeats with the action.
//!
//! - **Observation**: `controllers::policy::OBSERVATION_NAMES`, scaled as documented there
//!   (the Kalman estimate, the error to the set-point, its clipped integral, u(k−1) / u_max).
//!   Before the ball is first seen and while it is lost there is no estimate: the entries are
//!   0 but for u(k−1), `estimate` is false, and the loop levels the plate whatever the action.
//! - **Action**: a ∈ [−1, 1]² (clipped), u = a · u_max per axis.
//! - **Reward**: r = 1 / (1 + (d / d₀)²) · (1 − κ |Δa|² / 8), d the true distance of the ball
//!   from the set-point at the end of the period [m], Δa the change of the (clipped) action,
//!   d₀ = `distance_scale_m`, κ = `smoothness` ∈ [0, 1]; so r ∈ [0, 1]. A ball that leaves
//!   the plate ends the episode with r = −`fall_penalty` instead: every step kept earns at
//!   least 0, so ending early never pays.
//! - **Task**: each episode a fresh draw from the environment's generator (seeded at reset):
//!   the plant keys of `randomize`, the ball's start (position and velocity), and set-points
//!   held `hold_s` each at uniform places within `setpoint_mm`; `duration_s` long.

use crate::controller::loop_settings;
use crate::overrides::{Override, parse_scene};
use crate::run_result::{End, RunResult};
use crate::scene::Scene;
use crate::schedule::{SetpointSchedule, Step};
use crate::session::{Command, Twin};
use ballplate_control::controllers::policy::{
    Mlp, OBSERVATION_LEN, PolicyObserver, action_to_target,
};
use ballplate_control::{Action, ControlLoop, Controller, LoopSettings};
use ballplate_twin::Truth;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use std::path::Path;

/// What an episode draws and how steps are scored.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskConfig {
    /// Length of an episode, s.
    pub duration_s: f64,
    /// The ball starts uniformly within ± this share of the panel's half-sizes.
    pub start_fraction: f64,
    /// The ball starts rolling at a uniform velocity within ± this per axis, mm/s.
    pub start_speed_mm_s: f64,
    /// Set-points lie uniformly within ± this [x, y] of the centre, mm.
    pub setpoint_mm: [f64; 2],
    /// Each set-point is held a uniform time in [lo, hi], s.
    pub hold_s: [f64; 2],
    /// Plant keys drawn uniformly in [lo, hi] each episode (`plant.…` only).
    pub randomize: Vec<(String, f64, f64)>,
    /// d₀ of the reward, m.
    pub distance_scale_m: f64,
    /// κ of the reward, in [0, 1].
    pub smoothness: f64,
    /// What losing the ball costs (the last step's reward is its negative).
    pub fall_penalty: f64,
}

impl Default for TaskConfig {
    fn default() -> TaskConfig {
        TaskConfig {
            duration_s: 20.0,
            start_fraction: 0.5,
            start_speed_mm_s: 100.0,
            setpoint_mm: [80.0, 60.0],
            hold_s: [2.0, 6.0],
            randomize: Vec::new(),
            distance_scale_m: 0.02,
            smoothness: 0.5,
            fall_penalty: 10.0,
        }
    }
}

impl TaskConfig {
    /// Checks every number and every randomised key (both bounds applied to `scene`). Errors
    /// name the option.
    pub fn check(&self, scene: &Scene) -> Result<(), String> {
        let finite_in = |v: f64, lo: f64, hi: f64, name: &str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} must be between {lo} and {hi}, got {v}"))
            }
        };
        finite_in(
            self.duration_s,
            scene.control_period(),
            3600.0,
            "duration_s",
        )?;
        finite_in(self.start_fraction, 0.0, 0.9, "start_fraction")?;
        finite_in(self.start_speed_mm_s, 0.0, 500.0, "start_speed_mm_s")?;
        let half = [scene.plant.plate.width_m, scene.plant.plate.height_m].map(|w| w * 500.0);
        for n in 0..2 {
            finite_in(
                self.setpoint_mm[n],
                0.0,
                0.9 * half[n],
                &format!("setpoint_mm[{n}]"),
            )?;
        }
        finite_in(self.hold_s[0], scene.control_period(), 3600.0, "hold_s[0]")?;
        finite_in(self.hold_s[1], self.hold_s[0], 3600.0, "hold_s[1]")?;
        finite_in(self.distance_scale_m, 1e-4, 1.0, "distance_scale_m")?;
        finite_in(self.smoothness, 0.0, 1.0, "smoothness")?;
        finite_in(self.fall_penalty, 0.0, 1e6, "fall_penalty")?;
        for (key, lo, hi) in &self.randomize {
            if !key.starts_with("plant.") {
                return Err(format!(
                    "randomize: key {key}: only plant.* keys can be randomised"
                ));
            }
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(format!(
                    "randomize: key {key}: bounds must be finite with lo <= hi, got ({lo}, {hi})"
                ));
            }
            for b in [lo, hi] {
                with_plant(scene, &[(key.clone(), *b)])
                    .map_err(|e| format!("randomize: key {key} = {b}: {e}"))?;
            }
        }
        Ok(())
    }
}

/// `scene` with plant keys set.
fn with_plant(scene: &Scene, keys: &[(String, f64)]) -> Result<Scene, String> {
    let text = scene.to_toml().map_err(|e| e.0)?;
    let overrides: Vec<Override> = keys
        .iter()
        .map(|(k, v)| Override {
            key: k.clone(),
            value: toml::Value::Float(*v),
        })
        .collect();
    parse_scene(&text, Path::new(&scene.name), &overrides).map_err(|e| e.0)
}

/// What an episode drew.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeStart {
    /// The twin's seed.
    pub seed: u64,
    /// The ball's start [x, y], mm.
    pub ball_mm: [f64; 2],
    /// The ball's start velocity [x, y], mm/s.
    pub velocity_mm_s: [f64; 2],
    /// The set-point schedule.
    pub setpoints: Vec<Step>,
    /// The randomised plant keys, as drawn.
    pub randomized: Vec<(String, f64)>,
}

/// What one step gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyStep {
    /// The next observation.
    pub obs: [f32; OBSERVATION_LEN],
    /// The step's reward (see the module).
    pub reward: f64,
    /// The ball left the plate (or the state diverged).
    pub terminated: bool,
    /// The episode's duration is reached.
    pub truncated: bool,
    /// How the episode ended, when it did.
    pub end: Option<End>,
    /// The observation holds a Kalman estimate.
    pub estimate: bool,
    /// True distance of the ball from the set-point at the end of the step, m.
    pub distance_m: f64,
}

/// The environment: a base scene, the task, and the episode now.
pub struct PolicyEnv {
    base: Scene,
    task: TaskConfig,
    settings: LoopSettings,
    rng: Xoshiro256PlusPlus,
    episode: Option<Episode>,
}

struct Episode {
    twin: Twin,
    control: ControlLoop<PolicyObserver>,
    obs: Option<[f32; OBSERVATION_LEN]>,
    last_action: [f32; 2],
    start: EpisodeStart,
    scene: Scene,
}

impl PolicyEnv {
    /// The environment of `scene` (its controller's loop, plant and limits) and `task`.
    pub fn new(scene: Scene, task: TaskConfig) -> Result<PolicyEnv, String> {
        task.check(&scene)?;
        if scene.controller.preset == "open_loop" {
            return Err("controller.preset: the learning environment needs a closed-loop preset's loop (filters, Kalman gain), not open_loop".into());
        }
        let settings = loop_settings(&scene)?;
        Ok(PolicyEnv {
            base: scene,
            task,
            settings,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            episode: None,
        })
    }

    /// The same environment without its episode (for another thread).
    pub fn fresh(&self) -> PolicyEnv {
        PolicyEnv {
            base: self.base.clone(),
            task: self.task.clone(),
            settings: self.settings,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            episode: None,
        }
    }

    /// The return of the episode of `seed` under `net` — its actions exactly the policy
    /// law's (`controllers::policy::PolicyLaw`) — and whether the ball stayed on.
    pub fn episode_return(&mut self, net: &Mlp, seed: u64) -> Result<(f64, bool), String> {
        let (mut obs, _) = self.reset(seed)?;
        let mut total = 0.0;
        loop {
            let s = self.step(net.forward(&obs))?;
            total += s.reward;
            obs = s.obs;
            if s.terminated || s.truncated {
                return Ok((total, !s.terminated));
            }
        }
    }

    /// [`PolicyEnv::episode_return`] of every network on every seed, on `jobs` threads
    /// (default one per core): `[net][seed]`, the same numbers whatever the threads.
    pub fn evaluate(
        &self,
        nets: &[Mlp],
        seeds: &[u64],
        jobs: Option<usize>,
    ) -> Result<Vec<Vec<(f64, bool)>>, String> {
        let pairs: Vec<(usize, u64)> = (0..nets.len())
            .flat_map(|i| seeds.iter().map(move |&s| (i, s)))
            .collect();
        let out = crate::parallel::map_until_stop(&pairs, jobs, None, &|_, _| {}, |&(i, seed)| {
            self.fresh().episode_return(&nets[i], seed)
        })
        .map_err(|e| e.to_string())?;
        let mut flat = out.into_iter();
        let mut table = Vec::with_capacity(nets.len());
        for _ in nets {
            let mut row = Vec::with_capacity(seeds.len());
            for _ in seeds {
                row.push(flat.next().flatten().ok_or("a rollout did not run")??);
            }
            table.push(row);
        }
        Ok(table)
    }

    /// The task.
    pub fn task(&self) -> &TaskConfig {
        &self.task
    }

    /// The loop's settings (limits, model, filters): what the policy law would run with.
    pub fn settings(&self) -> &LoopSettings {
        &self.settings
    }

    /// Starts an episode drawn from a generator seeded `seed`; returns the first observation
    /// and what was drawn.
    pub fn reset(&mut self, seed: u64) -> Result<([f32; OBSERVATION_LEN], EpisodeStart), String> {
        self.rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let t = &self.task;
        let rng = &mut self.rng;
        let randomized: Vec<(String, f64)> = t
            .randomize
            .iter()
            .map(|(k, lo, hi)| (k.clone(), uniform(rng, *lo, *hi)))
            .collect();
        let mut scene = with_plant(&self.base, &randomized)?;
        let half = [scene.plant.plate.width_m, scene.plant.plate.height_m].map(|w| w * 500.0);
        let ball_mm = [0, 1].map(|n| {
            let r = t.start_fraction * half[n];
            uniform(rng, -r, r)
        });
        let velocity_mm_s = [0, 1].map(|_| uniform(rng, -t.start_speed_mm_s, t.start_speed_mm_s));
        let mut setpoints = Vec::new();
        let mut at = 0.0;
        while at < t.duration_s {
            setpoints.push(Step {
                t_s: at,
                x_mm: uniform(rng, -t.setpoint_mm[0], t.setpoint_mm[0]),
                y_mm: uniform(rng, -t.setpoint_mm[1], t.setpoint_mm[1]),
            });
            at += uniform(rng, t.hold_s[0], t.hold_s[1]);
        }
        let twin_seed = rng.next_u64();
        scene.duration_s = t.duration_s;
        scene.initial.ball_mm = ball_mm;
        scene.initial.velocity_mm_s = velocity_mm_s;
        scene.initial.drop_mm = 0.0;
        scene.setpoints = SetpointSchedule::Steps {
            steps: setpoints.clone(),
        };
        scene.validate()?;
        let twin = Twin::new(&scene, Some(twin_seed))?;
        let episode_scene = scene;
        let control = ControlLoop::with_law(self.settings, PolicyObserver::default());
        let obs = observe(&twin, &control);
        let start = EpisodeStart {
            seed: twin_seed,
            ball_mm,
            velocity_mm_s,
            setpoints,
            randomized,
        };
        let first = obs.unwrap_or_else(|| empty_obs(&control));
        self.episode = Some(Episode {
            twin,
            control,
            obs,
            last_action: [0.0; 2],
            start: start.clone(),
            scene: episode_scene,
        });
        Ok((first, start))
    }

    /// One period with action `a` ∈ [−1, 1]² (clipped; refused when not finite).
    pub fn step(&mut self, a: [f32; 2]) -> Result<PolicyStep, String> {
        check_action(a)?;
        let task = &self.task;
        let e = self
            .episode
            .as_mut()
            .ok_or_else(|| "call reset() before step()".to_string())?;
        if e.twin.is_done() {
            return Err("the episode is over: call reset() first".into());
        }
        let p = e.twin.period();
        let setpoint = p.setpoint;
        if p.reset_controller {
            Controller::reset(&mut e.control);
        }
        let (target, clipped) = action_to_target(a, &self.settings.constraints);
        let clipped_a = a.map(|v| v.clamp(-1.0, 1.0));
        // The tick the observation was read on, now with the action: what the policy law does.
        let out = e
            .control
            .tick_with(p.raw, setpoint.map(|v| v as f32), |law, i| {
                law.observe(i)?;
                law.set_clipped(clipped);
                Some(Action::Target(target))
            });
        let step = e.twin.step(Command::Compare(out.compare), Some(&out));
        let end = step.end;
        let distance_m = distance(&step.truth, setpoint);
        let terminated = matches!(end, Some(End::Plant(_)));
        let da = [
            clipped_a[0] - e.last_action[0],
            clipped_a[1] - e.last_action[1],
        ];
        let reward = if terminated {
            -task.fall_penalty
        } else {
            let smooth = 1.0 - task.smoothness * f64::from(da[0] * da[0] + da[1] * da[1]) / 8.0;
            smooth / (1.0 + (distance_m / task.distance_scale_m).powi(2))
        };
        e.last_action = clipped_a;
        let obs = if end.is_some() {
            e.obs
        } else {
            observe(&e.twin, &e.control)
        };
        e.obs = obs;
        Ok(PolicyStep {
            obs: obs.unwrap_or_else(|| empty_obs(&e.control)),
            reward,
            terminated,
            truncated: matches!(end, Some(End::Completed | End::Interrupted)),
            end,
            estimate: obs.is_some(),
            distance_m,
        })
    }

    /// The episode's draw.
    pub fn start(&self) -> Option<&EpisodeStart> {
        self.episode.as_ref().map(|e| &e.start)
    }

    /// The episode's scene: the base scene with the draw applied (run it with the start's
    /// seed to replay the episode under another controller).
    pub fn episode_scene(&self) -> Option<&Scene> {
        self.episode.as_ref().map(|e| &e.scene)
    }

    /// The twin of the episode (truth, period), if one was started.
    pub fn twin(&self) -> Option<&Twin> {
        self.episode.as_ref().map(|e| &e.twin)
    }

    /// The episode so far as a run (trace, metrics; `ballplate_record` writes it).
    pub fn result(&mut self) -> Option<RunResult> {
        self.episode.as_mut().map(|e| e.twin.result())
    }
}

/// Refuses an action that is not two finite numbers (a finite one is clipped by the step):
/// a batch of environments checks every action with it before any twin moves.
pub fn check_action(a: [f32; 2]) -> Result<(), String> {
    if a.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(format!(
            "action must be two finite numbers in [-1, 1], got {a:?}"
        ))
    }
}

/// The policy's observation of the twin's coming period, read on a copy of the loop (after a
/// `controller_reset` fault, as the step will, from power-up); `None` without an estimate.
fn observe(twin: &Twin, control: &ControlLoop<PolicyObserver>) -> Option<[f32; OBSERVATION_LEN]> {
    let p = twin.period();
    let mut probe = *control;
    if p.reset_controller {
        Controller::reset(&mut probe);
    }
    let mut obs = None;
    probe.tick_with(p.raw, p.setpoint.map(|v| v as f32), |law, i| {
        obs = law.observe(i);
        None
    });
    obs
}

/// The observation without an estimate: zeros but u(k−1) / u_max.
fn empty_obs(control: &ControlLoop<PolicyObserver>) -> [f32; OBSERVATION_LEN] {
    let mut obs = [0.0; OBSERVATION_LEN];
    let s = control.settings();
    let u = control.u_prev();
    for n in 0..2 {
        if s.constraints.u_max[n] > 0.0 {
            obs[8 + n] = u[n] / s.constraints.u_max[n];
        }
    }
    obs
}

fn distance(t: &Truth, setpoint: [f64; 2]) -> f64 {
    let dx = t.ball_plate_pos[0] - setpoint[0];
    let dy = t.ball_plate_pos[1] - setpoint[1];
    (dx * dx + dy * dy).sqrt()
}

/// Uniform in [lo, hi) from 53 random bits.
fn uniform(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    let unit = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    lo + (hi - lo) * unit
}
