//! Scenes: one TOML file describes one experiment. Defaults are the paper's lab; a scene only
//! says what differs. Unknown keys are rejected, and every error names the file, the line or
//! key, and what was expected.

use crate::check::{finite, one_of, positive};
use crate::design_model::DesignModel;
use crate::faults::FaultSpec;
use crate::faults::spec::Fault;
use crate::metrics::MetricSettings;
use crate::schedule::SetpointSchedule;
use ballplate_design::mpc::PREDICTION_HORIZON_MAX;
use ballplate_design::presets::paper;
use ballplate_design::{ControllerKind, Preset};
use ballplate_twin::PlantParams;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A whole experiment.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name, used for output files. Default: the file's stem.
    #[serde(default)]
    pub name: String,
    /// One line on what the scene shows (recorded with the run). Default: empty.
    #[serde(default)]
    pub description: String,
    /// Length of the run in simulated time, at least one control period and at most one day.
    /// Default 60: the paper's figures show 60 s runs.
    #[serde(default = "default_duration")]
    #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0, "maximum" = 86400))]
    pub duration_s: f64,
    /// Seed of every random draw (panel noise and errors); the same scene and seed give the
    /// same run. Default 0.
    #[serde(default)]
    #[schemars(extend("x-unit" = "1"))]
    pub seed: u64,
    /// The controller that runs (the paper's presets, §3 and §5).
    pub controller: ControllerSpec,
    /// The model the controller is designed on (eq. 9-14). Default: the paper's nominal model
    /// of §2, whatever the plant; a plant that differs from it runs the same gains (a model
    /// mismatch).
    #[serde(default)]
    pub model: DesignModel,
    /// The set-point trajectory. Default: six steps held 10 s each (the paper does not print
    /// its schedule; see `crates/lab/src/schedule.rs`).
    #[serde(default)]
    pub setpoints: SetpointSchedule,
    /// Where the ball starts.
    #[serde(default)]
    pub initial: InitialSpec,
    /// The plant: ball, plate, linkage, servos, PWM, panel and physics settings.
    #[serde(default)]
    pub plant: PlantParams,
    /// The §4.1 sample filters of the controller.
    #[serde(default)]
    pub filters: FilterSpec,
    /// Noise assumptions of the Kalman filter's design.
    #[serde(default)]
    pub kalman: KalmanSpec,
    /// Limits of the constraint projection (eq. 32-33, 36).
    #[serde(default)]
    pub constraints: ConstraintSpec,
    /// The firmware's PWM scaling (Listing 1).
    #[serde(default)]
    pub pwm: PwmSpec,
    /// Definitions the run's metrics use (settling band, stall).
    #[serde(default)]
    pub metrics: MetricSpec,
    /// The controller's rules for a ball it does not see (`ballplate_control::supervision`).
    #[serde(default)]
    pub supervision: SupervisionSpec,
    /// Faults injected into the run, in any order (`crates/lab/src/faults/`). Default: none.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
}

/// The tick's supervision rules (not in the paper, whose filters hold the last reading through
/// any dropout; 0 turns a rule off and gives the paper's loop).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisionSpec {
    /// A ball seen on neither axis for longer than this restarts the loop, which levels the
    /// plate until the ball is seen again. Default 0.5: chosen, far beyond the panel's
    /// dropouts in normal running (a bounce lasts a few 1 ms samples), short beside the
    /// second a ball takes to roll off a tilted plate. Rounded to whole control periods.
    #[schemars(extend("x-unit" = "s", "minimum" = 0, "maximum" = 3600))]
    pub level_after_unseen_s: f64,
    /// An axis with no touch for this long while the other axis reads the ball is flagged
    /// dead; its servo is levelled and its held reading ignored. Default 0.25: chosen, five
    /// periods, so a dead axis is flagged well within a second. Rounded to whole periods.
    #[schemars(extend("x-unit" = "s", "minimum" = 0, "maximum" = 3600))]
    pub dead_axis_after_s: f64,
}

impl Default for SupervisionSpec {
    fn default() -> Self {
        Self {
            level_after_unseen_s: ballplate_design::LEVEL_AFTER_UNSEEN_S,
            dead_axis_after_s: ballplate_design::DEAD_AXIS_AFTER_S,
        }
    }
}

