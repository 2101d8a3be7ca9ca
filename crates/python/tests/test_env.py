"""ballplate/BallPlate-v0: spaces, reward, episode ends, randomisation, check_env."""

import numpy as np
import pytest
import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import ballplate
from conftest import MPC3, SHORT

ID = ballplate.ENV_ID


def make(**kw):
    kw.setdefault("set", SHORT)
    return gym.make(ID, scene=str(MPC3), **kw)


def rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(np.append(obs, r))
        if term or trunc:
            break
    return np.array(out[1:]), info


ACTIONS = [np.array([0.02 * np.sin(k / 5), 0.01], np.float32) for k in range(40)]


def test_check_env_passes():
    env = make()
    check_env(env.unwrapped, skip_render_check=True)
    check_env(make(observe=("raw", "truth")).unwrapped, skip_render_check=True)


def test_spaces_follow_the_scene():
    env = make()
    u = np.radians(20)
    assert env.action_space.shape == (2,)
    assert env.action_space.high[0] <= u and env.action_space.high[0] == pytest.approx(u)
    env2 = make(set={**SHORT, "constraints.u_max_deg": 10})
    assert env2.action_space.high[0] == pytest.approx(np.radians(10))
    assert env.observation_space.shape == (6,)
    assert make(observe=("raw",)).observation_space.shape == (106,)
    assert make(observe=("truth",)).observation_space.shape == (14,)
    assert len(make(observe=("raw", "truth")).unwrapped.observation_names) == 114


def test_same_seed_same_episode_other_seed_other():
    env = make()
    a, info = rollout(env, 1, ACTIONS)
    b, _ = rollout(env, 1, ACTIONS)
    c, _ = rollout(env, 2, ACTIONS)
    assert info["seed"] == 1
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reward_is_documented_default_and_replaceable():
    env = make(action_penalty=0.5)
    obs, _ = env.reset(seed=0)
    obs, r, *_ , info = env.step(np.array([0.01, -0.02], np.float32))
    e, du = info["error"], info["delta_u"]
    assert r == pytest.approx(-(e @ e) - 0.5 * (du @ du), rel=1e-12)
    np.testing.assert_allclose(du, [0.01, -0.02], rtol=1e-6)
    np.testing.assert_allclose(obs[4:6], [0.01, -0.02], rtol=1e-6)
    env = make(reward_fn=lambda o, a, i: 7.0 + a[0])
    env.reset(seed=0)
    _, r, *_ = env.step(np.array([0.01, 0.0], np.float32))
    assert r == pytest.approx(7.01, rel=1e-6)


def test_actions_clip_or_refuse_and_nan_is_refused():
    env = make()
    env.reset(seed=0)
    obs, *_ = env.step(np.array([5.0, -5.0]))
    assert obs[4] == pytest.approx(np.radians(20)) and obs[5] == pytest.approx(-np.radians(20))
    with pytest.raises(ValueError):
        env.step(np.array([np.nan, 0.0]))
    strict = make(clip=False)
    strict.reset(seed=0)
    with pytest.raises(ValueError, match="u_max"):
        strict.step(np.array([0.5, 0.0]))
    strict.step(strict.action_space.high)


def test_step_before_any_reset_is_refused():
    # The unwrapped environment has no order-enforcing wrapper: it refuses by itself.
    env = make().unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))


def test_truncated_at_duration_terminated_off_the_plate():
    env = make()
    env.reset(seed=0)
    n, trunc = 0, False
    while not trunc:
        _, _, term, trunc, info = env.step(np.zeros(2, np.float32))
        assert not term
        n += 1
    assert n == 40 and info["end"] == "completed"
    env = make(set={"duration_s": 30})
    env.reset(seed=0)
    term = False
    while not term:
        _, _, term, trunc, info = env.step(env.action_space.high)
        assert not trunc
    assert info["end"] == "ball_left_plate"
    with pytest.raises(RuntimeError):
        env.unwrapped.step(np.zeros(2))


