//! The constrained MPC (`ballplate_control::controllers::constrained_mpc`, gains from
//! `ballplate_design::constrained_mpc`) in the paper's loop on the twin, against the explicit
//! law with projection (eq. 34-36) that the MPC presets run.

#[path = "../../crates/control/tests/common/kkt.rs"]
mod kkt;
#[path = "../../crates/control/tests/common/reference.rs"]
mod reference;

use ballplate_control::controllers::constrained_mpc::{
    ConstrainedMpc, LIMIT_TOLERANCE_RAD, MAX_QP_STEPS, MpcQpGains, axis_problem,
};
use ballplate_control::qp::{QpStatus, solve};
use ballplate_control::{
    Constraints, ControlLaw, ControlLoop, Controller, ControllerGains, MpcLaw,
};
use ballplate_design::{Preset, constrained_mpc, design};
use ballplate_lab::controller::{PresetController, design_options, loop_settings, plan};
use ballplate_lab::overrides::{load_plant_file, load_scene, parse};
use ballplate_lab::pil::PilLoop;
use ballplate_lab::{Backend, Command, Scene, Twin};
use ballplate_tests::repo_path;

fn scene(sets: &[&str]) -> Scene {
    scene_of("fig05_mpc3", sets)
}

fn scene_of(name: &str, sets: &[&str]) -> Scene {
    let sets: Vec<_> = sets.iter().map(|s| parse(s).unwrap()).collect();
    load_scene(&repo_path(&format!("scenes/paper/{name}.toml")), &sets).unwrap()
}

fn qp_loop(scene: &Scene) -> ControlLoop<ConstrainedMpc> {
    let preset = Preset::from_name(&scene.controller.preset).unwrap();
    let gains = constrained_mpc(&design(preset, &design_options(scene)).unwrap()).unwrap();
    ControlLoop::with_law(loop_settings(scene).unwrap(), ConstrainedMpc::new(gains))
}

/// One period's compare values, and whether the law solved a QP on either axis.
type Tick = ([u16; 2], bool);

/// Runs `scene` to its end with `controller`; `solved` reads it after every tick.
fn run<C: Controller>(
    scene: &Scene,
    controller: &mut C,
    mut solved: impl FnMut(&C) -> bool,
) -> Vec<Tick> {
    let mut twin = Twin::new(scene, None).unwrap();
    let mut ticks = Vec::new();
    while !twin.is_done() {
        let period = twin.period();
        let setpoint = [period.setpoint[0] as f32, period.setpoint[1] as f32];
        let out = controller.tick(period.raw, setpoint);
        ticks.push((out.compare, solved(controller)));
        twin.step(Command::Compare(out.compare), Some(&out));
    }
    ticks
}

fn run_explicit(scene: &Scene) -> Vec<Tick> {
    let mut preset = PresetController::start(scene, &Backend::Sil).unwrap();
    run(scene, &mut preset, |_| false)
}

fn run_qp(scene: &Scene) -> (Vec<Tick>, u32, u32) {
    let mut lp = qp_loop(scene);
    let (mut most_steps, mut fell_back) = (0, 0);
    let ticks = run(scene, &mut lp, |lp| {
        let r = lp.law().last_report();
        most_steps = most_steps.max(r.steps[0]).max(r.steps[1]);
        fell_back += u32::from(r.fell_back[0]) + u32::from(r.fell_back[1]);
        r.solved[0] || r.solved[1]
    });
    (ticks, most_steps, fell_back)
}

#[test]
fn the_first_move_is_the_presets_own_gains() {
    for preset in [Preset::Mpc1, Preset::Mpc2, Preset::Mpc3] {
        let d = design(preset, &ballplate_design::DesignOptions::default()).unwrap();
        let g = constrained_mpc(&d).unwrap();
        let ControllerGains::Mpc(MpcLaw::Reduced(explicit)) = d.gains else {
            panic!("{preset:?} is a reduced MPC")
        };
        assert_eq!(g.moves[0], explicit, "{preset:?}");
        assert_eq!(g.n_u, 5);
        assert!(ConstrainedMpc::new(g).is_decoupled());
    }
}