fn default_duration() -> f64 {
    60.0
}

/// The controller: a preset of the paper plus overrides, or `open_loop`. An unset key takes
/// the preset's value (`ballplate design PRESET --json` prints them).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The paper's controller (§3, §5) or `open_loop` (servo angles from `schedule`).
    #[schemars(extend("enum" = ["p", "pi", "pd", "pid", "lqr1", "lqr2", "lqr3", "mpc1", "mpc2", "mpc3", "open_loop"]))]
    pub preset: String,
    /// MPC law form: `reduced` (the few gains of eq. 35, default) or `literal` (the whole
    /// K_nu product of eq. 34).
    #[schemars(extend("enum" = ["reduced", "literal"]))]
    pub law: Option<String>,
    /// MPC solver: `explicit` (default: the unconstrained law of eq. 34, its move projected
    /// onto the limits, eq. 36, as the paper flies it) or `qp` (the limits imposed on every
    /// move of the control horizon, a QP per axis solved each period; the move is the explicit
    /// law's wherever that meets every limit; under `--pil` in the firmware's `pil_qp` image).
    #[schemars(extend("enum" = ["explicit", "qp"]))]
    pub solver: Option<String>,
    /// The servo lag [x, y] the MPC's model includes [s]: set, the preset's horizons and
    /// weights are designed on each axis's model augmented with the arm's first-order response
    /// (state [x, ẋ, ϕ]), with a Kalman filter of its own on it (the lag-aware MPC, named
    /// `<preset>_lag` in runs; `ballplate_control::controllers::lag_aware_mpc`). Unset: the
    /// paper's model, which takes the commanded angle as the arm's. From 0.001 to 1 s; MPC
    /// presets only, with the explicit solver and the reduced law; software in the loop only.
    #[schemars(extend("x-unit" = "s", "minimum" = 0.001, "maximum" = 1))]
    pub lag_s: Option<[f64; 2]>,
    /// MPC prediction model: `linear` (default: eq. 13-14 with sin ϕ ≈ ϕ, the paper's) or
    /// `nonlinear` (eq. 9-12 uncut: the ball accelerates at C sin ϕ; the preset's gains act on
    /// v = sin ϕ, with a Kalman filter of its own on that model, and the law asks for
    /// ϕ = asin v; `ballplate_control::controllers::nonlinear_mpc`, named `<preset>_nl` in
    /// runs). MPC presets only, with the explicit solver and without `lag_s`; software in the
    /// loop only.
    #[schemars(extend("enum" = ["linear", "nonlinear"]))]
    pub prediction: Option<String>,
    /// A learned policy file (JSON, `crates/lab/src/policy_file.rs`) to run as the law in the
    /// preset's loop: the preset's filters, Kalman gain, limits and PWM stay, its law is
    /// replaced by the policy's network (`ballplate_control::controllers::policy`). A relative
    /// path is from the scene file's directory (given with `--set`, from the working
    /// directory). Runs name the controller `policy_<file
    /// stem>`. Not with `open_loop`, `solver` or `lag_s`. Under `--pil` the firmware's
    /// `pil_policy` image flies it, its weights sent over the link.
    pub policy: Option<String>,
    /// Design model: `zoh` (default: the exact zero-order hold the paper's gains come from) or
    /// `euler` (the form eq. 21 prints).
    #[schemars(extend("enum" = ["zoh", "euler"]))]
    pub discretisation: Option<String>,
    /// Control period T_s; a whole number of physics steps (`plant.physics.dt_s`). Unset: 0.05
    /// (§4.1, TIM3 at 20 Hz).
    #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0))]
    pub ts_s: Option<f64>,
    /// MPC prediction horizon N. Unset: the preset's (§5). At most 400 (20 s at 50 ms, five
    /// times the paper's longest horizon; `ballplate_design::mpc::PREDICTION_HORIZON_MAX`).
    #[schemars(extend("x-unit" = "1", "minimum" = 1, "maximum" = PREDICTION_HORIZON_MAX))]
    pub n: Option<usize>,
    /// MPC control horizon N_u, at most N. Unset: the preset's (§5).
    #[schemars(extend("x-unit" = "1", "minimum" = 1))]
    pub nu: Option<usize>,
    /// MPC move weights λ per axis [x, y] (eq. 25). Unset: the preset's (§5).
    #[schemars(extend("x-unit" = "1/rad²"), inner(range(min = 0)))]
    pub lambda: Option<[f64; 2]>,
    /// MPC output weight ψ (eq. 25). Unset: the preset's (§5).
    #[schemars(extend("x-unit" = "1/m²", "minimum" = 0))]
    pub psi: Option<f64>,
    /// LQR state weights Q = diag(q) (SI states: m, m/s, per axis). Unset: the preset's (§5).
    #[schemars(extend("x-unit" = "SI"), inner(range(min = 0)))]
    pub q: Option<[f64; 4]>,
    /// LQR input weights R = diag(r). Unset: the preset's (§5).
    #[schemars(extend("x-unit" = "1/rad²"), inner(range(min = 0)))]
    pub r: Option<[f64; 2]>,
    /// LQR by pole placement: closed-loop poles [re, im] per axis, each a conjugate pair, in
    /// the z-plane. Unset: the preset's weights decide.
    #[schemars(extend("x-unit" = "1"))]
    pub poles: Option<[[f64; 2]; 2]>,
    /// PID gains per axis [x, y] in the paper's units (error mm in, arm degrees out). Unset:
    /// the preset's (Table 2).
    #[schemars(extend("x-unit" = "°/mm"), inner(range(min = 0)))]
    pub k: Option<[f64; 2]>,
    /// PID integral times T_i per axis [x, y]. Unset: the preset's (Table 2).
    #[schemars(extend("x-unit" = "s"), inner(range(min = 0)))]
    pub ti: Option<[f64; 2]>,
    /// PID derivative times T_d per axis [x, y]. Unset: the preset's (Table 2).
    #[schemars(extend("x-unit" = "s"), inner(range(min = 0)))]
    pub td: Option<[f64; 2]>,
    /// What the PID's derivative part differentiates: `estimate` (default: the Kalman
    /// velocity, as the firmware does), `measurement` (the filtered panel position's change
    /// over the period, the variant that "causes the whole system to vibrate strongly", §5) or
    /// `estimate_difference` (the Kalman position's change over the period, another reading of
    /// §5's "estimate"). PID presets only.
    #[schemars(extend("enum" = ["estimate", "measurement", "estimate_difference"]))]
    pub derivative: Option<String>,
    /// What the PID's integral does: `anti_windup` (default: conditional integration, no
    /// growth while the output sits at a limit and the error pushes it out) or `reset_at_step`
    /// (the same, and an axis' integral emptied when its set-point steps). The paper names
    /// neither. PID presets only.
    #[schemars(extend("enum" = ["anti_windup", "reset_at_step"]))]
    pub integral: Option<String>,
    /// `open_loop` only: servo-arm angles held from each step's time on. Default: none.
    #[serde(default)]
    pub schedule: Vec<OpenLoopStep>,
}

