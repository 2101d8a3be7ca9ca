//! `ballplate faults`: one table row per fault scene, its recordings with `--out`, and bad
//! input refused with one line.

mod common;

use common::{assert_bad_input, ballplate, repo, scratch};

#[test]
fn the_table_has_a_row_per_scene_and_out_keeps_each_run() {
    let dir = scratch("faults-table");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    for name in ["mpc3_panel_dead_axis", "pid_ball_push"] {
        std::fs::copy(
            repo().join(format!("scenes/faults/{name}.toml")),
            scenes.join(format!("{name}.toml")),
        )
        .unwrap();
    }
    let out_dir = dir.join("out");
    let out = ballplate(&[
        "faults",
        scenes.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 4, "{table}");
    assert!(rows[0].starts_with("| fault | controller | peak error"));
    // Sorted by fault: the push first. Its ball is kept; the dead axis row names its flag time.
    assert!(
        rows[2].starts_with("| ball_push | pid |") && rows[2].contains("| kept |"),
        "{table}"
    );
    assert!(
        rows[3].starts_with("| panel_dead_axis | mpc3 |") && rows[3].contains("| 0.25 |"),
        "{table}"
    );
    assert_eq!(
        std::fs::read_to_string(out_dir.join("faults.md")).unwrap(),
        table
    );
    for name in ["mpc3_panel_dead_axis", "pid_ball_push"] {
        let csv = std::fs::read_to_string(out_dir.join(format!("{name}.csv"))).unwrap();
        // The fault column names the fault in the periods it acts.
        let kind = name.split_once('_').unwrap().1;
        assert!(
            csv.lines().any(|l| l.contains(&format!(",{kind},"))),
            "{name}"
        );
        assert!(out_dir.join(format!("{name}.rrd")).exists());
    }
}

#[test]
fn a_missing_folder_or_a_folder_without_scenes_is_bad_input() {
    assert_bad_input(
        &ballplate(&["faults", "/nonexistent/faults"]),
        &["/nonexistent/faults"],
    );
    let empty = scratch("faults-empty");
    assert_bad_input(
        &ballplate(&["faults", empty.to_str().unwrap()]),
        &["no scene files"],
    );
}

#[test]
fn a_bad_fault_is_refused_naming_its_key() {
    let dir = scratch("faults-bad");
    let text = std::fs::read_to_string(repo().join("scenes/faults/mpc3_servo_slowed.toml"))
        .unwrap()
        .replace("factor = 0.25", "factor = 1.5");
    std::fs::write(dir.join("bad.toml"), text).unwrap();
    assert_bad_input(
        &ballplate(&["faults", dir.to_str().unwrap()]),
        &["faults[0].factor"],
    );
}

#[test]
fn the_readme_table_is_what_the_command_prints() {
    let out = ballplate(&["faults", "scenes/faults"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).unwrap();
    assert_eq!(table.lines().count(), 2 + 33, "{table}");
    let readme = std::fs::read_to_string(repo().join("scenes/faults/README.md")).unwrap();
    assert!(
        readme.contains(&table),
        "README.md's fault table is stale: run `ballplate faults scenes/faults` and paste\n{table}"
    );
}
