//! From a scene's `[controller]`, `[filters]`, `[kalman]`, `[constraints]` and `[pwm]` tables
//! to the `ballplate-control` loop configuration, through the offline design. The design
//! model is the scene's `[model]` (the paper's nominal one by default), not its plant: as in
//! the lab, gains designed once run on whatever rig is built (`crate::design_model`).

use crate::backend::Backend;
use crate::pil::{PilLoop, lag_elf, nonlinear_elf, policy_elf, qp_elf};
use crate::policy_file::{PolicyFile, load_policy};
use crate::scene::{OpenLoopStep, Scene};
use ballplate_control::controllers::constrained_mpc::{ConstrainedMpc, MpcQpGains};
use ballplate_control::controllers::lag_aware_mpc::{LagAwareMpc, LagAwareMpcGains};
use ballplate_control::controllers::nonlinear_mpc::NonlinearMpc;
use ballplate_control::controllers::policy::{POLICY_WORDS_MAX, PolicyLaw};
use ballplate_control::{
    Averaging, Constraints, ControlLoop, Controller, ControllerGains, FilterConfig, LoopConfig,
    LoopSettings, PidDerivative, PidIntegral, PwmScaling, TickOutput,
};
use ballplate_design::{
    DesignError, DesignOptions, Discretisation, KalmanNoise, MpcForm, Overrides, PidAxisSettings,
    Preset, constrained_mpc, design, lag_aware_mpc, supervision_for,
};

/// What the runner needs to close the loop.
#[derive(Clone, Debug)]
pub struct ScenePlan {
    /// The preset's loop, its gains designed on the scene's `[model]`.
    pub loop_config: LoopConfig,
    /// The open-loop input schedule, for an open-loop controller.
    pub open_loop: Option<OpenLoopSchedule>,
    /// The controller's name, as runs report it (`mpc3_qp` for MPC3 with `solver = "qp"`).
    pub controller_name: String,
    /// The constrained MPC's gains, when the scene asks for the QP solver
    /// (`controller.solver = "qp"`): the loop then runs [`ConstrainedMpc`], not the preset.
    pub qp_gains: Option<MpcQpGains>,
    /// The lag-aware MPC's gains, when the scene gives the lag its model includes
    /// (`controller.lag_s`): the loop then runs [`LagAwareMpc`], not the preset.
    pub lag_gains: Option<LagAwareMpcGains>,
    /// The scene asks for the nonlinear MPC (`controller.prediction = "nonlinear"`): the loop
    /// then runs [`NonlinearMpc`] on the preset's gains, not the preset.
    pub nonlinear: bool,
    /// The learned policy, when the scene names one (`controller.policy`): the loop then runs
    /// [`PolicyLaw`], not the preset.
    pub policy: Option<PolicyFile>,
}

/// Servo-arm angles of an open-loop experiment, held from each step's time on.
#[derive(Clone, Debug)]
pub struct OpenLoopSchedule(pub Vec<OpenLoopStep>);

impl OpenLoopSchedule {
    /// [ϕ, θ] in rad at time `t` (level before the first step).
    pub fn at(&self, t: f64) -> [f32; 2] {
        self.0
            .iter()
            .rev()
            .find(|s| s.t_s <= t)
            .map_or([0.0; 2], |s| {
                [
                    s.phi_deg.to_radians() as f32,
                    s.theta_deg.to_radians() as f32,
                ]
            })
    }
}

