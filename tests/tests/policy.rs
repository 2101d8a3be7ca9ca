//! A learned policy in every place a preset runs: a scene names its file, `run` flies it as
//! the law in the preset's loop, and the firmware's `pil_policy` image flies the same weights
//! bit for bit, through a dead panel axis and a controller reset.

use ballplate_control::ControlLoop;
use ballplate_control::controllers::policy::{Activation, Mlp, OBSERVATION_LEN, PolicyLaw};
use ballplate_lab::controller::{PresetController, plan};
use ballplate_lab::overrides::{load_scene, parse};
use ballplate_lab::pil::PilLoop;
use ballplate_lab::policy_file::load_policy;
use ballplate_lab::{Backend, End, Scene, Twin};
use ballplate_tests::repo_path;

const SCENE: &str = "scenes/policies/fig05_ars_linear.toml";

fn scene(sets: &[&str]) -> Scene {
    let o: Vec<_> = sets.iter().map(|s| parse(s).unwrap()).collect();
    load_scene(&repo_path(SCENE), &o).unwrap()
}

#[test]
fn the_committed_policy_flies_figure_5_better_than_mpc3_on_the_same_rig() {
    let s = scene(&[]);
    assert_eq!(plan(&s).unwrap().controller_name, "policy_ars_linear");
    let policy = ballplate_lab::run(&s, None).unwrap();
    let mpc3 = ballplate_lab::run(
        &load_scene(&repo_path("scenes/paper/fig05_mpc3.toml"), &[]).unwrap(),
        None,
    )
    .unwrap();
    assert_eq!(policy.end, End::Completed);
    let ise = |r: &ballplate_lab::RunResult| r.metrics.ise.x + r.metrics.ise.y;
    assert!(
        ise(&policy) < ise(&mpc3),
        "policy {} against MPC3 {}",
        ise(&policy),
        ise(&mpc3)
    );
}

#[test]
fn a_bad_policy_file_is_refused_with_one_line_naming_it() {
    let dir = ballplate_tests::scratch("ballplate-policy");
    let bad = dir.join("nan.json");
    let text = std::fs::read_to_string(repo_path("scenes/policies/ars_linear.json")).unwrap();
    // 1e39 is no f32.
    let broken = text.replacen("\"bias\": [", "\"bias\": [1e39, ", 1);
    std::fs::write(&bad, broken).unwrap();
    for (file, key) in [
        (bad.display().to_string(), "layers[0]"),
        ("no-such.json".to_string(), "cannot read"),
    ] {
        let s = scene(&[&format!("controller.policy=\"{file}\"")]);
        let e = plan(&s).err().unwrap();
        assert!(e.starts_with("controller.policy: "), "{e}");
        assert!(e.contains(key) && !e.contains('\n'), "{e}");
    }
    let e = load_scene(
        &repo_path(SCENE),
        &[parse("controller.solver=\"qp\"").unwrap()],
    )
    .err()
    .unwrap();
    assert!(
        e.0.contains("does not go with controller.solver"),
        "{}",
        e.0
    );
}

#[test]
fn a_policy_path_is_from_the_scene_file_or_from_the_working_directory_when_set() {
    let s = scene(&[]);
    let from_file = std::path::PathBuf::from(s.controller.policy.unwrap());
    assert_eq!(
        from_file.canonicalize().unwrap(),
        repo_path("scenes/policies/ars_linear.json")
            .canonicalize()
            .unwrap()
    );
    let s = scene(&["controller.policy=\"some/p.json\""]);
    assert_eq!(
        std::path::PathBuf::from(s.controller.policy.unwrap()),
        std::env::current_dir().unwrap().join("some/p.json")
    );
}

