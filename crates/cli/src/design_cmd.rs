//! `ballplate design <preset|scene.toml> [--solver explicit|qp] [--json] [--emit-rust FILE]`

use crate::Failure;
use crate::output::write_atomically;
use ballplate_control::controllers::constrained_mpc::MpcQpGains;
use ballplate_design::{DesignOptions, Preset, constrained_mpc, design, emit_rust};
use ballplate_lab::Scene;
use ballplate_lab::controller::design_options;
use std::path::Path;

pub fn run(
    target: &str,
    solver: Option<&str>,
    json: bool,
    emit: Option<&Path>,
) -> Result<(), Failure> {
    if let Some(path) = emit {
        crate::output::ready_file(path)?;
    }
    let (preset, options, scene_solver) =
        if target.ends_with(".toml") || Path::new(target).is_file() {
            let scene = Scene::load(Path::new(target)).map_err(|e| Failure::input(e.0))?;
            let preset = Preset::from_name(&scene.controller.preset)
                .map_err(|e| Failure::input(format!("{target}: controller.preset: {e}")))?;
            (
                preset,
                design_options(&scene),
                scene.controller.solver.clone(),
            )
        } else {
            let preset = Preset::from_name(target).map_err(|e| Failure::input(e.to_string()))?;
            (preset, DesignOptions::default(), None)
        };
    let d = design(preset, &options).map_err(|e| Failure::input(format!("{target}: {e}")))?;
    // --solver, else the scene's controller.solver, else the paper's explicit law.
    let qp = match solver.map(str::to_string).or(scene_solver).as_deref() {
        Some("qp") => Some(
            constrained_mpc(&d)
                .map_err(|e| Failure::input(format!("{target} --solver qp: {e}")))?,
        ),
        _ => None,
    };
    let report = d.report();
    if json {
        let mut value = serde_json::to_value(&report)
            .map_err(|e| Failure::other(format!("cannot encode the design as JSON: {e}")))?;
        if let (Some(g), Some(map)) = (&qp, value.as_object_mut()) {
            map.insert("solver".into(), "qp".into());
            map.insert("constrained_mpc".into(), constrained_json(g));
        }
        let text = serde_json::to_string_pretty(&value)
            .map_err(|e| Failure::other(format!("cannot encode the design as JSON: {e}")))?;
        println!("{text}");
    } else {
        print!("{report}");
        if let Some(g) = &qp {
            print!("{}", constrained_text(g));
        }
    }
    if let Some(path) = emit {
        write_atomically(path, emit_rust(&d).as_bytes())?;
        if !json {
            println!("gains written to {}", path.display());
        }
    }
    Ok(())
}

/// Per axis, the first `n` rows and columns of an f32 matrix.
fn square(m: &[[f32; ballplate_control::qp::QP_N_MAX]], n: usize) -> Vec<Vec<f32>> {
    m.iter().take(n).map(|r| r[..n].to_vec()).collect()
}

/// The constrained MPC's gains as `design --json` prints them.
fn constrained_json(g: &MpcQpGains) -> serde_json::Value {
    let moves: Vec<serde_json::Value> = g
        .moves
        .iter()
        .take(g.n_u)
        .map(|m| serde_json::json!({ "k_sp": m.k_sp, "k_x": m.k_x, "k_v": m.k_v }))
        .collect();
    serde_json::json!({
        "n_u": g.n_u,
        "hessian_x": square(&g.hessian[0], g.n_u),
        "hessian_y": square(&g.hessian[1], g.n_u),
        "moves": moves,
        "limit_tolerance_rad": ballplate_control::controllers::constrained_mpc::LIMIT_TOLERANCE_RAD,
        "max_qp_steps": ballplate_control::controllers::constrained_mpc::MAX_QP_STEPS,
    })
}

/// The lines the text report adds for the QP solver.
fn constrained_text(g: &MpcQpGains) -> String {
    let diag = |a: usize| {
        (0..g.n_u)
            .map(|j| format!("{:.4}", g.hessian[a][j][j]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "solver: qp (the limits on all {} moves of the control horizon, a QP per axis each period)\n  \
         Hessian diagonal x [{}]\n  Hessian diagonal y [{}]\n",
        g.n_u,
        diag(0),
        diag(1)
    )
}