/// The design options a scene asks for.
pub fn design_options(scene: &Scene) -> DesignOptions {
    let c = &scene.controller;
    let defaults = DesignOptions::default();
    let mut kalman = KalmanNoise::DEFAULT;
    if let Some(s) = scene.kalman.sigma_accel {
        kalman.sigma_a = s;
    }
    if let Some(s) = scene.kalman.sigma_position_mm {
        kalman.sigma_y = s * 1e-3;
    }
    let pid = match (c.k, c.ti, c.td) {
        (None, None, None) => None,
        _ => Some(pid_overrides(scene)),
    };
    let u_max = scene.constraints.u_max_deg.to_radians() as f32;
    let du_max = scene
        .constraints
        .du_max_deg
        .map_or(f32::INFINITY, |d| d.to_radians() as f32);
    DesignOptions {
        geometry: scene.model.geometry(),
        discretisation: match c.discretisation.as_deref() {
            Some("euler") => Discretisation::Euler,
            _ => Discretisation::Zoh,
        },
        ts: c.ts_s.unwrap_or(defaults.ts),
        kalman,
        mpc_form: match c.law.as_deref() {
            Some("literal") => MpcForm::Literal,
            _ => MpcForm::Reduced,
        },
        overrides: Overrides {
            n: c.n,
            nu: c.nu,
            lambda: c.lambda,
            psi: c.psi.map(|p| [p, p]),
            q: c.q,
            r: c.r,
            poles: c.poles.map(|[x, y]| [x, [x[0], -x[1]], y, [y[0], -y[1]]]),
            pid,
        },
        calibration: None,
        filters: Some(FilterConfig {
            averaging: if scene.filters.averaging == "median" {
                Averaging::Median
            } else {
                Averaging::Mean
            },
            jump_threshold_m: (scene.filters.jump_threshold_mm * 1e-3) as f32,
            reacquire_after: scene.filters.reacquire_after,
        }),
        constraints: Some(Constraints {
            u_min: [-u_max; 2],
            u_max: [u_max; 2],
            du_min: [-du_max; 2],
            du_max: [du_max; 2],
        }),
        pwm: Some(PwmScaling {
            ticks_per_degree: scene.pwm.ticks_per_degree as f32,
            offset: scene.pwm.offset_ticks.map(|o| o as f32),
            min_ticks: scene.pwm.min_ticks,
            max_ticks: scene.pwm.max_ticks,
        }),
        supervision: Some(supervision_for(
            c.ts_s.unwrap_or(defaults.ts),
            scene.supervision.level_after_unseen_s,
            scene.supervision.dead_axis_after_s,
        )),
    }
}

/// PID overrides on top of the preset's own settings.
fn pid_overrides(scene: &Scene) -> [PidAxisSettings; 2] {
    let c = &scene.controller;
    let base =
        Preset::from_name(&c.preset)
            .ok()
            .and_then(|p| design(p, &DesignOptions::default()).ok())
            .and_then(|d| match d.gains {
                ControllerGains::Pid(g) => Some(g.axes.map(|a| {
                    PidAxisSettings::new(f64::from(a.k), f64::from(a.ti), f64::from(a.td))
                })),
                _ => None,
            })
            .unwrap_or([PidAxisSettings::new(0.0, f64::INFINITY, 0.0); 2]);
    std::array::from_fn(|n| PidAxisSettings {
        k: c.k.map_or(base[n].k, |v| v[n]),
        ti: c.ti.map_or(
            base[n].ti,
            |v| if v[n] == 0.0 { f64::INFINITY } else { v[n] },
        ),
        td: c.td.map_or(base[n].td, |v| v[n]),
    })
}