/// The committed linear policy through a tanh layer: hidden = tanh(0.1 · W obs), output =
/// 10 · hidden, so it flies much as the linear law does while every tick calls `libm::tanhf`.
fn tanh_network() -> Mlp {
    let linear = load_policy(&repo_path("scenes/policies/ars_linear.json")).unwrap();
    let mut unit = [[0.0f32; OBSERVATION_LEN]; 2];
    for (n, row) in unit.iter_mut().enumerate() {
        for (c, w) in row.iter_mut().enumerate() {
            let mut obs = [0.0f32; OBSERVATION_LEN];
            obs[c] = 1.0;
            *w = linear.net.forward(&obs)[n];
        }
    }
    let mut net = Mlp::empty();
    net.push_layer(
        2,
        OBSERVATION_LEN,
        |r, c| 0.1 * unit[r][c],
        |_| 0.0,
        Activation::Tanh,
    )
    .unwrap();
    net.push_layer(
        2,
        2,
        |r, c| if r == c { 10.0 } else { 0.0 },
        |_| 0.0,
        Activation::Linear,
    )
    .unwrap();
    net.finish().unwrap()
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil_policy image; .ci/run runs it"]
fn pil_equals_sil_for_a_policy_through_a_dead_axis_and_a_reset() {
    // Figure 5's first 20 s with a dead panel axis from 8 s to 10 s and a controller reset at
    // 14 s, the policy file written for a tanh network.
    let dir = ballplate_tests::scratch("ballplate-policy-pil");
    let net = tanh_network();
    let faults = "[[faults]]\nkind = \"panel_dead_axis\"\nt_s = 8.0\nduration_s = 2.0\naxis = \"y\"\n\
                  [[faults]]\nkind = \"controller_reset\"\nt_s = 14.0\n";
    let text = std::fs::read_to_string(repo_path(SCENE)).unwrap();
    let path = dir.join("fig05_tanh.toml");
    std::fs::write(
        &path,
        text.replace(
            "ars_linear.json",
            &repo_path("scenes/policies/ars_linear.json")
                .display()
                .to_string(),
        ) + faults,
    )
    .unwrap();
    let mut s = Scene::load(&path).unwrap();
    s.duration_s = 20.0;
    let elf = assert_pil_equals_sil(&s, net);
    // And `--pil` on the committed scene goes through the same image (the weights from the
    // file, sent over the link): its first period answers.
    let elf_dir = elf.with_file_name("pil");
    let mut c = PresetController::start(&scene(&[]), &Backend::Pil { elf: &elf_dir }).unwrap();
    let _ = ballplate_control::Controller::tick(&mut c, &[], [0.0; 2]);
    assert!(ballplate_control::Controller::failure(&c).is_none());
}

/// The policy elf's path (`BALLPLATE_PIL_POLICY_ELF` or the firmware's release build).
fn policy_elf() -> std::path::PathBuf {
    std::env::var_os("BALLPLATE_PIL_POLICY_ELF").map_or_else(
        || repo_path("firmware/target/thumbv7em-none-eabihf/release/pil_policy"),
        std::path::PathBuf::from,
    )
}

/// Flies `net` as the law of scene `s` on the host and in the `pil_policy` image, and asserts
/// the two runs are the same bit for bit: compare values, commands, estimates, flags,
/// metrics. Returns the image's path.
fn assert_pil_equals_sil(s: &Scene, net: Mlp) -> std::path::PathBuf {
    let mut words = vec![0u32; ballplate_control::controllers::policy::POLICY_WORDS_MAX];
    let n = net.to_words(&mut words).unwrap();
    words.truncate(n);
    let settings = plan(s).unwrap().loop_config.settings();
    let mut sil_loop = ControlLoop::with_law(settings, PolicyLaw::new(net));
    let sil = ballplate_lab::drive(&mut Twin::new(s, None).unwrap(), &mut sil_loop, None).unwrap();
    let elf = policy_elf();
    let config = plan(s).unwrap().loop_config;
    let mut image = PilLoop::start_with(&elf, &config, vec![('G', words)]).unwrap();
    let pil = ballplate_lab::drive(&mut Twin::new(s, None).unwrap(), &mut image, None).unwrap();
    assert_eq!(sil.end, End::Completed);
    assert_eq!((sil.end, sil.trace.len()), (pil.end, pil.trace.len()));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (a, b) in sil.trace.iter().zip(&pil.trace) {
        let t = a.t;
        assert_eq!(a.compare, b.compare, "t = {t}");
        assert_eq!(bits(&a.u_cmd), bits(&b.u_cmd), "t = {t}");
        assert_eq!(bits(&a.kalman), bits(&b.kalman), "t = {t}");
        assert_eq!(a.flags, b.flags, "t = {t}");
    }
    assert_eq!(sil.metrics, pil.metrics);
    elf
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's pil_policy image; .ci/run runs it"]
fn pil_equals_sil_for_the_stable_baselines3_policies() {
    // Actors converted by ballplate.policy.from_sb3, each on its committed Figure 5 scene,
    // whole: PPO's mean (a linear output layer) and SAC's squashed mean (a tanh output layer,
    // which the ARS policies do not have).
    for name in ["sb3_ppo16", "sb3_sac16"] {
        let s = Scene::load(&repo_path(&format!("scenes/policies/fig05_{name}.toml"))).unwrap();
        let file = repo_path(&format!("scenes/policies/{name}.json"));
        assert_eq!(plan(&s).unwrap().controller_name, format!("policy_{name}"));
        assert_pil_equals_sil(&s, *load_policy(&file).unwrap().net);
    }
}