#[test]
fn where_no_limit_binds_the_law_is_the_explicit_law_bit_for_bit() {
    // Limits wide enough that the unconstrained optimum never reaches them.
    let s = scene(&["constraints.u_max_deg=60"]);
    let (qp, _, _) = run_qp(&s);
    assert!(qp.iter().all(|(_, solved)| !solved), "a limit bound at 60°");
    let explicit = run_explicit(&s);
    assert_eq!(qp.len(), explicit.len());
    assert!(qp.iter().zip(&explicit).all(|(a, b)| a.0 == b.0));
}

#[test]
fn until_a_limit_binds_over_the_horizon_the_law_is_the_explicit_law() {
    // At ±5° the horizon's later moves reach the limit in the first step's swing.
    let s = scene(&["constraints.u_max_deg=5"]);
    let (qp, most_steps, fell_back) = run_qp(&s);
    let explicit = run_explicit(&s);
    let first = qp
        .iter()
        .position(|(_, solved)| *solved)
        .expect("no QP was solved on Figure 5");
    assert!(qp[..first].iter().zip(&explicit).all(|(a, b)| a.0 == b.0));
    assert!(
        most_steps >= 1 && fell_back == 0,
        "steps {most_steps}, fell back {fell_back}"
    );
}

#[test]
fn with_one_move_the_law_is_the_projection() {
    // N_u = 1: clipping Δu then u (eq. 36) is the exact optimum, so the two loops send the
    // same compare values although the limit binds.
    let s = scene(&["controller.nu=1", "constraints.u_max_deg=4"]);
    let (qp, _, fell_back) = run_qp(&s);
    let explicit = run_explicit(&s);
    assert!(
        qp.iter().any(|(_, solved)| *solved),
        "the 4° limit never bound"
    );
    assert_eq!(fell_back, 0);
    assert_eq!(qp.len(), explicit.len());
    let differ = qp.iter().zip(&explicit).filter(|(a, b)| a.0 != b.0).count();
    assert_eq!(differ, 0, "{differ} of {} periods differ", qp.len());
}

/// One run of the solver's study: Figure 5's scene with `preset`, panel-noise `seed` and the
/// limits u_max, Δu_max in degrees; with the loop's constraints.
/// The study's scene: Figure 5 on the rig before the calibrated one (`paper_tables.toml`),
/// where the study's problems were posed. The M4 bench carries them; the calibrated rig's
/// noisier readings pose 14 times as many (1.6 MB, more than the board's flash).
fn study_scene(seed: u32, preset: &str, u_max: &str, du_max: &str) -> (Scene, Constraints) {
    let mut sets = load_plant_file(&repo_path("scenes/calibrated/paper_tables.toml")).unwrap();
    sets.extend(
        [
            format!("controller.preset={preset}"),
            format!("seed={seed}"),
            format!("constraints.u_max_deg={u_max}"),
            format!("constraints.du_max_deg={du_max}"),
        ]
        .iter()
        .map(|s| parse(s).unwrap()),
    );
    let s = load_scene(&repo_path("scenes/paper/fig05_mpc3.toml"), &sets).unwrap();
    let constraints = loop_settings(&s).unwrap().constraints;
    (s, constraints)
}

/// The constrained MPC's gains of `preset` as `scene` designs them.
fn study_gains(scene: &Scene, preset: &str) -> MpcQpGains {
    let p = Preset::from_name(preset).unwrap();
    constrained_mpc(&design(p, &design_options(scene)).unwrap()).unwrap()
}

