//! Rust source of `pub const` tables for the firmware: the whole [`LoopConfig`] of a design
//! as one const expression, every f32 written in its shortest round-trip form.
//!
//! The file holds no inner attributes, so it works both as a module (`mod gains;`) and with
//! `include!`.

use std::fmt::Write;

use ballplate_control::{
    Averaging, Constraints, ControllerGains, DiscreteModel, FilterConfig, KalmanConfig, LoopConfig,
    MpcLaw, PanelCalibration, PwmScaling, Supervision,
};

use crate::presets::Design;
use ballplate_control::controllers::constrained_mpc::MpcQpGains;

const CRATE: &str = "ballplate_control";

/// An f32 literal that parses back to exactly `x` (Rust's `{:?}` is the shortest round-trip
/// representation); non-finite values as the `f32` constants.
pub fn f32_literal(x: f32) -> String {
    if x.is_nan() {
        "f32::NAN".into()
    } else if x == f32::INFINITY {
        "f32::INFINITY".into()
    } else if x == f32::NEG_INFINITY {
        "f32::NEG_INFINITY".into()
    } else {
        format!("{x:?}")
    }
}

fn vec_lit(v: &[f32]) -> String {
    let items: Vec<String> = v.iter().map(|&x| f32_literal(x)).collect();
    format!("[{}]", items.join(", "))
}

fn mat_lit<const C: usize>(m: &[[f32; C]], indent: &str) -> String {
    let mut s = String::from("[\n");
    for row in m {
        let _ = writeln!(s, "{indent}    {},", vec_lit(row));
    }
    let _ = write!(s, "{indent}]");
    s
}

fn u16_pair(v: [u16; 2]) -> String {
    format!("[{}, {}]", v[0], v[1])
}

fn controller_lit(c: &ControllerGains) -> String {
    let i = "        ";
    match c {
        ControllerGains::Pid(p) => {
            let axes: Vec<String> = p
                .axes
                .iter()
                .map(|a| {
                    format!(
                        "{CRATE}::PidAxis {{ k: {}, ti: {}, td: {} }}",
                        f32_literal(a.k),
                        f32_literal(a.ti),
                        f32_literal(a.td)
                    )
                })
                .collect();
            format!(
                "{CRATE}::ControllerGains::Pid({CRATE}::PidGains {{\n{i}axes: [\n{i}    {},\n{i}],\n{i}derivative: {CRATE}::PidDerivative::{:?},\n{i}integral: {CRATE}::PidIntegral::{:?},\n    }})",
                axes.join(&format!(",\n{i}    ")),
                p.derivative,
                p.integral
            )
        }
        ControllerGains::StateFeedback(g) => format!(
            "{CRATE}::ControllerGains::StateFeedback({CRATE}::StateFeedbackGains {{\n{i}k: {},\n    }})",
            mat_lit(&g.k, i)
        ),
        ControllerGains::Mpc(MpcLaw::Reduced(r)) => format!(
            "{CRATE}::ControllerGains::Mpc({CRATE}::MpcLaw::Reduced({CRATE}::MpcReduced {{\n{i}k_sp: {},\n{i}k_x: {},\n{i}k_v: {},\n    }}))",
            mat_lit(&r.k_sp, i),
            mat_lit(&r.k_x, i),
            mat_lit(&r.k_v, i)
        ),
        ControllerGains::Mpc(MpcLaw::Literal(l)) => format!(
            "{CRATE}::ControllerGains::Mpc({CRATE}::MpcLaw::Literal({CRATE}::MpcLiteral {{\n{i}n: {},\n{i}a_tilde: {},\n{i}v: {},\n{i}k_nu: {},\n    }}))",
            l.n,
            mat_lit(&l.a_tilde, i),
            mat_lit(&l.v, i),
            mat_lit(&l.k_nu, i)
        ),
        ControllerGains::OpenLoop => format!("{CRATE}::ControllerGains::OpenLoop"),
    }
}

