//! A calibration killed anywhere (SIGKILL: no handler, nothing flushed but what was synced)
//! goes on from its journal to the report an uninterrupted calibration writes, byte for byte:
//! killed in the middle of a generation, about when one generation ends, and inside the
//! intervals' profile, and with a journal line cut short. A journal that cannot serve (another
//! file, another seed, not a journal) is refused in one line with exit 2; `--fresh` starts
//! over.
#![cfg(unix)]

mod common;

use common::{assert_bad_input, ballplate, scratch};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SCENE: &str = "duration_s = 3.0\n[controller]\npreset = \"mpc3\"\n[setpoints]\nkind = \"steps\"\nsteps = [{ t_s = 0.0, x_mm = 25.0, y_mm = -15.0 }]\n";

/// A swarm of 4 for 3 generations after the first, on 2 noise seeds: 8 seed lines a
/// generation (fewer once some are decided early), then the profile's.
fn calibration(dir: &Path, ise: f64) -> String {
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    let text = format!(
        "[objective]\nseeds = 2\n[optimiser]\nparticles = 4\niterations = 3\n\
         [[fit]]\nkey = \"plant.ball.viscous_rolling_s\"\nmin = 0.0\nmax = 1.0\n\
         [[fit]]\nkey = \"plant.ball.rolling_resistance\"\nmin = 0.0002\nmax = 0.003\n\
         [[target]]\nscene = \"scene.toml\"\nmetric = \"ise.x\"\nvalue = {ise}\n\
         [[target]]\nscene = \"scene.toml\"\nmetric = \"settles.x\"\nvalue = true\n"
    );
    let path = dir.join("cal.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn args<'a>(cal: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["calibrate", cal, "--out", out, "--seed", "3", "--jobs", "1"];
    a.extend_from_slice(extra);
    a
}

/// The report's three files.
fn report(out: &Path) -> Vec<Vec<u8>> {
    ["plant.toml", "report.md", "report.json"]
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}")))
        .collect()
}

fn journal(out: &Path) -> PathBuf {
    out.join("calibration.journal.jsonl")
}

/// Starts the calibration and kills it once `when` holds for its journal's text.
fn kill_when(cal: &str, out: &Path, when: impl Fn(&str) -> bool) {
    let out_arg = out.display().to_string();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ballplate"))
        .args(args(cal, &out_arg, &[]))
        .current_dir(common::repo())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        let text = std::fs::read_to_string(journal(out)).unwrap_or_default();
        if when(&text) {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the calibration ended before it could be killed"
        );
        assert!(started.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// When to kill, from the journal's text.
type KillWhen = Box<dyn Fn(&str) -> bool>;

fn lines(text: &str) -> usize {
    text.lines().count()
}

#[test]
fn a_killed_calibration_goes_on_to_the_uninterrupted_report() {
    let d = scratch("resume");
    let cal = calibration(&d, 90.0);
    let whole = d.join("whole");
    let o = ballplate(&args(&cal, whole.to_str().unwrap(), &[]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let expected = report(&whole);
    // The journal is gone once the report is written.
    assert!(!journal(&whole).exists());
    let report_json: serde_json::Value = serde_json::from_slice(&expected[2]).unwrap();
    let evaluations = report_json["evaluations"].as_u64().unwrap();
    assert!(evaluations > 16, "{evaluations}");

    // The header, then: 3 seed lines (inside the first generation); 8 (about where the first
    // generation ends); the first of the intervals' lines (inside the profile).
    let points: [(&str, KillWhen); 3] = [
        ("mid-generation", Box::new(|t| lines(t) > 3)),
        ("between generations", Box::new(|t| lines(t) > 8)),
        (
            "inside the profile",
            Box::new(|t| t.contains("\"kind\":\"interval\"")),
        ),
    ];
    for (n, (name, when)) in points.iter().enumerate() {
        let out = d.join(format!("killed{n}"));
        kill_when(&cal, &out, when);
        assert!(!out.join("report.json").exists(), "{name}: a report");
        let kept = std::fs::read_to_string(journal(&out)).unwrap();
        if n == 1 {
            // A line cut short by the kill: dropped on the way back in.
            let mut cut = kept.clone();
            cut.push_str("0123456789abcdef {\"kind\":\"seed\",\"x\":[4");
            std::fs::write(journal(&out), cut).unwrap();
        }
        let o = ballplate(&args(&cal, out.to_str().unwrap(), &[]));
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let said = String::from_utf8_lossy(&o.stderr);
        assert!(said.contains("going on from"), "{name}: {said}");
        if n == 1 {
            assert!(said.contains("1 cut short and dropped"), "{name}: {said}");
        }
        assert!(
            report(&out) == expected,
            "{name}: the resumed report differs from the uninterrupted one (journal {} lines)",
            lines(&kept)
        );
    }
}

#[test]
fn a_journal_that_cannot_serve_is_refused_in_one_line() {
    let d = scratch("resume-refused");
    let cal = calibration(&d, 90.0);
    let out = d.join("out");
    let out_arg = out.display().to_string();
    kill_when(&cal, &out, |t| lines(t) > 2);
    // Another seed.
    let o = ballplate(&[
        "calibrate",
        &cal,
        "--out",
        &out_arg,
        "--seed",
        "4",
        "--jobs",
        "1",
    ]);
    assert_bad_input(
        &o,
        &["calibration.journal.jsonl", "--seed 3, not 4", "--fresh"],
    );
    // Another file: a target's value changed.
    let other = calibration(&d, 95.0);
    let o = ballplate(&args(&other, &out_arg, &[]));
    assert_bad_input(
        &o,
        &[
            "calibration.journal.jsonl",
            "another calibration",
            "--fresh",
        ],
    );
    // Not a journal.
    std::fs::write(journal(&out), "{}\n").unwrap();
    let o = ballplate(&args(&other, &out_arg, &[]));
    assert_bad_input(
        &o,
        &["calibration.journal.jsonl", "not a calibration journal"],
    );
    // --fresh starts over and ends with a report.
    let o = ballplate(&args(&other, &out_arg, &["--fresh"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("going on from"));
    assert_eq!(report(&out).len(), 3);
}
