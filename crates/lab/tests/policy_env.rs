//! The learning environment (`policy_env`): its return ranks a good controller above doing
//! nothing and doing nothing above throwing the ball off; an episode stepped with a network's
//! actions is, tick for tick, the policy law run on the same twin; the draw is the seed's.

use ballplate_control::controllers::policy::*;
use ballplate_control::{ControlLoop, Controller, ControllerGains};
use ballplate_lab::controller::plan;
use ballplate_lab::overrides::parse_scene;
use ballplate_lab::policy_env::{PolicyEnv, TaskConfig};
use ballplate_lab::session::{Command, Twin};
use ballplate_lab::{End, Scene};
use std::path::Path;

fn scene(preset: &str) -> Scene {
    let text = format!("[controller]\npreset = \"{preset}\"\n");
    parse_scene(&text, Path::new("policy_env.toml"), &[]).unwrap()
}

/// LQR2's gain as a linear network on the policy's observation: u = −K (x − x_sp).
fn lqr2_net(scene: &Scene) -> Mlp {
    let config = plan(scene).unwrap().loop_config;
    let ControllerGains::StateFeedback(g) = config.controller else {
        panic!("lqr2 is a state feedback")
    };
    Mlp::state_feedback(&g.k, config.constraints.u_max).unwrap()
}

/// The return of one episode of `seed` under `policy`, and how it ended.
fn episode(
    env: &mut PolicyEnv,
    seed: u64,
    mut policy: impl FnMut(&[f32; OBSERVATION_LEN], usize) -> [f32; 2],
) -> (f64, usize, Option<End>) {
    let (mut obs, _) = env.reset(seed).unwrap();
    let mut total = 0.0;
    for k in 0.. {
        let s = env.step(policy(&obs, k)).unwrap();
        total += s.reward;
        obs = s.obs;
        if s.terminated || s.truncated {
            return (total, k + 1, s.end);
        }
    }
    unreachable!()
}

