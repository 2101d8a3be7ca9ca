//! `ballplate rig-log`: the PIL image sends the rig's telemetry frames on its emulated USART1,
//! rig-log decodes them, and the result is the SIL run's CSV in every column a rig measures.
//!
//! The PIL test needs `qemu-system-arm` and the firmware's `pil` image (`BALLPLATE_PIL_ELF`);
//! `.ci/run` provides both and runs it with `--ignored`.

mod common;

use common::{assert_bad_input, ballplate, repo, scratch};
use std::process::Command;

const SCENE: &str = "scenes/paper/fig05_mpc3.toml";

/// The columns a rig measures, which rig-log fills (the others stay empty).
const RIG_COLUMNS: [&str; 18] = [
    "t_s",
    "x_sp_mm",
    "y_sp_mm",
    "x_filtered_mm",
    "y_filtered_mm",
    "x_kalman_mm",
    "vx_kalman_mm_s",
    "y_kalman_mm",
    "vy_kalman_mm_s",
    "u1_cmd_deg",
    "u2_cmd_deg",
    "compare_x_ticks",
    "compare_y_ticks",
    "dropouts",
    "ball_lost",
    "dead_axis_x",
    "dead_axis_y",
    "rejected",
];

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil image; .ci/run runs it"]
fn pil_telemetry_through_rig_log_equals_the_sil_csv() {
    let dir = scratch("rig-log-pil");
    let telemetry = dir.join("telemetry.bin");
    let pil_csv = dir.join("pil.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_ballplate"))
        .args(["run", SCENE, "--pil", "--csv"])
        .arg(&pil_csv)
        .env("BALLPLATE_PIL_TELEMETRY", &telemetry)
        .current_dir(repo())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let rig_csv = dir.join("rig.csv");
    let (t, r) = (telemetry.to_str().unwrap(), rig_csv.to_str().unwrap());
    let out = ballplate(&["rig-log", t, "--csv", r]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains(" 0 corrupt frames"), "{report}");

    let sil_csv = dir.join("sil.csv");
    let out = ballplate(&["run", SCENE, "--csv", sil_csv.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let rig = std::fs::read_to_string(&rig_csv).unwrap();
    let sil = std::fs::read_to_string(&sil_csv).unwrap();
    let (mut rig_lines, mut sil_lines) = (rig.lines(), sil.lines());
    let header = rig_lines.next().unwrap();
    assert_eq!(Some(header), sil_lines.next());
    let names: Vec<&str> = header.split(',').collect();
    let mut rows = 0;
    for (a, b) in rig_lines.zip(sil_lines) {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        for (i, name) in names.iter().enumerate() {
            if RIG_COLUMNS.contains(name) {
                // The same text: the same f32 values, widened and printed alike.
                assert_eq!(a[i], b[i], "{name} in row {}", rows + 1);
            } else {
                assert_eq!(a[i], "", "{name} in row {} is not a rig's", rows + 1);
            }
        }
        rows += 1;
    }
    // All 60 s of the scene, and the SIL run has no more.
    assert_eq!(rows, 1200);
    assert_eq!(sil.lines().count(), rows + 1);

    // calibrate's [[trajectory]] reads it as a recording.
    let rec = ballplate_calibrate::trajectory::read_csv(&rig_csv).unwrap();
    assert_eq!(rec.t.len(), rows);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_or_foreign_source_is_one_line_naming_it() {
    let dir = scratch("rig-log-bad");
    let csv = dir.join("out.csv");
    let out = ballplate(&[
        "rig-log",
        "no/such/capture.bin",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_bad_input(&out, &["no/such/capture.bin"]);
    // Bytes of something else (this test's own source): no frame decodes.
    let foreign = "crates/cli/tests/rig_log.rs";
    let out = ballplate(&["rig-log", foreign, "--csv", csv.to_str().unwrap()]);
    assert_bad_input(&out, &[foreign, "no telemetry frame"]);
    assert!(!csv.exists(), "a CSV was written from no records");
    let _ = std::fs::remove_dir_all(&dir);
}
