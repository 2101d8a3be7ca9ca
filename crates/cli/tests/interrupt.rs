//! Stopped half way by SIGINT or SIGTERM, `replay` and `run` keep every finished output whole,
//! leave no partial file, say in one line what was kept and exit with 128 + the signal
//! (`calibrate` writes no report, only its journal; its resume is in `calibrate_resume.rs`); an
//! output place that cannot be written is refused before any physics runs. (The sweep's stop
//! and resume is in `sweep.rs`.)
#![cfg(unix)]

mod common;

use ballplate_record::{CSV_HEADER, read_rrd_summary};
use common::{assert_bad_input, ballplate, scratch};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str]) -> Child {
    let mut command = Command::new(env!("CARGO_BIN_EXE_ballplate"));
    command
        .args(args)
        .current_dir(common::repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    common::with_default_signals(&mut command);
    command.spawn().expect("the ballplate binary runs")
}

/// Polls until `ready` holds, failing if the command ends first (it was meant to be stopped
/// half way) or nothing happens for two minutes.
fn wait_until(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
    let started = Instant::now();
    while !ready() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the command ended before {what}"
        );
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no {what} in 2 min"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn signal(child: &Child, signal: libc::c_int) {
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on the child we spawned and have not yet waited for.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
}

/// The file names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

fn with_ext(dir: &Path, ext: &str) -> Vec<PathBuf> {
    names(dir)
        .iter()
        .filter(|n| n.ends_with(ext))
        .map(|n| dir.join(n))
        .collect()
}

/// No partial file (`.partial`, `.partial.png`), no write probe left in `dir`.
fn assert_no_leftovers(dir: &Path) {
    for n in names(dir) {
        assert!(
            !n.contains(".partial") && !n.starts_with(".ballplate-probe") && !n.ends_with(".tmp"),
            "{n} left in {}",
            dir.display()
        );
    }
}

/// The one line that says the command was interrupted (the rest of stderr is progress).
fn interrupted_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("interrupted")).collect();
    assert_eq!(lines.len(), 1, "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        lines[0].starts_with("ballplate: interrupted: "),
        "{}",
        lines[0]
    );
    lines[0].to_string()
}

/// A CSV of a whole run: the run header and `rows` rows of as many columns.
fn assert_whole_csv(path: &Path, rows: usize) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER), "{}", path.display());
    let columns = CSV_HEADER.split(',').count();
    let body: Vec<&str> = lines.collect();
    assert_eq!(body.len(), rows, "{}", path.display());
    for l in body {
        assert_eq!(l.split(',').count(), columns, "{}: {l}", path.display());
    }
}

#[test]
fn replay_stopped_by_sigint_keeps_the_finished_scenes_whole() {
    let dir = scratch("int-replay");
    let out = dir.join("out");
    // Ten minutes of every figure: long enough that the signal lands half way.
    let duration_s = 600;
    let mut child = spawn(&[
        "replay",
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--set",
        &format!("duration_s={duration_s}"),
    ]);
    // The CSV is a scene's last file: once one is there, a scene is kept.
    wait_until(&mut child, "a scene was written", || {
        out.is_dir() && !with_ext(&out, ".csv").is_empty()
    });
    signal(&child, libc::SIGINT);
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(130));
    let line = interrupted_line(&result);
    // No tables of a replay that did not finish.
    assert!(result.stdout.is_empty(), "{line}");

    let kept: usize = line
        .split("kept ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|k| k.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!((1..9).contains(&kept), "{line}");
    assert!(line.contains(&format!("kept {kept} of 9 scenes in {}", out.display())));
    assert_no_leftovers(&out);
    let csvs = with_ext(&out, ".csv");
    let rrds = with_ext(&out, ".rrd");
    assert_eq!(csvs.len(), kept, "{:?}", names(&out));
    assert_eq!(rrds.len(), kept, "{:?}", names(&out));
    for (csv, rrd) in csvs.iter().zip(&rrds) {
        // Each kept scene is named in the line, and its files hold the whole run.
        let stem = csv.file_stem().unwrap().to_str().unwrap();
        assert_eq!(rrd.file_stem().unwrap().to_str().unwrap(), stem);
        assert!(line.contains(stem), "{stem} not in {line}");
        assert_whole_csv(csv, duration_s * 20);
        let summary = read_rrd_summary(rrd).unwrap_or_else(|e| panic!("{}: {e}", rrd.display()));
        assert_eq!(summary.sim_time_rows("plots/x/setpoint"), duration_s * 20);
    }
    // The scenes not kept are named too: cut short or not started.
    assert!(
        line.contains("cut short, not written: ") || line.contains("not started: "),
        "{line}"
    );
}

/// Whether the process has a handler for `signal` (Linux: the SigCgt mask of /proc/PID/status).
#[cfg(target_os = "linux")]
fn catches(pid: u32, signal: libc::c_int) -> bool {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigCgt:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        .is_some_and(|mask| mask & (1 << (signal - 1)) != 0)
}