/// Designs the scene's controller. Errors name the scene key.
pub fn plan(scene: &Scene) -> Result<ScenePlan, String> {
    let open_loop = scene.controller.preset == "open_loop";
    // An open-loop run still filters and estimates (for recording); LQR2's design supplies
    // the model and Kalman gain.
    let preset_name = if open_loop {
        "lqr2"
    } else {
        scene.controller.preset.as_str()
    };
    let preset = Preset::from_name(preset_name).map_err(|e| format!("controller.preset: {e}"))?;
    let mut options = design_options(scene);
    if open_loop {
        options.overrides = Overrides::default();
    }
    let d = design(preset, &options).map_err(|e| match e {
        DesignError::NoKalmanGain { .. } => {
            format!("kalman.sigma_accel, kalman.sigma_position_mm: {e}")
        }
        // The weights that make the Hessian invertible are scene keys.
        DesignError::SingularHessian { .. } => {
            format!("controller.lambda, controller.psi: {e}")
        }
        // The input gain B grows with arm/rod (eq. 9-14): an arm of almost no length leaves the
        // plate all but uncontrollable, and so can the poles asked for.
        DesignError::Placement { .. } => {
            format!("model.arm_m, model.rod_x_m, model.rod_y_m, controller.poles: {e}")
        }
        _ => format!("controller: {e}"),
    })?;
    let mut loop_config = d.to_loop_config();
    if open_loop {
        loop_config.controller = ControllerGains::OpenLoop;
    }
    if let ControllerGains::Pid(g) = &mut loop_config.controller {
        match scene.controller.derivative.as_deref() {
            Some("measurement") => g.derivative = PidDerivative::Measurement,
            Some("estimate_difference") => g.derivative = PidDerivative::EstimateDifference,
            _ => {}
        }
        if scene.controller.integral.as_deref() == Some("reset_at_step") {
            g.integral = PidIntegral::ResetAtStep;
        }
    }
    let qp = scene.controller.solver.as_deref() == Some("qp");
    let qp_gains = if qp {
        Some(constrained_mpc(&d).map_err(|e| format!("controller.solver: {e}"))?)
    } else {
        None
    };
    let lag_gains = match scene.controller.lag_s {
        Some(lag) => Some(lag_aware_mpc(&d, lag).map_err(|e| format!("controller.lag_s: {e}"))?),
        None => None,
    };
    let policy = match &scene.controller.policy {
        Some(path) => Some(
            load_policy(std::path::Path::new(path))
                .map_err(|e| format!("controller.policy: {e}"))?,
        ),
        None => None,
    };
    let nonlinear = scene.controller.prediction.as_deref() == Some("nonlinear");
    let suffix = if qp {
        "_qp"
    } else if lag_gains.is_some() {
        "_lag"
    } else if nonlinear {
        "_nl"
    } else {
        ""
    };
    let controller_name = match &scene.controller.policy {
        Some(path) => format!(
            "policy_{}",
            std::path::Path::new(path)
                .file_stem()
                .map_or_else(|| "file".into(), |s| s.to_string_lossy())
        ),
        None => format!("{}{suffix}", scene.controller.preset),
    };
    Ok(ScenePlan {
        loop_config,
        open_loop: open_loop.then(|| OpenLoopSchedule(scene.controller.schedule.clone())),
        controller_name,
        qp_gains,
        lag_gains,
        nonlinear,
        policy,
    })
}

/// The paper's loop around a law of one's own on `scene`: the filters, Kalman gain, limits,
/// PWM scaling and supervision rules its preset runs with, designed for the scene's model —
/// what [`ballplate_control::ControlLoop::with_law`] takes. Errors name the scene key.
pub fn loop_settings(scene: &Scene) -> Result<LoopSettings, String> {
    Ok(plan(scene)?.loop_config.settings())
}

/// A scene's preset controller — the firmware's `ControlLoop` with the scene's design — on the
/// host or in the emulated MCU, behind the one [`Controller`] interface. An open-loop scene
/// sets the loop's servo-arm angles from its schedule before every tick.
pub struct PresetController {
    backend: PresetBackend,
    open_loop: Option<OpenLoopSchedule>,
    ts: f64,
    /// Ticks so far: the open-loop schedule follows the run's time through restarts.
    k: usize,
}

enum PresetBackend {
    Sil(Box<ControlLoop>),
    /// The constrained MPC (`controller.solver = "qp"`), on the host.
    SilQp(Box<ControlLoop<ConstrainedMpc>>),
    /// The lag-aware MPC (`controller.lag_s`), on the host.
    SilLag(Box<ControlLoop<LagAwareMpc>>),
    /// The nonlinear MPC (`controller.prediction = "nonlinear"`), on the host.
    SilNonlinear(Box<ControlLoop<NonlinearMpc>>),
    /// A learned policy (`controller.policy`), on the host.
    SilPolicy(Box<ControlLoop<PolicyLaw>>),
    Pil(Box<PilLoop>),
}