#[test]
fn every_qp_the_loop_poses_ends_at_its_optimum() {
    // The problems the loop itself poses: Figure 5's set-points on the rig before the
    // calibrated one (`study_scene`; the paper's nine scenes differ only in their preset), panel-noise seeds 0-5, MPC3 and MPC1,
    // under ±5° with 1° per period and under ±3° with 0.5°; each QP rebuilt from the law's
    // report, checked against the optimality conditions and matched with Clarabel's optimum.
    let mut checked = 0;
    let mut with_du_bound = 0;
    let mut worst = 0.0f64;
    for seed in 0..6 {
        for preset in ["mpc3", "mpc1"] {
            for (u_max, du_max) in [("5", "1"), ("3", "0.5")] {
                let (s, constraints) = study_scene(seed, preset, u_max, du_max);
                let gains = study_gains(&s, preset);
                let mut lp = qp_loop(&s);
                let mut failures = Vec::new();
                run(&s, &mut lp, |lp| {
                    let r = lp.law().last_report();
                    for a in 0..2 {
                        if !r.solved[a] {
                            continue;
                        }
                        let z0 = r.unconstrained[a];
                        let qp = axis_problem(&gains, &z0, r.u_prev[a], &constraints, a);
                        let sol = solve(&qp, &z0, 1e-6, 40);
                        let v = kkt::kkt_violation(&qp, &z0, &sol);
                        if sol.status != QpStatus::Optimal || v > 1.0 {
                            failures.push(format!("{:?}, KKT {v:.2}", sol.status));
                        }
                        match reference::reference_optimum(&qp) {
                            Some(z_ref) => {
                                let d = reference::disagreement(&sol.z, &z_ref);
                                worst = worst.max(d);
                                if d > 1.0 {
                                    failures.push(format!("{d:.2}x the tolerance from Clarabel"));
                                }
                            }
                            None => failures.push("Clarabel does not solve it".into()),
                        }
                        checked += 1;
                        // Rows alternate Δu_j, u_j: an even row's multiplier is a Δu limit's.
                        with_du_bound += usize::from(sol.y.iter().step_by(2).any(|y| *y != 0.0));
                    }
                    false
                });
                assert!(
                    failures.is_empty(),
                    "seed {seed} {preset} ±{u_max}°: {failures:?}"
                );
            }
        }
    }
    eprintln!("{checked} loop QPs: worst disagreement with Clarabel {worst:.3e} of the tolerance");
    assert!(checked > 1000, "only {checked} QPs were met");
    assert!(
        with_du_bound > 100,
        "a Δu limit bound in only {with_du_bound} QPs"
    );
}

