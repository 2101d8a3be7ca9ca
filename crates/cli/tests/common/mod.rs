//! Helpers shared by the command-line tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn ballplate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ballplate"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("the ballplate binary runs")
}

/// The repository. From the environment cargo sets when it runs a test, not the compile-time
/// value: a target folder shared between checkouts (as CI's is) can hold a test binary built in
/// another checkout, whose baked-in path would name that checkout.
pub fn repo() -> PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from)
        .join("../..")
}

/// The stdout of a `ballplate` command that must succeed (its stderr in the failure).
pub fn stdout(args: &[&str]) -> String {
    let out = ballplate(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

pub use ballplate_lab::scratch::Scratch;

/// [`Scratch`] named `name`, made unique to this process (and apart from the other suites').
pub fn scratch(name: &str) -> Scratch {
    Scratch::new(&format!("ballplate-cli-{name}"))
}

pub fn assert_bad_input(out: &Output, must_name: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "error is not one line: {err}"
    );
    for s in must_name {
        assert!(err.contains(s), "error {err:?} does not name {s:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// Lets `command` catch SIGINT and SIGTERM as from a terminal: a test run in the background of
/// a script inherits both ignored, and ballplate rightly keeps an ignored signal ignored.
#[cfg(unix)]
pub fn with_default_signals(command: &mut std::process::Command) -> &mut std::process::Command {
    use std::os::unix::process::CommandExt as _;
    // SAFETY: between fork and exec, signal(2) only, which is async-signal-safe.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
            Ok(())
        })
    }
}

/// The number of lines in `path` (0 when it is not there).
pub fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

/// Starts `ballplate ARGS` in the repository and kills it (SIGKILL: nothing runs on the way
/// out) once its journal holds `at_least` lines; returns how many it holds then.
pub fn kill_once_journaled(args: &[&str], journal: &Path, at_least: usize) -> usize {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_ballplate"))
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while lines(journal) < at_least {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{args:?} ended before it could be killed"
        );
        assert!(started.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    lines(journal)
}