/// One open-loop step: the arm angles from `t_s` on.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OpenLoopStep {
    /// Time the step starts.
    #[schemars(extend("x-unit" = "s"))]
    pub t_s: f64,
    /// Servo-arm angle ϕ of the x axis.
    #[schemars(extend("x-unit" = "°"))]
    pub phi_deg: f64,
    /// Servo-arm angle θ of the y axis.
    #[schemars(extend("x-unit" = "°"))]
    pub theta_deg: f64,
}

/// Where the ball starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Position [x, y] of the ball at rest at t = 0, from the panel centre; on the panel
    /// (|x| < width/2, |y| < height/2). Default [0, 0]: the paper's runs start at the centre.
    #[serde(default)]
    #[schemars(extend("x-unit" = "mm"))]
    pub ball_mm: [f64; 2],
    /// Height of the ball's lowest point above the plate at the start, mm: 0 = resting on it,
    /// more = dropped from there at t = 0 (bouncing studies). At most 500 mm. Default 0.
    #[serde(default)]
    #[schemars(extend("x-unit" = "mm", "minimum" = 0, "maximum" = 500))]
    pub drop_mm: f64,
    /// Velocity [x, y] of the ball at t = 0, rolling without slip on the level plate (a flick
    /// of a finger; randomised starts of the learning environment). Not with `drop_mm`. At most
    /// 2000 mm/s per axis: faster, the ball crosses the 322 mm panel in under three periods.
    /// Default [0, 0]: at rest.
    #[serde(default)]
    #[schemars(extend("x-unit" = "mm/s"))]
    pub velocity_mm_s: [f64; 2],
}

