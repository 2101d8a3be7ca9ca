//! The hypothesis behind the viscous rolling resistance, tested on the twin: a PI loop around
//! a double integrator is unstable (s³ + CK s + CK/T_i has no s² term), so the paper's PI can
//! only fade, as Fig. 7 shows, if the rig damps the ball's speed. On the ideal lab the PI
//! ball leaves the plate; a viscous rolling resistance of 0.3 1/s alone keeps it on (near the
//! paper's ISE) and its oscillation fades within the holds, so the PI verdict — which holds
//! only for a completed run with a shrinking envelope — holds.

use ballplate_lab::overrides::Override;
use ballplate_lab::verdict::verdicts;
use ballplate_lab::{End, run};

fn pi_and_pid(c: f64) -> Vec<(String, ballplate_lab::RunResult)> {
    let o = [Override {
        key: "plant.ball.viscous_rolling_s".into(),
        value: toml::Value::Float(c),
    }];
    ["fig07_pi", "fig09_pid"]
        .iter()
        .map(|n| {
            let r = run(&ballplate_tests::paper_on_ideal_lab(n, &o), None).unwrap();
            (r.controller.clone(), r)
        })
        .collect()
}

#[test]
fn viscous_rolling_resistance_turns_the_escaping_pi_into_a_fading_one() {
    let mut map = Vec::new();
    for c in [0.0, 0.3] {
        let runs = pi_and_pid(c);
        let pi = &runs[0].1;
        let env = pi.metrics.envelope_ratio;
        let named: Vec<_> = runs
            .iter()
            .map(|(n, r)| (n.clone(), r.metrics.clone()))
            .collect();
        let v = verdicts(&named)
            .into_iter()
            .find(|v| v.controller == "pi")
            .unwrap();
        eprintln!(
            "measured: c = {c} 1/s: PI {} at {:.2} s, envelope x {:?} y {:?}, verdict {} ({})",
            pi.end.as_str(),
            pi.duration_s,
            env.x,
            env.y,
            v.holds,
            v.measured
        );
        map.push((c, pi.end, env, v.holds));
    }
    let (_, end0, _, holds0) = map[0];
    assert_ne!(
        end0,
        End::Completed,
        "the undamped PI should leave the plate"
    );
    assert!(!holds0, "a PI that leaves the plate is not 'slowly fading'");
    let (_, end3, env3, holds3) = map[1];
    assert_eq!(end3, End::Completed);
    assert!(
        env3.x.is_some_and(|r| r < 1.0) && env3.y.is_some_and(|r| r < 1.0),
        "{env3:?}"
    );
    assert!(holds3);
}
