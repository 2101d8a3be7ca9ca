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
    let s = scene(name, duration_s);
    let sil = run(&s, None).unwrap();
    let pil = run_on(&s, None, Backend::Pil { elf: &elf() }).unwrap();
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