#[test]
fn the_return_ranks_lqr2_above_zero_action_above_throwing_the_ball_off() {
    let base = scene("lqr2");
    let net = lqr2_net(&base);
    // Starting at rest, so the level plate keeps the ball: zero action completes, and the
    // ranking tests the reward, not the start.
    let task = TaskConfig {
        start_speed_mm_s: 0.0,
        ..TaskConfig::default()
    };
    let mut env = PolicyEnv::new(base, task).unwrap();
    for seed in 0..3 {
        let (lqr2, n_lqr2, end_lqr2) = episode(&mut env, seed, |o, _| net.forward(o));
        let (zero, n_zero, end_zero) = episode(&mut env, seed, |_, _| [0.0, 0.0]);
        let (tilt, n_tilt, end_tilt) = episode(&mut env, seed, |_, _| [1.0, 1.0]);
        // Uniform random actions from a fixed hash of the step.
        let (random, ..) = episode(&mut env, seed, |_, k| {
            let h = (k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ seed;
            [
                ((h >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0,
                ((h >> 16 & 0xff_ffff) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0,
            ]
        });
        assert_eq!(end_lqr2, Some(End::Completed), "seed {seed}");
        assert!(
            matches!(end_tilt, Some(End::Plant(_))),
            "seed {seed}: {end_tilt:?}"
        );
        eprintln!(
            "seed {seed}: lqr2 {lqr2:.1} ({n_lqr2}), zero {zero:.1} ({n_zero}, {end_zero:?}), tilt {tilt:.1} ({n_tilt}), random {random:.1}"
        );
        assert_eq!(end_zero, Some(End::Completed));
        assert!(
            lqr2 > zero && zero > tilt && zero > random,
            "seed {seed}: {lqr2} {zero} {tilt} {random}"
        );
        // Every step kept earns within [0, 1]; the fall costs 10 in place of the last step.
        assert!(lqr2 >= 0.0 && lqr2 <= n_lqr2 as f64);
        assert!(tilt >= -10.0 && tilt <= (n_tilt - 1) as f64 - 10.0);
    }
}

#[test]
fn an_episode_stepped_with_a_network_is_the_policy_law_on_the_same_twin() {
    let base = scene("lqr2");
    let net = lqr2_net(&base);
    // A little nonlinearity and cross-coupling, so the test is not only the linear case.
    let mut env = PolicyEnv::new(base.clone(), TaskConfig::default()).unwrap();
    let (mut obs, start) = env.reset(7).unwrap();
    let episode_scene = env.episode_scene().unwrap().clone();
    let mut trained = Vec::new();
    loop {
        let s = env.step(net.forward(&obs)).unwrap();
        obs = s.obs;
        trained.push(env.twin().unwrap().truth().ball_plate_pos);
        if s.terminated || s.truncated {
            break;
        }
    }
    // The same episode flown by the law in the preset's loop.
    let settings = plan(&episode_scene).unwrap().loop_config.settings();
    let mut law = ControlLoop::with_law(settings, PolicyLaw::new(net));
    let mut twin = Twin::new(&episode_scene, Some(start.seed)).unwrap();
    let mut flown = Vec::new();
    while !twin.is_done() {
        let p = twin.period();
        if p.reset_controller {
            Controller::reset(&mut law);
        }
        let sp = p.setpoint.map(|v| v as f32);
        let out = law.tick(p.raw, sp);
        let step = twin.step(Command::Compare(out.compare), Some(&out));
        flown.push(step.truth.ball_plate_pos);
    }
    assert_eq!(trained.len(), flown.len());
    assert_eq!(trained, flown, "bit for bit");
}

#[test]
fn the_draw_is_the_seeds_and_bad_tasks_name_the_option() {
    let base = scene("lqr2");
    let task = TaskConfig {
        randomize: vec![("plant.servo.deadband_us".into(), 0.0, 8.0)],
        ..TaskConfig::default()
    };
    let mut env = PolicyEnv::new(base.clone(), task.clone()).unwrap();
    let (o1, a) = env.reset(3).unwrap();
    let (_, b) = env.reset(4).unwrap();
    let (o2, c) = env.reset(3).unwrap();
    assert_eq!((&a, o1), (&c, o2));
    assert_ne!(a, b);
    assert!(a.ball_mm[0].abs() <= 0.5 * 161.0 && a.velocity_mm_s[1].abs() <= 100.0);
    assert!((0.0..=8.0).contains(&a.randomized[0].1));
    assert_eq!(a.setpoints[0].t_s, 0.0);
    // The ball starts where the draw put it.
    let t = env.twin().unwrap().truth();
    assert!(
        (t.ball_plate_pos[0] * 1e3 - c.ball_mm[0]).abs() < 0.5,
        "{t:?} {c:?}"
    );
    for (bad, key) in [
        (
            TaskConfig {
                smoothness: 2.0,
                ..TaskConfig::default()
            },
            "smoothness",
        ),
        (
            TaskConfig {
                hold_s: [3.0, 1.0],
                ..TaskConfig::default()
            },
            "hold_s[1]",
        ),
        (
            TaskConfig {
                randomize: vec![("controller.psi".into(), 0.0, 1.0)],
                ..TaskConfig::default()
            },
            "only plant",
        ),
        (
            TaskConfig {
                randomize: vec![("plant.servo.deadband_us".into(), -5.0, 1.0)],
                ..TaskConfig::default()
            },
            "deadband_us = -5",
        ),
    ] {
        let e = PolicyEnv::new(base.clone(), bad).err().unwrap();
        assert!(e.contains(key), "{key}: {e}");
    }
    // Step before reset, and a NaN action.
    let mut env = PolicyEnv::new(base, task).unwrap();
    assert!(env.step([0.0, 0.0]).unwrap_err().contains("reset"));
    env.reset(0).unwrap();
    assert!(env.step([f32::NAN, 0.0]).unwrap_err().contains("finite"));
}
