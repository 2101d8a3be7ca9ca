//! The paper's experiments on the twin's ideal lab (`scenes/labs/ideal_lab.toml`: the
//! defaults, one plant for all scenes:
//! only the controller differs, as in the lab). Each test is a claim of §5 that the twin
//! reproduces; the claims it does not reproduce are listed in the README with the reason, and
//! `linear_model_findings.rs` shows that those follow from the paper's own model and gains.

use ballplate_lab::metrics::Metrics;
use ballplate_lab::{End, RunResult, Scene, run};
use std::collections::HashMap;
use std::sync::OnceLock;

const SCENES: [&str; 11] = [
    "paper/fig03_mpc1",
    "paper/fig04_mpc2",
    "paper/fig05_mpc3",
    "paper/fig07_pi",
    "paper/fig08_pd",
    "paper/fig09_pid",
    "paper/fig10_lqr1",
    "paper/fig11_lqr2",
    "paper/fig12_lqr3",
    "paper/p_only",
    "studies/mpc2_no_friction",
];

/// Every scene run once, in parallel, shared by the tests below.
fn runs() -> &'static HashMap<&'static str, RunResult> {
    static RUNS: OnceLock<HashMap<&'static str, RunResult>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let root = ballplate_tests::repo_path("scenes");
        std::thread::scope(|s| {
            let handles: Vec<_> = SCENES
                .iter()
                .map(|name| {
                    let path = root.join(format!("{name}.toml"));
                    s.spawn(move || {
                        // The paper scenes on the ideal lab: the claims below are about the
                        // twin against the paper's model.
                        let scene = match name.strip_prefix("paper/") {
                            Some(paper) => ballplate_tests::paper_on_ideal_lab(paper, &[]),
                            None => Scene::load(&path).unwrap(),
                        };
                        (*name, run(&scene, None).unwrap())
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    })
}

fn metrics(name: &str) -> &'static Metrics {
    &runs()[name].metrics
}

fn settles(m: &Metrics) -> bool {
    m.settling_s.x.is_some() && m.settling_s.y.is_some()
}

fn ise(m: &Metrics) -> f64 {
    m.ise.x + m.ise.y
}

#[test]
fn every_paper_run_but_pi_completes() {
    for name in SCENES {
        let r = &runs()[name];
        if name == "paper/fig07_pi" {
            continue; // PI on a double integrator is unstable; see pi_is_worse_than_pid.
        }
        assert_eq!(r.end, End::Completed, "{name}: {}", r.end.as_str());
        assert_eq!(r.trace.len(), 1200, "{name}: 60 s at 20 Hz");
    }
}

#[test]
fn mpc2_stalls_and_never_settles() {
    let m = metrics("paper/fig04_mpc2");
    assert!(m.stalls > 0, "{m:?}");
    assert!(!settles(m), "{:?}", m.settling_s);
}

#[test]
fn mpc2_without_rolling_resistance_or_dead_band_does_not_stall() {
    let m = metrics("studies/mpc2_no_friction");
    assert_eq!(m.stalls, 0, "{m:?}");
}

#[test]
fn mpc2_moves_gently_with_high_overshoot() {
    let (m2, m3) = (metrics("paper/fig04_mpc2"), metrics("paper/fig05_mpc3"));
    let effort = |m: &Metrics| m.control_effort_deg.x + m.control_effort_deg.y;
    assert!(
        effort(m2) < effort(m3),
        "MPC2 {} vs MPC3 {}",
        effort(m2),
        effort(m3)
    );
    assert!(
        m2.overshoot_pct.x > 20.0 && m2.overshoot_pct.y > 20.0,
        "{:?}",
        m2.overshoot_pct
    );
}

#[test]
fn p_alone_never_settles() {
    let m = metrics("paper/p_only");
    assert!(
        m.settling_s.x.is_none() && m.settling_s.y.is_none(),
        "{:?}",
        m.settling_s
    );
    assert!(
        m.overshoot_pct.x > 50.0 && m.overshoot_pct.y > 50.0,
        "{:?}",
        m.overshoot_pct
    );
}

#[test]
fn pi_is_worse_than_pid() {
    let (pi, pid) = (metrics("paper/fig07_pi"), metrics("paper/fig09_pid"));
    assert!(ise(pi) > ise(pid), "PI {} vs PID {}", ise(pi), ise(pid));
    assert!(!settles(pi));
}

#[test]
fn lqr2_and_lqr3_settle_without_overshoot() {
    for name in ["paper/fig11_lqr2", "paper/fig12_lqr3"] {
        let m = metrics(name);
        assert!(settles(m), "{name}: {:?}", m.settling_s);
        assert!(
            m.overshoot_pct.x < 5.0 && m.overshoot_pct.y < 5.0,
            "{name}: {:?}",
            m.overshoot_pct
        );
    }
}

#[test]
fn the_mpcs_that_table_4_times_settle() {
    for name in ["paper/fig03_mpc1", "paper/fig05_mpc3"] {
        let m = metrics(name);
        assert!(settles(m), "{name}: {:?}", m.settling_each_s);
    }
}

#[test]
fn mpc1_moves_more_violently_than_mpc3() {
    let (m1, m3) = (metrics("paper/fig03_mpc1"), metrics("paper/fig05_mpc3"));
    assert!(m1.control_effort_deg.x > 1.2 * m3.control_effort_deg.x);
    assert!(m1.control_effort_deg.y > 1.2 * m3.control_effort_deg.y);
}

#[test]
fn the_controllers_table_4_cannot_time_do_not_settle_except_pd() {
    // PD settles in the twin (its stall offset is inside the band); see the README.
    for name in ["paper/fig07_pi", "paper/fig10_lqr1", "paper/fig04_mpc2"] {
        assert!(!settles(metrics(name)), "{name} settles");
    }
}

#[test]
fn mpc3_beats_pi_pd_pid_lqr1_and_mpc2() {
    let m3 = ise(metrics("paper/fig05_mpc3"));
    for name in [
        "paper/fig07_pi",
        "paper/fig08_pd",
        "paper/fig09_pid",
        "paper/fig10_lqr1",
        "paper/fig04_mpc2",
    ] {
        assert!(
            m3 < ise(metrics(name)),
            "MPC3 {m3} vs {name} {}",
            ise(metrics(name))
        );
    }
}

#[test]
fn lqr1_stalls_where_lqr2_does_not() {
    // LQR1's smaller gain K_1 leaves a larger band in which rolling resistance holds the ball.
    assert!(metrics("paper/fig10_lqr1").stalls > 0);
    assert_eq!(metrics("paper/fig11_lqr2").stalls, 0);
}