/// The study's problems as the M4 re-solves them (`firmware/src/bin/tick_bench_qp_study.rs`):
/// the 24 runs above (run r: seed r / 4, MPC3 then MPC1, ±5°/1° then ±3°/0.5°), every axis QP
/// the law solved. Little-endian words: "BPQP", the record count, the two limit sets' u_max
/// and Δu_max (rad, f32 bits), the FNV-1a digest of every solution's moves (two words, low
/// first), then per QP: run << 24 | axis << 16 | tick, u(k−1), the unconstrained optimum's five
/// moves, and the active-set changes the host's solve made.
fn study_qps() -> Vec<u8> {
    let mut words: Vec<u32> = Vec::new();
    let mut limits = Vec::new();
    let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
    let mut fnv = |w: u32| {
        for b in w.to_le_bytes() {
            digest = (digest ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for seed in 0..6u32 {
        for (p, preset) in ["mpc3", "mpc1"].into_iter().enumerate() {
            for (l, (u_max, du_max)) in [("5", "1"), ("3", "0.5")].into_iter().enumerate() {
                let run_index = seed * 4 + 2 * p as u32 + l as u32;
                let (s, constraints) = study_scene(seed, preset, u_max, du_max);
                if run_index < 2 {
                    limits.push([
                        constraints.u_max[0].to_bits(),
                        constraints.du_max[0].to_bits(),
                    ]);
                }
                let gains = study_gains(&s, preset);
                let mut lp = qp_loop(&s);
                let mut tick = 0u32;
                run(&s, &mut lp, |lp| {
                    let r = lp.law().last_report();
                    for a in 0..2 {
                        if r.solved[a] {
                            let z0 = r.unconstrained[a];
                            let qp = axis_problem(&gains, &z0, r.u_prev[a], &constraints, a);
                            let sol = solve(&qp, &z0, LIMIT_TOLERANCE_RAD, MAX_QP_STEPS);
                            sol.z.iter().take(5).for_each(|z| fnv(z.to_bits()));
                            words.push(run_index << 24 | (a as u32) << 16 | tick);
                            words.push(r.u_prev[a].to_bits());
                            words.extend(z0.iter().take(5).map(|z| z.to_bits()));
                            words.push(sol.steps);
                        }
                    }
                    tick += 1;
                    false
                });
            }
        }
    }
    let mut head = vec![u32::from_le_bytes(*b"BPQP"), (words.len() / 8) as u32];
    head.extend(limits.iter().flatten());
    head.extend([digest as u32, (digest >> 32) as u32]);
    head.iter()
        .chain(words.iter())
        .flat_map(|w| w.to_le_bytes())
        .collect()
}

#[test]
fn the_m4_benchs_study_problems_are_what_the_loop_poses() {
    // The committed file is what today's loop poses on the study's runs: a change of physics
    // or law that moves them fails here. BALLPLATE_WRITE_STUDY_QPS=1 writes it anew.
    let path = repo_path("firmware/src/bin/tick_bench_qp_study/problems.bin");
    let bytes = study_qps();
    if std::env::var_os("BALLPLATE_WRITE_STUDY_QPS").is_some() {
        std::fs::write(&path, &bytes).unwrap();
    }
    let committed = std::fs::read(&path).unwrap();
    assert!(
        committed == bytes,
        "{}: not what the loop poses today ({} bytes against {}); write it anew with BALLPLATE_WRITE_STUDY_QPS=1",
        path.display(),
        committed.len(),
        bytes.len()
    );
}

/// Why the constrained MPC falls behind the projection on the adopted rig (Figure 5 at ±5°,
/// seeds 0-3: 1.5-2.4× the ISE) and not on the rig before: the slow read noise, through
/// certainty equivalence. Planning with its limits, the QP front-loads its correction where the
/// plan saturates (a move held back now cannot be made up later, beyond the bound), so its first
/// move jumps to the bound, and an estimate that wanders across the set-point swings the arm
/// from one limit to the other; the projection plans as if unbounded, spreads the correction
/// over its moves as the move penalty asks, and clips. On the ideal lab without that noise the
/// two run alike; with it, and nothing else changed, the QP's arm goes from limit to limit many
/// times more often and its ISE is the worse.
#[test]
fn the_slow_read_noise_swings_the_constrained_mpc_from_limit_to_limit() {
    let run_with = |solver: &str, noise: f64| {
        let mut sets = load_plant_file(&repo_path("scenes/labs/ideal_lab.toml")).unwrap();
        for s in [
            format!("controller.solver=\"{solver}\""),
            "constraints.u_max_deg=5".into(),
            format!("plant.panel.slow_noise_counts={noise}"),
            "plant.panel.slow_noise_time_s=0.041".into(),
        ] {
            sets.push(parse(&s).unwrap());
        }
        let scene = load_scene(&repo_path("scenes/paper/fig05_mpc3.toml"), &sets).unwrap();
        let r = ballplate_lab::runner::run(&scene, Some(0)).unwrap();
        let limit = 5f64.to_radians() - 1e-4;
        let flips: usize = (0..2)
            .map(|a| {
                r.trace
                    .windows(2)
                    .filter(|w| {
                        let (u0, u1) = (w[0].u_cmd[a], w[1].u_cmd[a]);
                        u0.abs() >= limit && u1.abs() >= limit && u0 * u1 < 0.0
                    })
                    .count()
            })
            .sum();
        (r.metrics.ise.x + r.metrics.ise.y, flips)
    };
    let (explicit_clean, flips_explicit_clean) = run_with("explicit", 0.0);
    let (qp_clean, flips_qp_clean) = run_with("qp", 0.0);
    // Without the noise: the same run within a per cent, neither swinging.
    assert!(
        (qp_clean / explicit_clean - 1.0).abs() < 0.01,
        "QP {qp_clean} against {explicit_clean}"
    );
    assert_eq!((flips_explicit_clean, flips_qp_clean), (0, 0));
    // The adopted rig's slow noise (18.5 counts at 41 ms): the QP swings limit to limit at
    // least ten times as often, and its ISE is a third worse or more.
    let (explicit_noisy, flips_explicit) = run_with("explicit", 18.5);
    let (qp_noisy, flips_qp) = run_with("qp", 18.5);
    assert!(
        flips_qp >= 10 * flips_explicit.max(1),
        "limit-to-limit swings: QP {flips_qp}, projection {flips_explicit}"
    );
    assert!(
        qp_noisy > 1.3 * explicit_noisy,
        "ISE: QP {qp_noisy}, projection {explicit_noisy}"
    );
}

#[test]
fn one_scene_key_runs_an_mpc_preset_with_the_qp_solver() {
    let s = scene(&["constraints.u_max_deg=5", "controller.solver=qp"]);
    let r = ballplate_lab::run(&s, None).unwrap();
    assert_eq!(r.controller, "mpc3_qp");
    // The same loop as the law run by hand, period for period.
    let (by_hand, _, _) = run_qp(&scene(&["constraints.u_max_deg=5"]));
    assert_eq!(r.trace.len(), by_hand.len());
    assert!(
        r.trace
            .iter()
            .zip(&by_hand)
            .all(|(row, (compare, _))| row.compare == *compare)
    );
    // And the explicit solver is the preset as it always ran.
    let explicit = ballplate_lab::run(&scene(&["controller.solver=explicit"]), None).unwrap();
    let preset = ballplate_lab::run(&scene(&[]), None).unwrap();
    assert_eq!(explicit.controller, "mpc3");
    assert_eq!(explicit.trace.len(), preset.trace.len());
    assert!(
        explicit
            .trace
            .iter()
            .zip(&preset.trace)
            .all(|(a, b)| a.compare == b.compare)
    );
}

#[test]
fn the_solver_key_is_refused_where_it_cannot_apply() {
    let refused = |sets: &[&str], says: &str| {
        let sets: Vec<_> = sets.iter().map(|s| parse(s).unwrap()).collect();
        let path = repo_path("scenes/paper/fig05_mpc3.toml");
        let e = load_scene(&path, &sets).map(|_| ()).unwrap_err().0;
        assert!(e.contains(says), "{e}");
    };
    refused(
        &["controller.solver=exact"],
        "controller.solver must be \"explicit\" or \"qp\"",
    );
    refused(
        &["controller.preset=lqr2", "controller.solver=qp"],
        "controller.solver does not apply to preset \"lqr2\"",
    );
    refused(
        &["controller.solver=qp", "controller.law=literal"],
        "leave controller.law unset",
    );
    // Under PIL the constrained MPC flies in its own image, beside the presets' one: a
    // missing image is named, with the command that builds it.
    let s = scene(&["controller.solver=qp"]);
    let elf = std::path::Path::new("/no-such-folder/pil");
    let e = PresetController::start(&s, &Backend::Pil { elf })
        .err()
        .unwrap();
    assert!(
        e.contains("/no-such-folder/pil_qp") && e.contains("--bin pil_qp"),
        "{e}"
    );
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil and pil_qp images; .ci/run runs it"]
fn run_pil_flies_the_constrained_mpc_as_the_host_runs_it() {
    // What `ballplate run --pil` does with `controller.solver = "qp"`: the runner starts the
    // pil_qp image beside the presets' image, and the run equals the host's, bit for bit.
    let mut s = scene(&[
        "constraints.u_max_deg=5",
        "constraints.du_max_deg=1",
        "controller.solver=qp",
    ]);
    s.duration_s = 12.0;
    let elf = pil_qp_elf().with_file_name("pil");
    let sil = ballplate_lab::run_with(&s, Some(1), Backend::Sil, Default::default()).unwrap();
    let pil = ballplate_lab::run_with(&s, Some(1), Backend::Pil { elf: &elf }, Default::default())
        .unwrap();
    assert_eq!(sil.controller, pil.controller);
    assert_eq!(sil.trace.len(), pil.trace.len());
    for (a, b) in sil.trace.iter().zip(&pil.trace) {
        assert_eq!(a.compare, b.compare, "t = {}", a.t);
    }
    assert_eq!(sil.metrics, pil.metrics);
}

/// The firmware's `pil_qp` image: `BALLPLATE_PIL_QP_ELF`, else the firmware's own target folder.
fn pil_qp_elf() -> std::path::PathBuf {
    std::env::var_os("BALLPLATE_PIL_QP_ELF").map_or_else(
        || repo_path("firmware/target/thumbv7em-none-eabihf/release/pil_qp"),
        std::path::PathBuf::from,
    )
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil_qp image; .ci/run runs it"]
fn pil_equals_sil_for_the_constrained_mpc_under_tight_limits() {
    // Figure 5's first 20 s at ±5° and 1° per period (a QP in most periods of each swing), a
    // dead panel axis from 8 s to 10 s, and a controller reset at 14 s.
    let mut s = scene(&[
        "constraints.u_max_deg=5",
        "constraints.du_max_deg=1",
        "controller.solver=qp",
    ]);
    let faults = "[[faults]]\nkind = \"panel_dead_axis\"\nt_s = 8.0\nduration_s = 2.0\naxis = \"y\"\n\
                  [[faults]]\nkind = \"controller_reset\"\nt_s = 14.0\n";
    let extra: Scene = toml_scene_with_faults(faults);
    s.faults = extra.faults;
    s.duration_s = 20.0;
    let p = Preset::from_name(&s.controller.preset).unwrap();
    let gains = constrained_mpc(&design(p, &design_options(&s)).unwrap()).unwrap();
    let mut sil_loop = qp_loop(&s);
    let mut solved = 0;
    let sil_ticks = run(&s, &mut sil_loop, |lp| {
        let r = lp.law().last_report();
        solved += usize::from(r.solved[0] || r.solved[1]);
        false
    });
    assert!(solved > 20, "only {solved} periods solved a QP");
    let config = plan(&s).unwrap().loop_config;
    let mut image = PilLoop::start_with(
        &pil_qp_elf(),
        &config,
        vec![('G', gains.to_words().to_vec())],
    )
    .unwrap();
    let sil =
        ballplate_lab::drive(&mut Twin::new(&s, None).unwrap(), &mut qp_loop(&s), None).unwrap();
    let pil = ballplate_lab::drive(&mut Twin::new(&s, None).unwrap(), &mut image, None).unwrap();
    assert_eq!(sil.trace.len(), sil_ticks.len());
    assert_eq!(sil.end, pil.end);
    assert_eq!(sil.trace.len(), pil.trace.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (a, b) in sil.trace.iter().zip(&pil.trace) {
        let t = a.t;
        assert_eq!(a.compare, b.compare, "t = {t}");
        assert_eq!(bits(&a.u_cmd), bits(&b.u_cmd), "t = {t}");
        assert_eq!(bits(&a.kalman), bits(&b.kalman), "t = {t}");
        assert_eq!(a.flags, b.flags, "t = {t}");
    }
    assert_eq!(sil.metrics, pil.metrics);
}

/// The faults of a scene written as TOML (the same parser as a scene file's).
fn toml_scene_with_faults(faults: &str) -> Scene {
    let dir = ballplate_tests::scratch("ballplate-qp-pil");
    let path = dir.join("faults.toml");
    std::fs::write(&path, format!("[controller]\npreset = \"mpc3\"\n{faults}")).unwrap();
    Scene::load(&path).unwrap()
}
