//! The emitted Rust source: every number round-trips, and checked-in copies compile and equal
//! the design (set BALLPLATE_BLESS=1 to regenerate them after a deliberate change).

use ballplate_control::LoopConfig;
use ballplate_design::{DesignOptions, MpcForm, Preset, design, emit_rust};

#[allow(dead_code)]
mod lqr2 {
    include!("generated/lqr2.rs");
}
mod mpc3 {
    include!("generated/mpc3.rs");
}
#[allow(dead_code)]
mod pid {
    include!("generated/pid.rs");
}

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

fn check_golden(name: &str, preset: Preset, compiled: &LoopConfig) {
    let d = design(preset, &DesignOptions::default()).unwrap();
    let text = emit_rust(&d);
    // The package folder of this run, not the compile-time one: a shared target folder can
    // hold a binary built in another checkout.
    let package = std::env::var("CARGO_MANIFEST_DIR")
        .unwrap_or_else(|_| env!("CARGO_MANIFEST_DIR").to_string());
    let path = format!("{package}/tests/generated/{name}.rs");
    if std::env::var_os("BALLPLATE_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
        return;
    }
    let on_disk = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        on_disk, text,
        "{path} is stale; regenerate with BALLPLATE_BLESS=1"
    );
    // The checked-in file compiled as part of this test and holds exactly the design.
    assert_eq!(compiled, &d.to_loop_config());
}

#[test]
fn emitted_files_compile_and_equal_the_design() {
    check_golden("lqr2", Preset::Lqr2, &lqr2::LOOP_CONFIG);
    check_golden("mpc3", Preset::Mpc3, &mpc3::LOOP_CONFIG);
    check_golden("pid", Preset::Pid, &pid::LOOP_CONFIG);
    assert_eq!(lqr2::PRESET, "lqr2");
    assert_eq!(mpc3::TS, 0.05);
    assert_eq!(mpc3::PRESET, "mpc3");
}
