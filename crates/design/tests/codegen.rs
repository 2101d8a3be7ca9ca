//! The emitted Rust source, which the firmware's build script generates and compiles (no copy
//! is committed): every number round-trips, and the expression is the design's `LoopConfig`
//! field for field.

use ballplate_control::LoopConfig;
use ballplate_design::{DesignOptions, MpcForm, Preset, design, emit_rust};

/// Every numeric literal of the emitted text, in order of appearance, as f32.
fn literals(text: &str) -> Vec<f32> {
    let body = text.split_once("LOOP_CONFIG").expect("LOOP_CONFIG").1;
    let mut out = Vec::new();
    for token in body.split(|c: char| !(c.is_ascii_alphanumeric() || "._-:".contains(c))) {
        match token {
            "f32::INFINITY" => out.push(f32::INFINITY),
            "-f32::INFINITY" | "f32::NEG_INFINITY" => out.push(f32::NEG_INFINITY),
            t if t.starts_with(|c: char| c.is_ascii_digit() || c == '-') => {
                out.push(t.parse::<f32>().unwrap_or_else(|_| panic!("literal `{t}`")))
            }
            _ => {}
        }
    }
    out
}

/// The same numbers straight from the config, in the order `emit_rust` writes them.
fn numbers(c: &LoopConfig) -> Vec<f32> {
    use ballplate_control::{ControllerGains, MpcLaw};
    let mut v = Vec::new();
    let m = &c.model;
    m.a.iter().for_each(|r| v.extend(r));
    m.b.iter().for_each(|r| v.extend(r));
    m.c.iter().for_each(|r| v.extend(r));
    v.push(m.ts);
    v.extend(c.calibration.count_at_centre);
    v.extend(c.calibration.metres_per_count);
    v.push(c.calibration.full_scale_counts);
    v.push(c.filters.jump_threshold_m);
    v.push(c.filters.reacquire_after as f32);
    c.kalman.l.iter().for_each(|r| v.extend(r));
    match &c.controller {
        ControllerGains::Pid(p) => p.axes.iter().for_each(|a| v.extend([a.k, a.ti, a.td])),
        ControllerGains::StateFeedback(g) => g.k.iter().for_each(|r| v.extend(r)),
        ControllerGains::Mpc(MpcLaw::Reduced(r)) => {
            r.k_sp.iter().for_each(|x| v.extend(x));
            r.k_x.iter().for_each(|x| v.extend(x));
            r.k_v.iter().for_each(|x| v.extend(x));
        }
        ControllerGains::Mpc(MpcLaw::Literal(l)) => {
            v.push(l.n as f32);
            l.a_tilde.iter().for_each(|x| v.extend(x));
            l.v.iter().for_each(|x| v.extend(x));
            l.k_nu.iter().for_each(|x| v.extend(x));
        }
        ControllerGains::OpenLoop => {}
    }
    let k = &c.constraints;
    for a in [k.u_min, k.u_max, k.du_min, k.du_max] {
        v.extend(a);
    }
    v.push(c.pwm.ticks_per_degree);
    v.extend(c.pwm.offset);
    v.extend(c.pwm.min_ticks.map(f32::from));
    v.extend(c.pwm.max_ticks.map(f32::from));
    v.push(f32::from(c.supervision.level_after_unseen_periods));
    v.push(f32::from(c.supervision.dead_axis_after_periods));
    v
}

#[test]
fn every_emitted_number_round_trips() {
    for form in [MpcForm::Reduced, MpcForm::Literal] {
        let opts = DesignOptions {
            mpc_form: form,
            ..DesignOptions::default()
        };
        for p in Preset::ALL {
            let d = design(p, &opts).unwrap();
            let text = emit_rust(&d);
            let parsed = literals(&text);
            let expect = numbers(&d.to_loop_config());
            assert_eq!(parsed.len(), expect.len(), "{p} ({form:?})");
            for (i, (a, b)) in parsed.iter().zip(&expect).enumerate() {
                // Bit-exact: the shortest round-trip representation is lossless.
                assert_eq!(a.to_bits(), b.to_bits(), "{p} number {i}: {a} vs {b}");
            }
        }
    }
}

/// The `LOOP_CONFIG` expression with paths, whitespace and trailing commas removed and the
/// float constants spelled as `Debug` spells them.
fn normalised_expression(text: &str) -> String {
    let expr = text
        .split_once("LOOP_CONFIG: ballplate_control::LoopConfig = ")
        .expect("LOOP_CONFIG")
        .1;
    let expr = expr.trim_end().strip_suffix(';').expect("closing ;");
    let mut e = expr.replace("ballplate_control::", "");
    for (from, to) in [
        ("ControllerGains::", ""),
        ("MpcLaw::", ""),
        ("Averaging::", ""),
        ("PidDerivative::", ""),
        ("PidIntegral::", ""),
        ("f32::NEG_INFINITY", "-inf"),
        ("f32::INFINITY", "inf"),
        ("f32::NAN", "NaN"),
    ] {
        e = e.replace(from, to);
    }
    e.retain(|c| !c.is_whitespace());
    e.replace(",]", "]").replace(",}", "}").replace(",)", ")")
}

#[test]
fn the_emitted_expression_is_the_designs_config_field_for_field() {
    // Debug prints every field by name, in order, with floats in their shortest round-trip
    // form: equal text means the compiled constant equals the design (names, nesting, order
    // and values), for every preset and both MPC forms.
    for form in [MpcForm::Reduced, MpcForm::Literal] {
        let opts = DesignOptions {
            mpc_form: form,
            ..DesignOptions::default()
        };
        for p in Preset::ALL {
            let d = design(p, &opts).unwrap();
            let text = emit_rust(&d);
            let mut debug = format!("{:?}", d.to_loop_config());
            debug.retain(|c| !c.is_whitespace());
            assert_eq!(normalised_expression(&text), debug, "{p} ({form:?})");
            assert!(text.contains(&format!("pub const PRESET: &str = \"{}\";", d.name())));
        }
    }
}
