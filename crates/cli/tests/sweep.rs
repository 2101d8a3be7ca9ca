//! Sweeps that survive and scale: the same table whatever the number of threads, shards run as
//! separate processes and merged, a sweep killed half way and rerun, failing points as rows.

mod common;

use common::{Scratch, assert_bad_input, ballplate, kill_once_journaled, scratch};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A base scene and a sweep of `runs` points (a rolling resistance grid × two seeds).
fn grid(dir: &Path, duration_s: f64, values: usize) -> PathBuf {
    write(
        dir,
        "base.toml",
        &format!("duration_s = {duration_s}\n[controller]\npreset = \"lqr2\"\n"),
    );
    let list: Vec<String> = (0..values)
        .map(|i| format!("{}", i as f64 * 0.0004))
        .collect();
    write(
        dir,
        "s.toml",
        &format!(
            "scene = \"base.toml\"\nseeds = [1, 2]\n[[vary]]\nkey = \"plant.ball.rolling_resistance\"\nvalues = [{}]\n",
            list.join(", ")
        ),
    )
}

/// A scratch folder with [`grid`] and its table, run uninterrupted and unsharded in `whole/`.
fn grid_and_whole_table(name: &str, duration_s: f64, values: usize) -> (Scratch, PathBuf, PathBuf) {
    let dir = scratch(name);
    let s = grid(&dir, duration_s, values);
    let whole = dir.join("whole");
    sweep_ok(&[
        "sweep",
        s.to_str().unwrap(),
        "--out",
        whole.to_str().unwrap(),
    ]);
    (dir, s, whole)
}