def test_reset_options_set_changes_the_episode():
    env = make()
    a, _ = rollout(env, 1, ACTIONS)
    env.reset(seed=1, options={"set": {"plant.ball.mass_kg": 0.3}})
    b = []
    for act in ACTIONS:
        obs, r, *_ = env.step(act)
        b.append(np.append(obs, r))
    assert not np.array_equal(a, np.array(b))
    with pytest.raises(ValueError, match="mas_kg"):
        env.reset(seed=1, options={"set": {"plant.ball.mas_kg": 0.3}})
    with pytest.raises(ValueError, match="option"):
        env.reset(seed=1, options={"sett": {}})
    # The next plain reset is the scene again.
    c, _ = rollout(env, 1, ACTIONS)
    np.testing.assert_array_equal(a, c)


RANDOMIZED = {
    "plant.ball.rolling_resistance": (0.0005, 0.005),
    "plant.ball.mass_kg": (0.05, 0.2),
    "plant.servo.lag_s": (0.02, 0.12),
    "plant.servo.deadband_us": (0, 20),
}


def test_randomisation_draws_from_the_seeded_generator():
    env = make(randomize=RANDOMIZED)
    _, i1 = env.reset(seed=3)
    _, i2 = env.reset(seed=3)
    _, i3 = env.reset()
    assert i1["randomized"] == i2["randomized"] != i3["randomized"]
    for key, (lo, hi) in RANDOMIZED.items():
        v = i1["randomized"][key]
        assert lo <= v <= hi
    assert isinstance(i1["randomized"]["plant.servo.deadband_us"], int)


@pytest.mark.parametrize("key", sorted(RANDOMIZED))
def test_each_randomised_key_changes_the_trajectory(key):
    lo, hi = RANDOMIZED[key]
    # A degenerate range pins the key: episodes at each end, same seed, other keys fixed.
    ends = []
    for v in (lo, hi):
        env = make(randomize={key: (v, v)})
        traj, info = rollout(env, 4, ACTIONS)
        assert info["randomized"] == {key: v}
        ends.append(traj)
    assert not np.array_equal(ends[0], ends[1]), key


@pytest.mark.parametrize(
    "randomize, word",
    [
        ({"plant.ball.mas_kg": (0.1, 0.2)}, "mas_kg"),
        ({"controller.lambda": (0.1, 0.2)}, "controller.lambda"),
        ({"duration_s": (1, 2)}, "duration_s"),
        ({"plant.ball.mass_kg": (0.1, -1.0)}, "plant.ball.mass_kg"),
        ({"plant.ball.mass_kg": (-1.0, 0.1)}, "plant.ball.mass_kg"),
        ({"plant.ball.mass_kg": (0.1,)}, "plant.ball.mass_kg"),
        ({"plant.ball.mass_kg": (0.1, float("nan"))}, "plant.ball.mass_kg"),
        ({"plant.servo.lag_s": (0.01, 2.0)}, "lag_s"),
        ({"plant.ball.viscous_rolling_s": (-1.0, 1.0)}, "viscous_rolling_s"),
    ],
)
def test_randomisation_is_checked_at_construction(randomize, word):
    with pytest.raises(ValueError) as e:
        make(randomize=randomize)
    assert word in str(e.value)


def test_rerun_render_records_the_episode(tmp_path):
    env = make(render_mode="rerun", rrd_dir=tmp_path)
    env.reset(seed=0)
    trunc = False
    while not trunc:
        *_, trunc, info = env.step(np.zeros(2, np.float32))
    path = info["rrd"]
    assert path.endswith("_seed0_ep1.rrd")
    assert (tmp_path / path.split("/")[-1]).stat().st_size > 1000
    assert not list(tmp_path.glob("*.partial"))


def test_env_episode_matches_the_twin_driven_alike():
    env = make()
    env.reset(seed=6)
    twin = ballplate.Twin(MPC3, seed=6, set=SHORT)
    for a in ACTIONS[:20]:
        obs, *_ = env.step(a)
        measured, _ = twin.step(angles=[float(a[0]), float(a[1])])
        np.testing.assert_array_equal(obs[:2], measured["filtered"].astype(np.float32))
    np.testing.assert_array_equal(env.unwrapped.result().table()["t_s"], twin.result().table()["t_s"])
