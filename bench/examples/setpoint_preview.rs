//! The MPC's set-point over the horizon, an inferred part: eq. 34's y_sp(k) is a vector of N
//! set-points "updated online" (§3.3), which the presets hold at today's value; the firmware's
//! TIM4 steps a schedule it knows, so it could have filled in the schedule's future instead.
//! Runs an MPC figure scene both ways, on a plant, and prints the metrics the ledger judges.
//!
//! ```sh
//! cargo run --release -p ballplate-bench --example setpoint_preview -- \
//!     scenes/paper/fig05_mpc3.toml [--plant FILE] [--set KEY=VALUE]... [SEEDS]
//! ```
//!
//! With the future filled in, eq. 34 is the reduced law plus
//! Σ_p K_nu[:, p] (y_sp(k+p) − y_sp(k)) over the horizon's blocks p = 1..N.

use ballplate_control::{Action, ControlLoop, Controller, ControllerGains, LoopConfig, TickOutput};
use ballplate_design::{ControllerDesign, Preset, design};
use ballplate_lab::controller::{design_options, plan};
use ballplate_lab::overrides::{load_plant_file, load_scene};
use ballplate_lab::{Scene, Twin, drive};
use std::path::Path;

struct Preview {
    inner: ControlLoop,
    config: LoopConfig,
    /// K_nu (eq. 35), 2 × 2N.
    k_nu: Vec<[f64; 2]>,
    scene: Scene,
    ts: f64,
    k: usize,
    on: bool,
}

impl Controller for Preview {
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        let t = self.k as f64 * self.ts;
        self.k += 1;
        let mut extra = [0.0f64; 2];
        if self.on {
            let n = self.k_nu.len() / 2;
            for p in 0..n {
                let r = self.scene.setpoints.at(t + (p + 1) as f64 * self.ts);
                for j in 0..2 {
                    let e = r[j] - f64::from(setpoint[j]);
                    extra[0] += self.k_nu[2 * p + j][0] * e;
                    extra[1] += self.k_nu[2 * p + j][1] * e;
                }
            }
        }
        self.inner.tick_with(raw, setpoint, |law, inputs| {
            use ballplate_control::ControlLaw;
            match law.control(inputs) {
                Some(Action::Move(du)) => Some(Action::Move([
                    du[0] + extra[0] as f32,
                    du[1] + extra[1] as f32,
                ])),
                a => a,
            }
        })
    }
    fn reset(&mut self) {
        // A watchdog reset (a fault scene): the loop starts again with its configuration.
        self.inner = ControlLoop::new(self.config);
    }
}

fn main() -> std::process::ExitCode {
    match probe() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("setpoint_preview: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn probe() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(scene_arg) = args.first() else {
        return Err(
            "usage: setpoint_preview SCENE [--plant FILE] [--set KEY=VALUE]... [SEEDS]".into(),
        );
    };
    let mut sets = Vec::new();
    let mut seeds = 4u64;
    let mut rest = args[1..].iter();
    while let Some(a) = rest.next() {
        match a.as_str() {
            "--plant" => {
                let f = rest.next().ok_or("--plant needs a file")?;
                sets.extend(load_plant_file(Path::new(f)).map_err(|e| e.0)?);
            }
            "--set" => {
                let kv = rest.next().ok_or("--set needs KEY=VALUE")?;
                sets.push(ballplate_lab::overrides::parse(kv).map_err(|e| format!("--set {e}"))?);
            }
            n => {
                seeds = n
                    .parse()
                    .map_err(|_| format!("SEEDS must be a count of seeds, got {n:?}"))?;
            }
        }
    }
    let scene = load_scene(Path::new(scene_arg), &sets).map_err(|e| e.0)?;
    let preset = Preset::from_name(&scene.controller.preset)
        .map_err(|e| format!("{scene_arg}: controller.preset: {e}"))?;
    let d = design(preset, &design_options(&scene)).map_err(|e| format!("{scene_arg}: {e}"))?;
    let ControllerDesign::Mpc { k_nu, .. } = &d.controller else {
        return Err(format!(
            "{scene_arg}: controller.preset must be an MPC (mpc1, mpc2, mpc3)"
        ));
    };
    let k_nu: Vec<[f64; 2]> = (0..k_nu.ncols())
        .map(|c| [k_nu[(0, c)], k_nu[(1, c)]])
        .collect();
    let config = plan(&scene)?.loop_config;
    if !matches!(config.controller, ControllerGains::Mpc(_)) {
        return Err(format!(
            "{scene_arg}: the scene runs no explicit MPC (a solver or policy key?)"
        ));
    }
    println!(
        "| set-point | seed | ISE x / y | overshoot % x / y | settling avg s x / y | RMS Δu ° | settled RMS Δu ° x / y |"
    );
    println!("|---|---|---|---|---|---|---|");
    for on in [false, true] {
        for seed in 0..seeds {
            let mut c = Preview {
                inner: ControlLoop::new(config),
                config,
                k_nu: k_nu.clone(),
                scene: scene.clone(),
                ts: f64::from(config.model.ts),
                k: 0,
                on,
            };
            let mut twin = Twin::new(&scene, Some(seed))?;
            let r = drive(&mut twin, &mut c, None)?;
            let m = &r.metrics;
            let s = |v: Option<ballplate_lab::metrics::Settling>| {
                v.map_or("–".into(), |s| format!("{:.2}", s.avg))
            };
            let o = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2}"));
            println!(
                "| {} | {seed} | {:.0} / {:.0} | {:.1} / {:.1} | {} / {} | {:.2} / {:.2} | {} / {} |",
                if on { "preview" } else { "held" },
                m.ise.x,
                m.ise.y,
                m.overshoot_pct.x,
                m.overshoot_pct.y,
                s(m.settling_s.x),
                s(m.settling_s.y),
                m.rms_du_deg.x,
                m.rms_du_deg.y,
                o(m.settled_rms_du_deg.x),
                o(m.settled_rms_du_deg.y),
            );
        }
    }
    Ok(())
}