impl PresetController {
    /// Designs the scene's controller and starts it on `backend`.
    pub fn start(scene: &Scene, backend: &Backend) -> Result<PresetController, String> {
        let plan = plan(scene)?;
        let config = plan.loop_config;
        if let Some(policy) = plan.policy {
            let backend = match backend {
                Backend::Sil => PresetBackend::SilPolicy(Box::new(ControlLoop::with_law(
                    config.settings(),
                    PolicyLaw::new(*policy.net),
                ))),
                // The image builds the network from its `G` message: the very weights read
                // here, as their bits.
                Backend::Pil { elf } => {
                    let mut words = vec![0u32; POLICY_WORDS_MAX];
                    let n = policy
                        .net
                        .to_words(&mut words)
                        .ok_or("controller.policy: the network does not fit the PIL link")?;
                    words.truncate(n);
                    PresetBackend::Pil(Box::new(PilLoop::start_with(
                        &policy_elf(elf),
                        &config,
                        vec![('G', words)],
                    )?))
                }
            };
            return Ok(PresetController {
                backend,
                open_loop: None,
                ts: f64::from(config.model.ts),
                k: 0,
            });
        }
        if plan.nonlinear {
            let ControllerGains::Mpc(law) = config.controller else {
                return Err("controller.prediction = \"nonlinear\" is for the MPC presets".into());
            };
            let backend = match backend {
                Backend::Sil => PresetBackend::SilNonlinear(Box::new(ControlLoop::with_law(
                    config.settings(),
                    NonlinearMpc::new(law, config.model, config.kalman),
                ))),
                // The image builds it from the configuration: the preset's law, the design
                // model and the Kalman gain, as here.
                Backend::Pil { elf } => {
                    PresetBackend::Pil(Box::new(PilLoop::start(&nonlinear_elf(elf), &config)?))
                }
            };
            return Ok(PresetController {
                backend,
                open_loop: None,
                ts: f64::from(config.model.ts),
                k: 0,
            });
        }
        Ok(PresetController {
            backend: match (backend, plan.qp_gains, plan.lag_gains) {
                (Backend::Sil, None, None) => {
                    PresetBackend::Sil(Box::new(ControlLoop::new(config)))
                }
                (Backend::Sil, Some(g), _) => PresetBackend::SilQp(Box::new(
                    ControlLoop::with_law(config.settings(), ConstrainedMpc::new(g)),
                )),
                (Backend::Sil, None, Some(g)) => PresetBackend::SilLag(Box::new(
                    ControlLoop::with_law(config.settings(), LagAwareMpc::new(g)),
                )),
                // The constrained MPC flies in its own image, its gains sent after the loop's.
                (Backend::Pil { elf }, Some(g), _) => PresetBackend::Pil(Box::new(
                    PilLoop::start_with(&qp_elf(elf), &config, vec![('G', g.to_words().to_vec())])?,
                )),
                // So does the lag-aware MPC, its augmented models and gains sent as their bits.
                (Backend::Pil { elf }, None, Some(g)) => {
                    PresetBackend::Pil(Box::new(PilLoop::start_with(
                        &lag_elf(elf),
                        &config,
                        vec![('G', g.to_words().to_vec())],
                    )?))
                }
                (Backend::Pil { elf }, None, None) => {
                    PresetBackend::Pil(Box::new(PilLoop::start(elf, &config)?))
                }
            },
            open_loop: plan.open_loop,
            ts: f64::from(config.model.ts),
            k: 0,
        })
    }
}

impl Controller for PresetController {
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        let manual = self
            .open_loop
            .as_ref()
            .map(|s| s.at(self.k as f64 * self.ts));
        self.k += 1;
        match &mut self.backend {
            PresetBackend::Sil(c) => {
                if let Some(u) = manual {
                    c.set_manual_input(u);
                }
                c.tick(raw, setpoint)
            }
            // An MPC: no open-loop schedule.
            PresetBackend::SilQp(c) => c.tick(raw, setpoint),
            PresetBackend::SilLag(c) => c.tick(raw, setpoint),
            PresetBackend::SilNonlinear(c) => c.tick(raw, setpoint),
            PresetBackend::SilPolicy(c) => c.tick(raw, setpoint),
            PresetBackend::Pil(p) => {
                if let Some(u) = manual {
                    p.set_manual_input(u);
                }
                Controller::tick(p.as_mut(), raw, setpoint)
            }
        }
    }

    fn reset(&mut self) {
        match &mut self.backend {
            PresetBackend::Sil(c) => Controller::reset(c.as_mut()),
            PresetBackend::SilQp(c) => Controller::reset(c.as_mut()),
            PresetBackend::SilLag(c) => Controller::reset(c.as_mut()),
            PresetBackend::SilNonlinear(c) => Controller::reset(c.as_mut()),
            PresetBackend::SilPolicy(c) => Controller::reset(c.as_mut()),
            PresetBackend::Pil(p) => p.reset(),
        }
    }

    fn failure(&self) -> Option<&str> {
        match &self.backend {
            PresetBackend::Sil(_)
            | PresetBackend::SilQp(_)
            | PresetBackend::SilLag(_)
            | PresetBackend::SilNonlinear(_)
            | PresetBackend::SilPolicy(_) => None,
            PresetBackend::Pil(p) => p.failure(),
        }
    }
}