/// The §4.1 sample filters.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FilterSpec {
    /// How one period's panel samples become one position: `mean` (eq. 37, the paper's) or
    /// `median`. Default `mean`.
    #[schemars(extend("enum" = ["mean", "median"]))]
    pub averaging: String,
    /// A sample further than this from the last good one is a false reading and is dropped.
    /// Default 20: chosen; the ball moves < 1 mm per 1 ms sample even at 0.5 m/s.
    #[schemars(extend("x-unit" = "mm", "exclusiveMinimum" = 0))]
    pub jump_threshold_mm: f64,
    /// After this many dropped samples in a row the filter accepts the new position (the ball
    /// really moved). Default 25: chosen, half a period.
    #[schemars(extend("x-unit" = "sample"))]
    pub reacquire_after: u16,
    /// Panel samples per period the filters get, the last n of the period (`None`: every
    /// physics step's, 50 at 1 ms and 20 Hz as in the paper; a larger n also gives every
    /// step's).
    #[schemars(extend("x-unit" = "sample", "minimum" = 1))]
    pub samples_per_period: Option<usize>,
}

impl Default for FilterSpec {
    fn default() -> Self {
        let f = ballplate_control::FilterConfig::paper();
        Self {
            averaging: "mean".into(),
            // In µm steps: the f32 threshold read back as f64 is 19.99999955 mm.
            jump_threshold_mm: (f64::from(f.jump_threshold_m) * 1e6).round() / 1e3,
            reacquire_after: f.reacquire_after,
            samples_per_period: None,
        }
    }
}

/// Noise assumptions of the Kalman filter design (unset = the design's defaults).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KalmanSpec {
    /// Standard deviation of the white acceleration disturbance. Unset: the design's default
    /// (`crates/design/src/kalman.rs`).
    #[schemars(extend("x-unit" = "m/s²", "exclusiveMinimum" = 0))]
    pub sigma_accel: Option<f64>,
    /// Standard deviation of the filtered position measurement. Unset: the design's default.
    #[schemars(extend("x-unit" = "mm", "exclusiveMinimum" = 0))]
    pub sigma_position_mm: Option<f64>,
}

/// Eq. 32-33 limits for the projection of eq. 36.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintSpec {
    /// Largest servo-arm angle |ϕ|, |θ|. Default 20 (eq. 38-39); at most 60, the servo's travel
    /// (§4.1).
    #[schemars(extend("x-unit" = "°", "exclusiveMinimum" = 0, "maximum" = 60))]
    pub u_max_deg: f64,
    /// Largest move per period |Δu|. Unset (default): no rate constraint, the paper's setting.
    #[schemars(extend("x-unit" = "°", "exclusiveMinimum" = 0))]
    pub du_max_deg: Option<f64>,
}

impl Default for ConstraintSpec {
    fn default() -> Self {
        Self {
            u_max_deg: 20.0,
            du_max_deg: None,
        }
    }
}

/// The firmware's PWM scaling (Listing 1).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PwmSpec {
    /// Compare ticks per degree of arm angle. Default 10 (Listing 1: u·10·180/π).
    #[schemars(extend("x-unit" = "tick/°", "exclusiveMinimum" = 0))]
    pub ticks_per_degree: f64,
    /// Compare value at u = 0 per axis [x, y]. Default [1150, 1100] (Listing 1).
    #[schemars(extend("x-unit" = "tick"))]
    pub offset_ticks: [f64; 2],
    /// Smallest compare value per axis; at most `max_ticks`. Default [900, 900]: the servo's
    /// shortest pulse (§4.1).
    #[schemars(extend("x-unit" = "tick"))]
    pub min_ticks: [u16; 2],
    /// Largest compare value per axis. Default [1300, 1300] (Listing 1's clamp).
    #[schemars(extend("x-unit" = "tick"))]
    pub max_ticks: [u16; 2],
}

