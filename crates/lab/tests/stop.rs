//! `RunOptions::stop`: a run asked to stop ends at the next control period as `Interrupted`,
//! and a flag left clear changes nothing.

use ballplate_lab::{Backend, End, RunOptions, Scene, run, run_with};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn scene() -> Scene {
    Scene::parse(
        "duration_s = 2.0\n[controller]\npreset = \"lqr2\"\n",
        Path::new("stop.toml"),
    )
    .unwrap()
}

#[test]
fn a_raised_flag_ends_the_run_before_its_first_period() {
    static STOP: AtomicBool = AtomicBool::new(true);
    let options = RunOptions {
        stop: Some(&STOP),
        ..RunOptions::default()
    };
    let r = run_with(&scene(), Some(1), Backend::Sil, options).unwrap();
    assert_eq!(r.end, End::Interrupted);
    assert_eq!(r.end.as_str(), "interrupted");
    assert!(r.trace.is_empty());
    assert_eq!(r.duration_s, 0.0);
}

#[test]
fn a_clear_flag_runs_the_same_as_no_flag() {
    static STOP: AtomicBool = AtomicBool::new(false);
    let options = RunOptions {
        stop: Some(&STOP),
        ..RunOptions::default()
    };
    let with = run_with(&scene(), Some(1), Backend::Sil, options).unwrap();
    let without = run(&scene(), Some(1)).unwrap();
    assert_eq!(with.end, End::Completed);
    assert_eq!(with.trace.len(), 40);
    // Debug text, not `==`: the trace holds NaN for samples the panel did not give.
    assert_eq!(format!("{:?}", with.trace), format!("{:?}", without.trace));
}