#[cfg(target_os = "linux")]
#[test]
fn run_stopped_by_sigterm_writes_nothing_and_says_where_it_stopped() {
    let dir = scratch("int-run");
    let scene = dir.join("long.toml");
    // An hour of simulated time: minutes of physics, so the signal lands in the middle.
    std::fs::write(
        &scene,
        "duration_s = 3600.0\n[controller]\npreset = \"lqr2\"\n",
    )
    .unwrap();
    let (rrd, csv) = (dir.join("long.rrd"), dir.join("long.csv"));
    let mut child = spawn(&[
        "run",
        scene.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let pid = child.id();
    wait_until(&mut child, "the handler was installed", || {
        catches(pid, libc::SIGTERM)
    });
    signal(&child, libc::SIGTERM);
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(143));
    let line = interrupted_line(&result);
    assert!(result.stdout.is_empty(), "{line}");
    let at: f64 = line
        .split(" stopped at ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!((0.0..3600.0).contains(&at), "{line}");
    assert!(line.contains(&format!(
        "of 3600 s; not written: {}, {}",
        rrd.display(),
        csv.display()
    )));
    // Nothing but the scene: no recording or table of a run cut short, no partial file.
    assert_eq!(names(&dir), ["long.toml"]);
}

/// `ballplate calibrate` of `cal` (next to `scene`, a scene file's text) on one job, with
/// `--at` a plant file when `at` is set, stopped by SIGINT once its handler is installed: exit
/// 130, one line saying no report was written and where the journal is, and no output but the
/// journal.
#[cfg(target_os = "linux")]
fn calibrate_stopped_writes_no_report(name: &str, scene: &str, cal: &str, at: bool) {
    let dir = scratch(name);
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    std::fs::write(
        dir.join("plant.toml"),
        "[plant.ball]\nviscous_rolling_s = 0.2\n",
    )
    .unwrap();
    std::fs::write(dir.join("cal.toml"), cal).unwrap();
    let out = dir.join("out");
    let (cal, out_arg) = (dir.join("cal.toml"), out.display().to_string());
    let plant = dir.join("plant.toml").display().to_string();
    let mut all = vec![
        "calibrate",
        cal.to_str().unwrap(),
        "--out",
        &out_arg,
        "--jobs",
        "1",
    ];
    if at {
        all.extend(["--at", plant.as_str()]);
    }
    let mut child = spawn(&all);
    let pid = child.id();
    wait_until(&mut child, "the handler was installed", || {
        catches(pid, libc::SIGINT)
    });
    signal(&child, libc::SIGINT);
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(130));
    let line = interrupted_line(&result);
    assert!(
        line.contains("no report written") && line.contains("calibration.journal.jsonl"),
        "{line}"
    );
    assert!(result.stdout.is_empty(), "{line}");
    assert_eq!(names(&out), ["calibration.journal.jsonl"]);
}

const ONE_FIT: &str = "[[fit]]\nkey = \"plant.ball.viscous_rolling_s\"\nmin = 0.0\nmax = 1.0\n[[target]]\nscene = \"scene.toml\"\nmetric = \"ise.x\"\nvalue = 100.0\n";

#[cfg(target_os = "linux")]
#[test]
fn calibrate_stopped_by_sigint_writes_no_report() {
    // 8 particles for 20 iterations of a 20 s run: minutes of physics.
    calibrate_stopped_writes_no_report(
        "int-cal",
        "duration_s = 20.0\n[controller]\npreset = \"lqr2\"\n",
        &format!("[optimiser]\nparticles = 8\niterations = 20\n{ONE_FIT}"),
        false,
    );
}

#[cfg(target_os = "linux")]
#[test]
fn calibrate_at_given_values_stopped_by_sigint_writes_no_report() {
    // No search: the assessment alone, 17 plants on 4 noise seeds of a 60 s run.
    calibrate_stopped_writes_no_report(
        "int-cal-at",
        "duration_s = 60.0\n[controller]\npreset = \"lqr2\"\n",
        ONE_FIT,
        true,
    );
}

#[test]
fn an_output_place_that_cannot_be_written_is_refused_before_the_physics() {
    let dir = scratch("int-unwritable");
    // A folder under a regular file cannot be made, not even by root.
    let file = dir.join("file");
    std::fs::write(&file, b"").unwrap();
    let under = file.join("out");
    let under_s = under.to_str().unwrap();
    let out = ballplate(&["replay", "--out", under_s]);
    assert_bad_input(
        &out,
        &[
            under_s,
            "cannot create the output folder",
            "Not a directory",
        ],
    );
    assert!(out.stdout.is_empty());

    let sweep = dir.join("s.toml");
    std::fs::write(
        dir.join("base.toml"),
        "duration_s = 3600.0\n[controller]\npreset = \"lqr2\"\n",
    )
    .unwrap();
    std::fs::write(&sweep, "scene = \"base.toml\"\nseeds = [1, 2]\n").unwrap();
    let out = ballplate(&["sweep", sweep.to_str().unwrap(), "--out", under_s]);
    assert_bad_input(&out, &[under_s, "cannot create the output folder"]);

    // `run` used to find out only after the physics (an hour of it here), with exit 1.
    let scene = dir.join("base.toml");
    let csv = under.join("a.csv");
    let out = ballplate(&[
        "run",
        scene.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_bad_input(&out, &[csv.to_str().unwrap(), "cannot write into"]);
    let out = ballplate(&[
        "run",
        scene.to_str().unwrap(),
        "--rrd",
        dir.to_str().unwrap(),
    ]);
    assert_bad_input(&out, &[dir.to_str().unwrap(), "is a folder"]);
    assert!(out.stdout.is_empty());
    assert_eq!(names(&dir), ["base.toml", "file", "s.toml"]);
}