impl Default for PwmSpec {
    fn default() -> Self {
        let p = ballplate_control::PwmScaling::PAPER;
        Self {
            ticks_per_degree: f64::from(p.ticks_per_degree),
            offset_ticks: [f64::from(p.offset[0]), f64::from(p.offset[1])],
            min_ticks: p.min_ticks,
            max_ticks: p.max_ticks,
        }
    }
}

/// Definitions the metrics use.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MetricSpec {
    /// Settling band: an axis has settled when it stays within this of its set-point. Default
    /// 3: chosen, below the "few millimetres" by which MPC2's ball stalls (§5) and above the
    /// filtered panel noise; Table 4 does not state its band.
    #[schemars(extend("x-unit" = "mm", "exclusiveMinimum" = 0))]
    pub settling_band_mm: f64,
    /// Shortest rest outside the settling band, while a set-point is held, that counts as a
    /// stall. Default 1: chosen.
    #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0))]
    pub stall_min_s: f64,
    /// Speed below which the ball counts as at rest. Default 2: chosen.
    #[schemars(extend("x-unit" = "mm/s", "exclusiveMinimum" = 0))]
    pub rest_speed_mm_s: f64,
}

impl Default for MetricSpec {
    fn default() -> Self {
        let m = MetricSettings::default();
        Self {
            settling_band_mm: m.band_m * 1e3,
            stall_min_s: m.stall_min_s,
            rest_speed_mm_s: m.rest_speed_mps * 1e3,
        }
    }
}

impl MetricSpec {
    /// The metric definitions' tunables in SI units.
    pub fn settings(&self) -> MetricSettings {
        MetricSettings {
            band_m: self.settling_band_mm * 1e-3,
            stall_min_s: self.stall_min_s,
            rest_speed_mps: self.rest_speed_mm_s * 1e-3,
            ..MetricSettings::default()
        }
    }
}

/// A bad scene: one sentence naming the file, the line or key and the expectation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError(pub String);

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SceneError {}

/// A TOML error as one line: file, line (when the error has a place in `text`), message.
pub fn toml_error(text: &str, path: &Path, e: &toml::de::Error) -> SceneError {
    let line = e
        .span()
        .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    let msg = error_message(text, e);
    match line {
        Some(l) => SceneError(format!("{}:{l}: {msg}", path.display())),
        None => SceneError(format!("{}: {msg}", path.display())),
    }
}

/// The error's message on one line, led by the dotted key it points at when there is one:
/// toml's own message for a value of the wrong type names the type, not the key.
pub(crate) fn error_message(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span().and_then(|s| key_at(text, s.start)) {
        Some(key) => format!("key {key}: {msg}"),
        None => msg,
    }
}