/// The `LoopConfig` const expression. Every struct is destructured exhaustively, so a field
/// added to the control crate's configuration fails to compile here instead of going missing.
pub fn loop_config_expr(c: &LoopConfig) -> String {
    let i = "        ";
    let LoopConfig {
        model,
        calibration,
        filters,
        kalman,
        controller,
        constraints,
        pwm,
        supervision,
    } = c;
    let DiscreteModel { a, b, c: cm, ts } = model;
    let PanelCalibration {
        count_at_centre,
        metres_per_count,
        full_scale_counts,
    } = calibration;
    let FilterConfig {
        averaging,
        jump_threshold_m,
        reacquire_after,
    } = filters;
    let KalmanConfig { l } = kalman;
    let Constraints {
        u_min,
        u_max,
        du_min,
        du_max,
    } = constraints;
    let PwmScaling {
        ticks_per_degree,
        offset,
        min_ticks,
        max_ticks,
    } = pwm;
    let Supervision {
        level_after_unseen_periods,
        dead_axis_after_periods,
    } = supervision;
    let averaging = match averaging {
        Averaging::Mean => "Mean",
        Averaging::Median => "Median",
    };
    let mut s = String::new();
    let _ = writeln!(s, "{CRATE}::LoopConfig {{");
    let _ = writeln!(
        s,
        "    model: {CRATE}::DiscreteModel {{\n{i}a: {},\n{i}b: {},\n{i}c: {},\n{i}ts: {},\n    }},",
        mat_lit(a, i),
        mat_lit(b, i),
        mat_lit(cm, i),
        f32_literal(*ts)
    );
    let _ = writeln!(
        s,
        "    calibration: {CRATE}::PanelCalibration {{\n{i}count_at_centre: {},\n{i}metres_per_count: {},\n{i}full_scale_counts: {},\n    }},",
        vec_lit(count_at_centre),
        vec_lit(metres_per_count),
        f32_literal(*full_scale_counts)
    );
    let _ = writeln!(
        s,
        "    filters: {CRATE}::FilterConfig {{\n{i}averaging: {CRATE}::Averaging::{averaging},\n{i}jump_threshold_m: {},\n{i}reacquire_after: {reacquire_after},\n    }},",
        f32_literal(*jump_threshold_m)
    );
    let _ = writeln!(
        s,
        "    kalman: {CRATE}::KalmanConfig {{\n{i}l: {},\n    }},",
        mat_lit(l, i)
    );
    let _ = writeln!(s, "    controller: {},", controller_lit(controller));
    let _ = writeln!(
        s,
        "    constraints: {CRATE}::Constraints {{\n{i}u_min: {},\n{i}u_max: {},\n{i}du_min: {},\n{i}du_max: {},\n    }},",
        vec_lit(u_min),
        vec_lit(u_max),
        vec_lit(du_min),
        vec_lit(du_max)
    );
    let _ = writeln!(
        s,
        "    pwm: {CRATE}::PwmScaling {{\n{i}ticks_per_degree: {},\n{i}offset: {},\n{i}min_ticks: {},\n{i}max_ticks: {},\n    }},",
        f32_literal(*ticks_per_degree),
        vec_lit(offset),
        u16_pair(*min_ticks),
        u16_pair(*max_ticks)
    );
    let _ = writeln!(
        s,
        "    supervision: {CRATE}::Supervision {{\n{i}level_after_unseen_periods: {level_after_unseen_periods},\n{i}dead_axis_after_periods: {dead_axis_after_periods},\n    }},"
    );
    s.push('}');
    s
}

/// A Rust source file defining `PRESET`, `TS` and `LOOP_CONFIG` for the design.
pub fn emit_rust(design: &Design) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// Gain tables of preset `{}` (T_s = {} s, {} model), generated by ballplate-design.\n// Do not edit: regenerate with `ballplate design {} --emit-rust FILE`.\n",
        design.name(),
        design.ts,
        design.discretisation.name(),
        design.name()
    );
    let _ = writeln!(s, "/// The preset these tables were designed for.");
    let _ = writeln!(s, "pub const PRESET: &str = {:?};", design.name());
    let _ = writeln!(s, "/// Sampling time T_s, s.");
    let _ = writeln!(s, "pub const TS: f32 = {};", f32_literal(design.ts as f32));
    let _ = writeln!(s, "/// The whole control-loop configuration.");
    let _ = writeln!(s, "#[rustfmt::skip]");
    let _ = writeln!(s, "#[allow(clippy::all)]");
    let _ = writeln!(
        s,
        "pub const LOOP_CONFIG: {CRATE}::LoopConfig = {};",
        loop_config_expr(&design.to_loop_config())
    );
    s
}

/// Rust source of `pub const QP_GAINS`, the constrained MPC's gains (`MpcQpGains`), for an
/// image that flies or measures it beside [`emit_rust`]'s tables.
pub fn emit_qp_gains(g: &MpcQpGains) -> String {
    let i = "        ";
    let moves: Vec<String> = g
        .moves
        .iter()
        .map(|r| {
            format!(
                "{CRATE}::MpcReduced {{\n{i}k_sp: {},\n{i}k_x: {},\n{i}k_v: {},\n    }}",
                mat_lit(&r.k_sp, i),
                mat_lit(&r.k_x, i),
                mat_lit(&r.k_v, i)
            )
        })
        .collect();
    let hessian: Vec<String> = g.hessian.iter().map(|h| mat_lit(h, i)).collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// The constrained MPC's gains (every move's rows of eq. 34, the Hessian per axis)."
    );
    let _ = writeln!(s, "#[rustfmt::skip]");
    let _ = writeln!(s, "#[allow(clippy::all)]");
    let _ = writeln!(
        s,
        "pub const QP_GAINS: {CRATE}::controllers::constrained_mpc::MpcQpGains = {CRATE}::controllers::constrained_mpc::MpcQpGains {{\n    n_u: {},\n    moves: [\n    {},\n    ],\n    hessian: [\n    {},\n    ],\n}};",
        g.n_u,
        moves.join(",\n    "),
        hessian.join(",\n    ")
    );
    s
}
