"""ballplate.policy: policy files written from layers are checked by the Rust reader a scene
uses, fly as the committed file they were made from, and what the M4 cannot hold is refused
in one line with nothing written. Stable-Baselines3's actors convert to the same layers
(skipped where SB3 is not installed: it is not a dependency of CI)."""

import json

import numpy as np
import pytest

import ballplate
from ballplate.policy import LAYERS_MAX, OBSERVATION, WIDTH_MAX, policy_json, sb3_layers, write_policy
from conftest import MPC3, SCENES

SHORT = {"duration_s": 6.0}


def committed_layers(name):
    doc = json.loads((SCENES / "policies" / name).read_text())
    return [(l["weights"], l["bias"], l["activation"]) for l in doc["layers"]], doc["training"]


def ise(run):
    return run.metrics["ise"]["x"] + run.metrics["ise"]["y"]


def test_a_policy_written_from_the_committed_files_layers_flies_as_that_file(tmp_path):
    layers, training = committed_layers("ars_tanh16.json")
    path = write_policy(tmp_path / "copy.json", layers, training)
    original = ballplate.run(MPC3, seed=1, set={**SHORT, "controller.policy": str(SCENES / "policies" / "ars_tanh16.json")})
    copy = ballplate.run(MPC3, seed=1, set={**SHORT, "controller.policy": path})
    assert copy.end == "completed" and ise(copy) == ise(original)
    assert ise(copy) != ise(ballplate.run(MPC3, seed=1, set=SHORT))  # not MPC3 flying


def test_the_limits_are_the_policy_laws():
    assert OBSERVATION[:2] == ("x_hat", "vx_hat") and len(OBSERVATION) == 10
    wide = [(np.zeros((WIDTH_MAX, 10)), np.zeros(WIDTH_MAX), "tanh"), (np.zeros((2, WIDTH_MAX)), np.zeros(2), "linear")]
    json.loads(policy_json(wide))  # the widest it holds is accepted
    deep = [(np.zeros((4, 10)), np.zeros(4), "tanh")] + [(np.zeros((4, 4)), np.zeros(4), "tanh")] * (LAYERS_MAX - 2) + [(np.zeros((2, 4)), np.zeros(2), "linear")]
    json.loads(policy_json(deep))


@pytest.mark.parametrize("layers, says", [
    ([(np.zeros((WIDTH_MAX + 1, 10)), np.zeros(WIDTH_MAX + 1), "tanh"), (np.zeros((2, WIDTH_MAX + 1)), np.zeros(2), "linear")], "layers[0]"),
    ([(np.zeros((4, 10)), np.zeros(4), "tanh")] * LAYERS_MAX + [(np.zeros((2, 4)), np.zeros(2), "linear")], "layers"),
    ([(np.zeros((4, 10)), np.zeros(4), "relu"), (np.zeros((2, 4)), np.zeros(2), "linear")], "layers[0].activation"),
    ([(np.zeros((2, 9)), np.zeros(2), "linear")], "layers[0]"),
    ([(np.full((2, 10), np.inf), np.zeros(2), "linear")], "layers[0]"),
])
def test_what_the_m4_cannot_fly_is_refused_in_one_line_and_not_written(tmp_path, layers, says):
    path = tmp_path / "policy.json"
    with pytest.raises(ValueError) as e:
        write_policy(path, layers)
    message = str(e.value)
    assert says in message and "\n" not in message, message
    assert not path.exists() and not list(tmp_path.iterdir())


def forward(layers, obs):
    h = np.asarray(obs, dtype=np.float64)
    for w, b, act in layers:
        h = np.asarray(w) @ h + np.asarray(b)
        h = np.tanh(h) if act == "tanh" else h
    return np.clip(h, -1, 1)


@pytest.mark.parametrize("algo", ["SAC", "PPO", "TD3"])
def test_a_stable_baselines3_actor_converts_to_the_action_it_predicts(algo):
    sb3 = pytest.importorskip("stable_baselines3")
    torch = pytest.importorskip("torch")
    import gymnasium as gym

    env = gym.make(ballplate.ENV_ID, scene=str(MPC3), duration_s=1.0)
    kw = {"activation_fn": torch.nn.Tanh, "net_arch": [16]}
    model = getattr(sb3, algo)("MlpPolicy", env, policy_kwargs=kw, seed=3)
    with torch.no_grad():  # weights away from zero, so that a wrong layer shows
        for p in model.policy.parameters():
            p.uniform_(-0.5, 0.5)
    layers = sb3_layers(model)
    json.loads(policy_json(layers))
    obs = np.random.default_rng(0).normal(size=(20, 10)).astype(np.float32)
    for o in obs:
        predicted, _ = model.predict(o, deterministic=True)
        np.testing.assert_allclose(forward(layers, o), predicted, atol=1e-5)


def test_a_default_stable_baselines3_network_is_refused_before_training():
    sb3 = pytest.importorskip("stable_baselines3")
    import gymnasium as gym

    env = gym.make(ballplate.ENV_ID, scene=str(MPC3), duration_s=1.0)
    with pytest.raises(ValueError, match="ReLU") as e:
        sb3_layers(sb3.SAC("MlpPolicy", env))  # 256 x 256 ReLU
    assert "\n" not in str(e.value)
