//! The LQI flown: the firmware's `pil_lqi` image under QEMU runs the very `Lqi::tick` the twin
//! runs on the host, with the very f32 gains (sent as their bits), so its run must equal the
//! software-in-the-loop run bit for bit — compare values, filtered positions, estimates and
//! flags at every period, through a lean, a dead panel axis and a controller reset.
//!
//! Needs `qemu-system-arm` and the image (`cd firmware && cargo build --release --bin
//! pil_lqi`), found through `BALLPLATE_PIL_LQI_ELF` or the firmware's own target folder;
//! `.ci/run` provides both and runs these with `--ignored`.

use ballplate_control::Controller;
use ballplate_lab::controller::design_options;
use ballplate_lab::overrides::{self, load_scene};
use ballplate_lab::pil::PilLoop;
use ballplate_lab::{RunResult, Scene, Twin, drive};
use ballplate_lqi::Lqi;
use ballplate_lqi::design::{WEIGHTS, design_lqi};
use std::path::PathBuf;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn elf() -> PathBuf {
    std::env::var_os("BALLPLATE_PIL_LQI_ELF").map_or_else(
        || repo("firmware/target/thumbv7em-none-eabihf/release/pil_lqi"),
        PathBuf::from,
    )
}

fn run_lqi(scene: &Scene, controller: &mut dyn Controller) -> RunResult {
    let mut twin = Twin::new(scene, None).unwrap();
    twin.set_controller_name("lqi");
    drive(&mut twin, controller, None).unwrap()
}

fn same_run(name: &str, set: &[&str], duration_s: f64) {
    let set: Vec<_> = set.iter().map(|s| overrides::parse(s).unwrap()).collect();
    let mut scene = load_scene(&repo(&format!("scenes/{name}.toml")), &set).unwrap();
    scene.duration_s = duration_s;
    let d = design_lqi(&design_options(&scene), &WEIGHTS).unwrap();

    let sil = run_lqi(&scene, &mut Lqi::new(&d.loop_config, d.gains));
    let mut image = PilLoop::start_with(
        &elf(),
        &d.loop_config,
        vec![('G', d.gains.to_words().to_vec())],
    )
    .unwrap();
    let pil = run_lqi(&scene, &mut image);

    assert_eq!(sil.end, pil.end, "{name}");
    assert_eq!(sil.trace.len(), pil.trace.len(), "{name}");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (a, b) in sil.trace.iter().zip(&pil.trace) {
        let t = a.t;
        assert_eq!(a.compare, b.compare, "{name} at t = {t}");
        // Bit-identical, NaN included (no estimate before the first touch).
        assert_eq!(bits(&a.u_cmd), bits(&b.u_cmd), "{name} at t = {t}");
        assert_eq!(
            bits(&a.filtered_pos),
            bits(&b.filtered_pos),
            "{name} at t = {t}"
        );
        assert_eq!(bits(&a.kalman), bits(&b.kalman), "{name} at t = {t}");
        assert_eq!(a.flags, b.flags, "{name} at t = {t}");
    }
    assert_eq!(sil.metrics, pil.metrics, "{name}");
    // The run did something worth comparing: the ball was seen and the servos moved.
    assert!(sil.trace.iter().any(|r| r.kalman[0].is_finite()), "{name}");
    assert!(
        sil.trace.iter().any(|r| r.compare != sil.trace[0].compare),
        "{name}"
    );
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil_lqi image; .ci/run runs it"]
fn pil_equals_sil_for_the_lqi_under_a_lean() {
    same_run(
        "paper/fig11_lqr2",
        &["plant.plate.level_error_rad[1]=0.002"],
        25.0,
    );
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil_lqi image; .ci/run runs it"]
fn pil_equals_sil_for_the_lqi_through_a_dead_axis_and_a_reset() {
    same_run("faults/mpc3_panel_dead_axis", &[], 12.0);
    same_run("faults/mpc3_controller_reset", &[], 10.0);
}