/// The dotted key of the `key = value` line, or the `[table]` header, holding byte `offset`
/// of `text`: the line's key under the nearest header above it. `None` inside a value that
/// spans lines (a multi-line array), where no key starts the line.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("").trim();
    let header = |l: &str| {
        let l = l.trim();
        l.starts_with('[').then(|| {
            l.trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string()
        })
    };
    if let Some(h) = header(line) {
        return Some(h);
    }
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_matches('"');
    if key.is_empty() || key.contains(char::is_whitespace) {
        return None;
    }
    match text[..start].lines().rev().find_map(header) {
        Some(h) if !h.is_empty() => Some(format!("{h}.{key}")),
        _ => Some(key.to_string()),
    }
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            SceneError(format!(
                "{}: cannot read the scene file: {e}",
                path.display()
            ))
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scene text; `path` names it in errors and gives the default name.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let mut scene: Scene = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
        scene.finish(path)?;
        Ok(scene)
    }

    /// The scene as TOML with every default spelled out: what a run used, for its records.
    pub fn to_toml(&self) -> Result<String, SceneError> {
        toml::to_string(self)
            .map_err(|e| SceneError(format!("cannot write the scene as TOML: {e}")))
    }

    /// After deserialising: the default name from `path`, then validation.
    pub(crate) fn finish(&mut self, path: &Path) -> Result<(), SceneError> {
        if self.name.is_empty() {
            self.name = path
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
        }
        // A policy file is found from the scene's own directory, wherever the run starts.
        if let Some(policy) = &self.controller.policy {
            let p = Path::new(policy);
            if p.is_relative() {
                let joined = path.parent().unwrap_or(Path::new("")).join(p);
                // Absolute, so a scene finished again (after `--set`) does not join twice.
                let full = std::path::absolute(&joined).unwrap_or(joined);
                self.controller.policy = Some(full.to_string_lossy().into_owned());
            }
        }
        self.validate()
            .map_err(|m| SceneError(format!("{}: {m}", path.display())))
    }

    /// The control period T_s in s: the controller's own, or the design default (0.05 s).
    pub fn control_period(&self) -> f64 {
        self.controller
            .ts_s
            .unwrap_or(ballplate_design::DesignOptions::default().ts)
    }

    /// Checks every number against its meaning. The message names the key.
    pub fn validate(&self) -> Result<(), String> {
        positive(self.duration_s, "duration_s")?;
        if self.duration_s > 24.0 * 3600.0 {
            return Err(format!(
                "duration_s must be at most one day, got {}",
                self.duration_s
            ));
        }
        self.setpoints.validate()?;
        self.plant.validate().map_err(|e| e.to_string())?;
        self.model.validate()?;
        for (i, v) in self.initial.ball_mm.iter().enumerate() {
            finite(*v, &format!("initial.ball_mm[{i}]"))?;
        }
        let half = [
            self.plant.plate.width_m * 500.0,
            self.plant.plate.height_m * 500.0,
        ];
        for n in 0..2 {
            if self.initial.ball_mm[n].abs() >= half[n] {
                return Err(format!(
                    "initial.ball_mm[{n}] must lie on the panel (|value| < {} mm), got {}",
                    half[n], self.initial.ball_mm[n]
                ));
            }
        }
        for (i, v) in self.initial.velocity_mm_s.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= 2000.0) {
                return Err(format!(
                    "initial.velocity_mm_s[{i}] must be a number within ±2000 mm/s, got {v}"
                ));
            }
        }
        if self.initial.drop_mm > 0.0 && self.initial.velocity_mm_s != [0.0; 2] {
            return Err("initial.velocity_mm_s and initial.drop_mm: a dropped ball starts at rest; set one of them".into());
        }
        if !(self.initial.drop_mm.is_finite() && (0.0..=500.0).contains(&self.initial.drop_mm)) {
            return Err(format!(
                "initial.drop_mm must be between 0 and 500 mm, got {}",
                self.initial.drop_mm
            ));
        }
        if self.filters.samples_per_period == Some(0) {
            return Err("filters.samples_per_period must be at least 1".into());
        }
        one_of(
            Some(&self.filters.averaging),
            "filters.averaging",
            ["mean", "median"],
        )?;
        positive(self.filters.jump_threshold_mm, "filters.jump_threshold_mm")?;
        if let Some(s) = self.kalman.sigma_accel {
            positive(s, "kalman.sigma_accel")?;
        }
        if let Some(s) = self.kalman.sigma_position_mm {
            positive(s, "kalman.sigma_position_mm")?;
        }
        positive(self.constraints.u_max_deg, "constraints.u_max_deg")?;
        if self.constraints.u_max_deg > 60.0 {
            return Err(format!(
                "constraints.u_max_deg must be at most 60 (the servo's travel), got {}",
                self.constraints.u_max_deg
            ));
        }
        if let Some(d) = self.constraints.du_max_deg {
            positive(d, "constraints.du_max_deg")?;
        }
        positive(self.pwm.ticks_per_degree, "pwm.ticks_per_degree")?;
        for n in 0..2 {
            finite(self.pwm.offset_ticks[n], &format!("pwm.offset_ticks[{n}]"))?;
            if self.pwm.min_ticks[n] > self.pwm.max_ticks[n] {
                return Err(format!(
                    "pwm.min_ticks[{n}] must not exceed pwm.max_ticks[{n}], got {} > {}",
                    self.pwm.min_ticks[n], self.pwm.max_ticks[n]
                ));
            }
        }
        let ts = self.control_period();
        steps_per_period(ts, self.plant.physics.dt_s)?;
        if self.duration_s < ts {
            return Err(format!(
                "duration_s must be at least one control period ({ts} s), got {}",
                self.duration_s
            ));
        }
        positive(self.metrics.settling_band_mm, "metrics.settling_band_mm")?;
        positive(self.metrics.stall_min_s, "metrics.stall_min_s")?;
        positive(self.metrics.rest_speed_mm_s, "metrics.rest_speed_mm_s")?;
        for (key, v) in [
            (
                "supervision.level_after_unseen_s",
                self.supervision.level_after_unseen_s,
            ),
            (
                "supervision.dead_axis_after_s",
                self.supervision.dead_axis_after_s,
            ),
        ] {
            if !(v.is_finite() && (0.0..=3600.0).contains(&v)) {
                return Err(format!("{key} must be between 0 (off) and 3600 s, got {v}"));
            }
        }
        self.resolved_faults()?;
        self.validate_controller()
    }

    /// The `[[faults]]` entries, checked, with every parameter resolved.
    pub fn resolved_faults(&self) -> Result<Vec<Fault>, String> {
        self.faults
            .iter()
            .enumerate()
            .map(|(i, f)| f.resolve(&format!("faults[{i}]"), self.duration_s))
            .collect()
    }

    fn validate_controller(&self) -> Result<(), String> {
        let c = &self.controller;
        if c.preset == "open_loop" {
            if c.solver.is_some() {
                return Err("controller.solver does not apply to preset \"open_loop\"".into());
            }
            if c.schedule.is_empty() {
                return Err("controller.schedule must hold at least one step for open_loop".into());
            }
            for (i, s) in c.schedule.iter().enumerate() {
                finite(s.t_s, &format!("controller.schedule[{i}].t_s"))?;
                finite(s.phi_deg, &format!("controller.schedule[{i}].phi_deg"))?;
                finite(s.theta_deg, &format!("controller.schedule[{i}].theta_deg"))?;
            }
        } else if !c.schedule.is_empty() {
            return Err(format!(
                "controller.schedule is only for preset \"open_loop\", not \"{}\"",
                c.preset
            ));
        }
        one_of(c.law.as_deref(), "controller.law", ["reduced", "literal"])?;
        one_of(
            c.derivative.as_deref(),
            "controller.derivative",
            ["estimate", "measurement", "estimate_difference"],
        )?;
        one_of(
            c.integral.as_deref(),
            "controller.integral",
            ["anti_windup", "reset_at_step"],
        )?;
        one_of(c.solver.as_deref(), "controller.solver", ["explicit", "qp"])?;
        if c.policy.is_some() {
            let other = [
                ("preset = \"open_loop\"", c.preset == "open_loop"),
                ("solver", c.solver.is_some()),
                ("lag_s", c.lag_s.is_some()),
                ("prediction", c.prediction.is_some()),
            ];
            if let Some((key, _)) = other.iter().find(|(_, given)| *given) {
                return Err(format!(
                    "controller.policy replaces the preset's law: it does not go with controller.{key}"
                ));
            }
        }
        if let Some(lag) = c.lag_s {
            for (axis, tau) in lag.iter().enumerate() {
                if !(tau.is_finite() && (0.001..=1.0).contains(tau)) {
                    return Err(format!(
                        "controller.lag_s[{axis}] must be between 0.001 and 1 s, got {tau}"
                    ));
                }
            }
            if c.solver.as_deref() == Some("qp") {
                return Err(
                    "controller.lag_s and controller.solver = \"qp\" are two laws: choose one"
                        .into(),
                );
            }
            if c.law.as_deref() == Some("literal") {
                return Err("controller.lag_s designs the reduced law: leave controller.law unset or \"reduced\"".into());
            }
        }
        one_of(
            c.prediction.as_deref(),
            "controller.prediction",
            ["linear", "nonlinear"],
        )?;
        if c.prediction.as_deref() == Some("nonlinear") {
            if c.solver.as_deref() == Some("qp") {
                return Err("controller.prediction = \"nonlinear\" runs the explicit law: it does not go with controller.solver = \"qp\"".into());
            }
            if c.lag_s.is_some() {
                return Err("controller.prediction = \"nonlinear\" and controller.lag_s are two laws: choose one".into());
            }
        }
        if c.solver.as_deref() == Some("qp") && c.law.as_deref() == Some("literal") {
            return Err(
                "controller.solver = \"qp\" solves the reduced law's problem: leave controller.law unset or \"reduced\"".into(),
            );
        }
        one_of(
            c.discretisation.as_deref(),
            "controller.discretisation",
            ["zoh", "euler"],
        )?;
        if let Some(ts) = c.ts_s {
            positive(ts, "controller.ts_s")?;
        }
        // A key the preset's design does not use is refused here, by its scene name (the
        // design's own check names its option, `pid`, not `controller.k`).
        if let Ok(preset) = Preset::from_name(&c.preset) {
            let kind = preset.kind();
            let (mpc, pid) = (kind == ControllerKind::Mpc, kind == ControllerKind::Pid);
            let lqr = matches!(preset, Preset::Lqr2 | Preset::Lqr3);
            let keys = [
                ("n", c.n.is_some(), mpc),
                ("nu", c.nu.is_some(), mpc),
                ("lambda", c.lambda.is_some(), mpc),
                ("psi", c.psi.is_some(), mpc),
                ("solver", c.solver.is_some(), mpc),
                ("lag_s", c.lag_s.is_some(), mpc),
                ("prediction", c.prediction.is_some(), mpc),
                ("q", c.q.is_some(), lqr),
                ("r", c.r.is_some(), lqr),
                ("poles", c.poles.is_some(), preset == Preset::Lqr1),
                ("k", c.k.is_some(), pid),
                ("ti", c.ti.is_some(), pid),
                ("td", c.td.is_some(), pid),
                ("derivative", c.derivative.is_some(), pid),
                ("integral", c.integral.is_some(), pid),
            ];
            if let Some((key, ..)) = keys.iter().find(|(_, given, applies)| *given && !applies) {
                return Err(format!(
                    "controller.{key} does not apply to preset \"{}\"",
                    c.preset
                ));
            }
        }
        if let Some(n) = c.n
            && !(1..=PREDICTION_HORIZON_MAX).contains(&n)
        {
            return Err(format!(
                "controller.n must be in [1, {PREDICTION_HORIZON_MAX}], got {n}"
            ));
        }
        // Every MPC preset predicts over the paper's N unless controller.n says otherwise.
        let n = c.n.unwrap_or(paper::MPC_N);
        if let Some(nu) = c.nu
            && !(1..=n).contains(&nu)
        {
            return Err(format!(
                "controller.nu must be in [1, N = {n}] (controller.n), got {nu}"
            ));
        }
        let arrays: [(&str, Option<&[f64]>); 7] = [
            ("lambda", c.lambda.as_ref().map(|a| &a[..])),
            ("q", c.q.as_ref().map(|a| &a[..])),
            ("r", c.r.as_ref().map(|a| &a[..])),
            ("k", c.k.as_ref().map(|a| &a[..])),
            ("ti", c.ti.as_ref().map(|a| &a[..])),
            ("td", c.td.as_ref().map(|a| &a[..])),
            ("psi", c.psi.as_ref().map(std::slice::from_ref)),
        ];
        for (key, vals) in arrays {
            for (i, v) in vals.unwrap_or(&[]).iter().enumerate() {
                if v.is_nan() || *v < 0.0 {
                    return Err(format!(
                        "controller.{key}[{i}] must be a number ≥ 0, got {v}"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Physics steps in one control period. The panel gives one sample per step, so a period must
/// hold whole steps; the error names the key.
pub fn steps_per_period(ts: f64, dt: f64) -> Result<usize, String> {
    let steps = (ts / dt).round();
    // 1e-6: T_s may have passed through f32 (the control crate's model).
    let most = ballplate_control::filters::SAMPLES_MAX;
    if steps > most as f64 {
        Err(format!(
            "plant.physics.dt_s ({dt} s) gives {steps} panel samples per period T_s (controller.ts_s, {ts} s); the controller averages at most {most}"
        ))
    } else if steps >= 1.0 && (steps * dt - ts).abs() <= 1e-6 * ts {
        Ok(steps as usize)
    } else {
        Err(format!(
            "plant.physics.dt_s ({dt} s) must divide the control period T_s (controller.ts_s, {ts} s) into whole steps"
        ))
    }
}
