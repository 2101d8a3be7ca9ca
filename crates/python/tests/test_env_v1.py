"""ballplate/BallPlate-v1: the return ranks LQR2 above doing nothing above throwing the ball
off; check_env; the fall penalty; the draw in info; a policy file flies through `run`."""

import json

import numpy as np
import pytest
import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import ballplate
from conftest import SCENES

ID = ballplate.ENV_V1_ID
LQR2 = SCENES / "paper" / "fig11_lqr2.toml"
# Starting at rest, so that a level plate keeps the ball and zero action is a fair baseline.
AT_REST = dict(duration_s=10.0, start_speed_mm_s=0.0)


def make(**kw):
    return gym.make(ID, scene=str(LQR2), **kw).unwrapped


def lqr2_actions(env, seed):
    """LQR2's actions on the episode of `seed`: ballplate.PresetController through a Twin of
    the episode's scene, as fractions of u_max."""
    _, info = env.reset(seed=seed)
    scene = env.episode_scene()
    twin = ballplate.Twin(scene, seed=info["seed"])
    ctl = ballplate.PresetController(scene)
    actions = []
    while not twin.is_done():
        p = twin.period()
        compare, record = ctl.tick(p["raw"], p["setpoint"])
        actions.append(np.asarray(record.u) / np.asarray(env.u_max))
        twin.step(compare=compare, record=record)
    return actions


def episode_return(env, seed, policy):
    obs, _ = env.reset(seed=seed)
    total, k = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs, k))
        total += r
        k += 1
        if term or trunc:
            return total, term, info


def test_the_return_ranks_lqr2_above_zero_above_random_and_full_tilt():
    env = make(**AT_REST)
    for seed in range(3):
        lqr2 = lqr2_actions(env, seed)
        r_lqr2, t_lqr2, _ = episode_return(env, seed, lambda o, k: lqr2[min(k, len(lqr2) - 1)])
        r_zero, t_zero, _ = episode_return(env, seed, lambda o, k: np.zeros(2))
        rng = np.random.default_rng(seed)
        r_rand, _, _ = episode_return(env, seed, lambda o, k: rng.uniform(-1, 1, 2))
        r_tilt, t_tilt, info = episode_return(env, seed, lambda o, k: np.ones(2))
        assert not t_lqr2 and not t_zero and t_tilt
        assert info["end"] == "ball_left_plate"
        assert r_lqr2 > r_zero > max(r_rand, r_tilt), (seed, r_lqr2, r_zero, r_rand, r_tilt)


def test_check_env_and_the_spaces():
    env = make(duration_s=2.0)
    check_env(env, skip_render_check=True)
    full = make(duration_s=2.0, observe=("raw", "truth"))
    check_env(full, skip_render_check=True)
    obs, _ = full.reset(seed=5)
    assert len(obs) == len(full.observation_names) == 10 + 2 * 50 + 8
    assert full.observation_names[-8:-6] == ["x_true_m", "y_true_m"]
    assert abs(obs[-8] - full.truth()["ball_plate_pos"][0]) < 1e-6
    assert env.action_space.shape == (2,) and env.action_space.high.tolist() == [1.0, 1.0]
    assert env.observation_names[:2] == ["x_hat", "vx_hat"] and len(env.observation_names) == 10


def test_losing_the_ball_ends_with_the_penalty_and_reset_reports_the_draw():
    env = make(fall_penalty=7.5)
    obs, info = env.reset(seed=11)
    assert set(info) >= {"seed", "ball_mm", "velocity_mm_s", "setpoints", "randomized"}
    truth = env.truth()
    assert abs(truth["ball_plate_pos"][0] * 1e3 - info["ball_mm"][0]) < 0.5
    rewards = []
    while True:
        obs, r, term, trunc, _ = env.step(np.array([1.0, -1.0]))
        rewards.append(r)
        if term or trunc:
            break
    assert term and rewards[-1] == -7.5 and all(0.0 <= r <= 1.0 for r in rewards[:-1])
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=11)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="only plant"):
        make(randomize={"controller.psi": (0.0, 1.0)})