fn sweep_ok(args: &[&str]) -> std::process::Output {
    let out = ballplate(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn one_and_two_jobs_write_the_same_table() {
    let dir = scratch("sweep-jobs");
    let s = grid(&dir, 3.0, 4);
    let s = s.to_str().unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    sweep_ok(&["sweep", s, "--out", a.to_str().unwrap(), "--jobs", "1"]);
    sweep_ok(&["sweep", s, "--out", b.to_str().unwrap(), "--jobs", "2"]);
    let table = read(&a.join("sweep.csv"));
    assert_eq!(table.lines().count(), 9, "{table}");
    // The rows differ from one another (the grid is really applied), and both runs agree.
    let ise: Vec<&str> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    assert!(ise.windows(2).any(|w| w[0] != w[1]), "{table}");
    assert_eq!(table, read(&b.join("sweep.csv")));
    assert_eq!(
        read(&a.join("sweep.manifest.json")),
        read(&b.join("sweep.manifest.json"))
    );
    // A finished sweep leaves no journal behind.
    assert!(!a.join("sweep.journal.jsonl").exists());
}

#[test]
fn shards_run_as_separate_processes_merge_into_the_unsharded_table() {
    let (dir, s, whole) = grid_and_whole_table("sweep-shards", 2.0, 5);
    let s = s.to_str().unwrap();
    // Three shards at once, each its own process and folder, as array tasks on a cluster.
    let children: Vec<_> = (0..3)
        .map(|i| {
            let out = dir.join(format!("task{i}"));
            Command::new(env!("CARGO_BIN_EXE_ballplate"))
                .args(["sweep", s, "--jobs", "1", "--shard", &format!("{i}/3")])
                .arg("--out")
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let merged = dir.join("merged");
    let tasks: Vec<String> = (0..3)
        .map(|i| dir.join(format!("task{i}")).to_str().unwrap().to_string())
        .collect();
    let mut args = vec!["sweep-merge"];
    args.extend(tasks.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    sweep_ok(&args);
    assert_eq!(
        read(&merged.join("sweep.csv")),
        read(&whole.join("sweep.csv"))
    );
    assert_eq!(
        read(&merged.join("sweep.manifest.json")),
        read(&whole.join("sweep.manifest.json"))
    );
}

#[test]
fn merges_of_the_wrong_shards_are_refused() {
    let dir = scratch("sweep-badmerge");
    let s = grid(&dir, 1.0, 2);
    let s = s.to_str().unwrap();
    let shard = |i: usize, out: &str| {
        let o = dir.join(out);
        sweep_ok(&[
            "sweep",
            s,
            "--out",
            o.to_str().unwrap(),
            "--shard",
            &format!("{i}/2"),
        ]);
        o.to_str().unwrap().to_string()
    };
    let (a0, a1, again0) = (shard(0, "a0"), shard(1, "a1"), shard(0, "again0"));
    let m = dir.join("m");
    let m = m.to_str().unwrap();
    // A shard missing, a shard twice.
    assert_bad_input(
        &ballplate(&["sweep-merge", &a0, "--out", m]),
        &["1/2", "missing"],
    );
    assert_bad_input(
        &ballplate(&["sweep-merge", &a0, &a1, &again0, "--out", m]),
        &["0/2", "twice"],
    );
    // Shard 1 of another sweep (another grid value).
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    let o = grid(&other, 1.0, 3);
    let b1 = other.join("b1");
    sweep_ok(&[
        "sweep",
        o.to_str().unwrap(),
        "--out",
        b1.to_str().unwrap(),
        "--shard",
        "1/2",
    ]);
    assert_bad_input(
        &ballplate(&["sweep-merge", &a0, b1.to_str().unwrap(), "--out", m]),
        &["another sweep"],
    );
    // A table changed after its manifest was written.
    let t = Path::new(&a1).join("sweep_1_of_2.csv");
    let text = read(&t).replacen(",completed,", ",diverged,", 1);
    std::fs::write(&t, text).unwrap();
    assert_bad_input(
        &ballplate(&["sweep-merge", &a0, &a1, "--out", m]),
        &["sweep_1_of_2.csv", "manifest"],
    );
    // A folder without shards (the scratch folder holds only the sweep files and folders).
    assert_bad_input(
        &ballplate(&["sweep-merge", dir.to_str().unwrap(), "--out", m]),
        &["no shard"],
    );
    assert!(!Path::new(m).join("sweep.csv").exists());
}

#[test]
fn a_sweep_killed_half_way_and_rerun_writes_the_uninterrupted_table() {
    let (dir, s, whole) = grid_and_whole_table("sweep-kill", 20.0, 8);
    let s_str = s.to_str().unwrap();

    let out = dir.join("out");
    let journal = out.join("sweep.journal.jsonl");
    let args = [
        "sweep",
        s_str,
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    let kept = kill_once_journaled(&args, &journal, 3);
    assert!((3..16).contains(&kept), "{kept} journal lines");
    assert!(!out.join("sweep.csv").exists());

    // The journal belongs to this sweep: another grid in the same folder is refused.
    let original = read(&s);
    std::fs::write(&s, original.replace("0.0004,", "0.0005,")).unwrap();
    assert_bad_input(
        &ballplate(&["sweep", s_str, "--out", out.to_str().unwrap()]),
        &["sweep.journal.jsonl", "another sweep"],
    );
    std::fs::write(&s, &original).unwrap();

    // A line cut short, as a kill during the write leaves it, is run again.
    let mut text = read(&journal);
    let cut = text.lines().last().unwrap()[..40].to_string();
    text.push_str(&cut);
    std::fs::write(&journal, text).unwrap();

    let rerun = sweep_ok(&[
        "sweep",
        s_str,
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    let err = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        err.contains(&format!("resuming: {kept} of 16 runs already done")),
        "{err}"
    );
    assert!(err.contains("1 incomplete line(s) dropped"), "{err}");
    assert_eq!(read(&out.join("sweep.csv")), read(&whole.join("sweep.csv")));
    assert_eq!(
        read(&out.join("sweep.manifest.json")),
        read(&whole.join("sweep.manifest.json"))
    );
    assert!(!journal.exists());
}

#[cfg(unix)]
#[test]
fn a_sweep_stopped_by_sigterm_keeps_its_journal_writes_no_table_and_resumes() {
    let (dir, s, whole) = grid_and_whole_table("sweep-term", 60.0, 8);
    let s_str = s.to_str().unwrap();
    let out = dir.join("out");
    let journal = out.join("sweep.journal.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ballplate"))
        .args(["sweep", s_str, "--jobs", "1", "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = |p: &Path| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    let started = Instant::now();
    while lines(&journal) < 2 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it could be stopped"
        );
        assert!(started.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on the child spawned above, not yet waited for.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGTERM) }, 0);
    let stopped = child.wait_with_output().unwrap();
    assert_eq!(stopped.status.code(), Some(143));
    assert!(stopped.stdout.is_empty());
    let err = String::from_utf8_lossy(&stopped.stderr);
    let said: Vec<&str> = err.lines().filter(|l| l.contains("interrupted")).collect();
    assert_eq!(said.len(), 1, "{err}");
    let kept = lines(&journal);
    // One job: at most the run in flight is cut short; the rest did not start.
    let expect = |cut: usize| {
        format!(
            "ballplate: interrupted: kept {kept} of 16 runs in {} ({cut} cut short, {} not started); rerun the same command to finish",
            journal.display(),
            16 - kept - cut
        )
    };
    assert!(said[0] == expect(0) || said[0] == expect(1), "{}", said[0]);
    // Every journal line is whole (the stop waits for none of them to be cut).
    let text = read(&journal);
    assert!(text.ends_with('\n'));
    for l in text.lines() {
        serde_json::from_str::<serde_json::Value>(l).unwrap_or_else(|e| panic!("{e}: {l}"));
    }
    // No table, no manifest, no partial file.
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["sweep.journal.jsonl"]);

    let rerun = sweep_ok(&["sweep", s_str, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        err.contains(&format!("resuming: {kept} of 16 runs already done")),
        "{err}"
    );
    assert!(!err.contains("dropped"), "{err}");
    assert_eq!(read(&out.join("sweep.csv")), read(&whole.join("sweep.csv")));
    assert_eq!(
        read(&out.join("sweep.manifest.json")),
        read(&whole.join("sweep.manifest.json"))
    );
    assert!(!journal.exists());
}

#[test]
fn a_point_that_fails_is_a_row_with_its_end_and_the_sweep_goes_on() {
    let dir = scratch("sweep-fail");
    // The plate held at 8 degrees: the ball is still on it after 0.2 s, gone after 10 s.
    write(
        &dir,
        "tilted.toml",
        "[controller]\npreset = \"open_loop\"\nschedule = [{ t_s = 0.0, phi_deg = 8.0, theta_deg = 0.0 }]\n",
    );
    let s = write(
        &dir,
        "s.toml",
        "scene = \"tilted.toml\"\n[[vary]]\nkey = \"duration_s\"\nvalues = [0.2, 10.0]\n",
    );
    let out = dir.join("out");
    let r = sweep_ok(&["sweep", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let table = read(&out.join("sweep.csv"));
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert_eq!(rows[0][3], "completed");
    assert!(rows[0][4].parse::<f64>().is_ok(), "{table}");
    assert_eq!(rows[1][3], "ball_left_plate");
    assert_eq!(rows[1].len(), rows[0].len());
    assert!(rows[1][4..].iter().all(|c| c.is_empty()), "{table}");
    assert!(String::from_utf8_lossy(&r.stderr).contains("1 of 2 runs did not complete"));
}
