//! Processor in the loop: the firmware's `pil` image under QEMU runs the very tick the twin
//! runs on the host, so a PIL run must equal the SIL run bit for bit — the same compare values,
//! filtered positions and estimates at every period, for every controller family.
//!
//! Needs `qemu-system-arm` and the image (`cd firmware && cargo build --release --bin pil`,
//! found through `BALLPLATE_PIL_ELF` or the firmware's own target folder); `.ci/run` provides
//! both and runs these with `--ignored`.

use ballplate_lab::{Backend, Scene, run, run_on};
use std::path::{Path, PathBuf};

fn elf() -> PathBuf {
    let p = ballplate_lab::pil::default_elf();
    if p.is_absolute() {
        p
    } else {
        ballplate_tests::repo_path("").join(p)
    }
}

fn scene(name: &str, duration_s: f64) -> Scene {
    let path = ballplate_tests::repo_path(&format!("scenes/{name}.toml"));
    let mut s = Scene::load(&path).unwrap();
    s.duration_s = duration_s;
    s
}

fn same_run(name: &str, duration_s: f64) {
    same_run_of(&scene(name, duration_s), name);
}

/// Asserts that scene `s` runs in its image as on the host, bit for bit.
fn same_run_of(s: &Scene, name: &str) {
    let sil = run(s, None).unwrap();
    let pil = run_on(s, None, Backend::Pil { elf: &elf() }).unwrap();
    assert_eq!(sil.end, pil.end, "{name}");
    assert_eq!(sil.trace.len(), pil.trace.len(), "{name}");
    for (a, b) in sil.trace.iter().zip(&pil.trace) {
        assert_eq!(a.compare, b.compare, "{name} at t = {}", a.t);
        // Bit-identical, NaN included (no estimate before the first touch).
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.u_cmd), bits(&b.u_cmd), "{name} at t = {}", a.t);
        assert_eq!(
            bits(&a.filtered_pos),
            bits(&b.filtered_pos),
            "{name} at t = {}",
            a.t
        );
        assert_eq!(bits(&a.kalman), bits(&b.kalman), "{name} at t = {}", a.t);
        assert_eq!(a.flags, b.flags, "{name} at t = {}", a.t);
    }
    assert_eq!(sil.metrics, pil.metrics, "{name}");
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil image; .ci/run runs it"]
fn pil_equals_sil_for_mpc_reduced_and_literal() {
    same_run("paper/fig05_mpc3", 20.0);
    same_run("studies/mpc3_literal", 20.0);
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil image; .ci/run runs it"]
fn pil_equals_sil_for_pid_lqr_median_and_open_loop() {
    same_run("paper/fig09_pid", 20.0);
    same_run("paper/fig11_lqr2", 20.0);
    same_run("studies/mpc3_median", 20.0);
    same_run("studies/open_loop_step", 5.0);
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil image; .ci/run runs it"]
fn pil_equals_sil_through_faults_flags_and_a_reset() {
    // The supervision rules run in the image too (dead axis, lost ball), and a controller
    // reset starts the image again mid-run, as a watchdog would the board.
    same_run("faults/mpc3_panel_dead_axis", 12.0);
    same_run("faults/pid_ball_lift", 11.0);
    same_run("faults/mpc3_controller_reset", 10.0);
}

#[test]
fn a_missing_image_is_a_clear_error() {
    let s = scene("paper/fig05_mpc3", 1.0);
    let e = run_on(
        &s,
        None,
        Backend::Pil {
            elf: Path::new("/nonexistent/pil"),
        },
    )
    .err()
    .unwrap();
    assert!(
        e.contains("/nonexistent/pil") && e.contains("cargo build"),
        "{e}"
    );
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil_lag and pil_nonlinear images; .ci/run runs it"]
fn pil_equals_sil_for_the_lag_aware_and_the_nonlinear_mpc() {
    // Figure 5's first 20 s on the calibrated rig, a dead panel axis from 8 s to 10 s and a
    // controller reset at 14 s: each law in its own image (`pil_lag`, its gains sent in `G`;
    // `pil_nonlinear`, built by the configuration), beside the presets' image.
    let faults = "[[faults]]\nkind = \"panel_dead_axis\"\nt_s = 8.0\nduration_s = 2.0\naxis = \"y\"\n\
                  [[faults]]\nkind = \"controller_reset\"\nt_s = 14.0\n";
    let text = std::fs::read_to_string(ballplate_tests::repo_path("scenes/paper/fig05_mpc3.toml"))
        .unwrap();
    let dir = ballplate_tests::scratch("ballplate-pil-mpc-variants");
    let path = dir.join("fig05.toml");
    std::fs::write(&path, text + faults).unwrap();
    let mut preset = Scene::load(&path).unwrap();
    preset.duration_s = 20.0;
    let preset = run(&preset, None).unwrap();
    for (set, name) in [
        ("controller.lag_s=[0.036, 0.055]", "mpc3_lag"),
        ("controller.prediction=\"nonlinear\"", "mpc3_nonlinear"),
    ] {
        let o = [ballplate_lab::overrides::parse(set).unwrap()];
        let mut s = ballplate_lab::overrides::load_scene(&path, &o).unwrap();
        s.duration_s = 20.0;
        same_run_of(&s, name);
        // Not the preset flown under another name: the law changes the run.
        let law = run(&s, None).unwrap();
        assert_ne!(law.metrics.ise, preset.metrics.ise, "{name}");
    }
}