def test_the_rust_evaluation_is_the_python_loop(tmp_path):
    """`evaluate` flies a policy file by the policy law; stepping the env with the same
    linear map in NumPy (f64, so not bit for bit) gives the same return to a small tolerance."""
    env = make(duration_s=5.0)
    w = np.zeros((2, 10))
    w[0, 4], w[0, 1], w[1, 5], w[1, 3] = -0.6, -0.9, -0.6, -0.9
    policy = {"format": "ballplate-policy", "version": 1, "observation": env.observation_names,
              "layers": [{"weights": w.tolist(), "bias": [0, 0], "activation": "linear"}]}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(policy))
    returns, done = env.evaluate([str(path)], [3, 4])
    for j, seed in enumerate([3, 4]):
        r, term, _ = episode_return(env, seed, lambda o, k: w @ o.astype(np.float64))
        assert done[0, j] == (not term)
        assert abs(returns[0, j] - r) < 1e-3 * max(1.0, abs(r)), (returns[0, j], r)
    # The same file runs as a scene's controller.
    run = ballplate.run(LQR2, set={"controller.policy": str(path), "duration_s": 5.0})
    assert run.metrics["controller"] == "policy_p"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**policy, "layers": [{"weights": [[1.0]], "bias": [0], "activation": "linear"}]}))
    with pytest.raises(ValueError, match=r"bad.json: layers\[0\]"):
        ballplate.run(LQR2, set={"controller.policy": str(bad)})


def test_the_readme_example_runs_as_printed():
    env = gym.make("ballplate/BallPlate-v1", scene=str(SCENES / "paper" / "fig05_mpc3.toml"),
                   randomize={"plant.servo.lag_s[0]": (0.0, 0.08)})
    obs, info = env.reset(seed=0)
    assert 0.0 <= info["randomized"]["plant.servo.lag_s[0]"] <= 0.08
    obs, reward, terminated, truncated, info = env.step([0.2, -0.1])
    assert obs.shape == (10,) and 0.0 <= reward <= 1.0


def test_v0_is_retired_in_one_line_naming_v1_and_the_twin():
    for make in (lambda: gym.make("ballplate/BallPlate-v0", scene=str(LQR2)),
                 lambda: gym.make_vec("ballplate/BallPlate-v0", num_envs=2, scene=str(LQR2))):
        with pytest.raises(gym.error.DeprecatedEnv) as e:
            make()
        message = str(e.value)
        assert "\n" not in message
        assert "ballplate/BallPlate-v1" in message and "ballplate.Twin" in message


@pytest.mark.parametrize(
    "randomize, word",
    [
        ({"plant.ball.mas_kg": (0.1, 0.2)}, "mas_kg"),
        ({"controller.lambda": (0.1, 0.2)}, "controller.lambda"),
        ({"plant.ball.mass_kg": (0.1, -1.0)}, "plant.ball.mass_kg"),
        ({"plant.ball.mass_kg": (-1.0, 0.1)}, "plant.ball.mass_kg"),
        ({"plant.ball.mass_kg": (0.1,)}, "plant.ball.mass_kg"),
        ({"plant.ball.mass_kg": (0.1, float("nan"))}, "plant.ball.mass_kg"),
        ({"plant.servo.lag_s[0]": (0.01, 2.0)}, "lag_s"),
    ],
)
def test_randomisation_is_checked_at_construction(randomize, word):
    with pytest.raises(ValueError) as e:
        make(randomize=randomize)
    assert word in str(e.value) and "\n" not in str(e.value)


def test_rerun_render_records_the_episode(tmp_path):
    env = make(duration_s=0.5, render_mode="rerun", rrd_dir=tmp_path)
    env.reset(seed=0)
    trunc = False
    while not trunc:
        *_, trunc, info = env.step(np.zeros(2))
    assert info["rrd"].endswith("_ep1.rrd")
    assert (tmp_path / "ballplate_v1_ep1.rrd").stat().st_size > 1000
    assert not list(tmp_path.glob("*.partial"))
