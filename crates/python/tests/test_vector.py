"""The Rust-stepped vector env: make_vec returns it and it equals N single envs."""

import numpy as np
import pytest
import gymnasium as gym

import ballplate
from ballplate.vector import BallPlateVectorEnv
from conftest import MPC3

ID = ballplate.ENV_ID
# 0.5 s episodes: ten steps, so autoresets happen within the test.
KW = dict(scene=str(MPC3), set={"duration_s": 0.5})


def test_make_vec_returns_the_rust_vector_env():
    env = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", **KW)
    assert isinstance(env.unwrapped, BallPlateVectorEnv)
    obs, info = env.reset(seed=0)
    assert obs.shape == (3, 6) and obs.dtype == np.float32
    assert list(info["seed"]) == [0, 1, 2]
    assert env.observation_space.shape == (3, 6)


def actions(n, steps, seed=0):
    rng = np.random.default_rng(seed)
    u = np.radians(20)
    return rng.uniform(-u / 4, u / 4, size=(steps, n, 2)).astype(np.float32)


@pytest.mark.parametrize("randomize", [None, {"plant.ball.mass_kg": (0.05, 0.2), "plant.servo.lag_s": (0.02, 0.1)}])
def test_vector_equals_single_envs_step_for_step(randomize):
    n, steps = 3, 35
    vec = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", randomize=randomize, **KW)
    singles = [gym.make(ID, randomize=randomize, **KW) for _ in range(n)]
    acts = actions(n, steps)
    vobs, vinfo = vec.reset(seed=10)
    pending = [False] * n
    for i, e in enumerate(singles):
        o, info = e.reset(seed=10 + i)
        np.testing.assert_array_equal(vobs[i], o)
        if randomize:
            drawn = {k: v[i] for k, v in vinfo["randomized"].items() if not k.startswith("_")}
            assert info["randomized"] == drawn
    resets = 0
    for k in range(steps):
        vobs, vrew, vterm, vtrunc, _ = vec.step(acts[k])
        for i, e in enumerate(singles):
            if pending[i]:
                # Next-step autoreset: this step restarts env i and ignores its action.
                o, _ = e.reset()
                r, term, trunc = 0.0, False, False
                resets += 1
            else:
                o, r, term, trunc, _ = e.step(acts[k, i])
            np.testing.assert_array_equal(vobs[i], o, err_msg=f"step {k} env {i}")
            assert vrew[i] == r and vterm[i] == term and vtrunc[i] == trunc
            pending[i] = term or trunc
    assert resets >= n * 2


def test_vector_refuses_bad_actions_without_stepping():
    vec = BallPlateVectorEnv(2, **KW)
    obs, _ = vec.reset(seed=0)
    bad = np.zeros((2, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="env 1"):
        vec.step(bad)
    with pytest.raises(ValueError):
        vec.step(np.zeros((3, 2)))
    # Nothing moved: the same first step as a fresh vector env.
    fresh = BallPlateVectorEnv(2, **KW)
    fresh.reset(seed=0)
    a = np.full((2, 2), 0.01)
    np.testing.assert_array_equal(vec.step(a)[0], fresh.step(a)[0])


def test_threads_do_not_change_results():
    a = BallPlateVectorEnv(4, num_threads=1, **KW)
    b = BallPlateVectorEnv(4, num_threads=2, **KW)
    a.reset(seed=5)
    b.reset(seed=5)
    for act in actions(4, 25, seed=1):
        ra, rb = a.step(act), b.step(act)
        for x, y in zip(ra[:4], rb[:4]):
            np.testing.assert_array_equal(x, y)


def test_actions_of_any_float_or_int_type_and_layout_step_alike():
    """The core reads float32 and float64 arrays in place (any strides); lists and integer
    arrays are converted first. Every form steps the same twins the same way."""
    a32 = actions(2, 12, seed=3)
    forms = {
        "float32": lambda a: a,
        "float64": lambda a: a.astype(np.float64),
        "strided": lambda a: np.asfortranarray(a.astype(np.float64)),
        "list": lambda a: a.tolist(),
    }
    runs = {}
    for name, form in forms.items():
        vec = BallPlateVectorEnv(2, **KW)
        vec.reset(seed=4)
        runs[name] = [vec.step(form(a))[:4] for a in a32]
    for name, run in runs.items():
        for k, (got, want) in enumerate(zip(run, runs["float32"])):
            for x, y in zip(got, want):
                np.testing.assert_array_equal(x, y, err_msg=f"{name}, step {k}")
    vec = BallPlateVectorEnv(2, **KW)
    vec.reset(seed=4)
    obs = vec.step(np.zeros((2, 2), np.int64))[0]
    fresh = BallPlateVectorEnv(2, **KW)
    fresh.reset(seed=4)
    np.testing.assert_array_equal(obs, fresh.step(np.zeros((2, 2), np.float32))[0])
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        vec.step(np.zeros((2, 3), np.float32))


def test_reward_fn_sees_what_the_single_env_gives_it_across_autoresets():
    seen = []

    def reward(obs, u, info):
        seen.append(float(info["error"][0]))
        return float(-np.abs(info["error"]).sum() - np.abs(info["delta_u"]).sum() + u[0])

    n, steps = 2, 25
    vec = BallPlateVectorEnv(n, reward_fn=reward, **KW)
    singles = [gym.make(ID, reward_fn=reward, **KW) for _ in range(n)]
    vec.reset(seed=7)
    for i, e in enumerate(singles):
        e.reset(seed=7 + i)
    pending = [False] * n
    restarts = 0
    for k, act in enumerate(actions(n, steps, seed=2)):
        _, vrew, vterm, vtrunc, _ = vec.step(act)
        for i, e in enumerate(singles):
            if pending[i]:
                e.reset()
                want, term, trunc = 0.0, False, False
                restarts += 1
            else:
                _, want, term, trunc, _ = e.step(act[i])
            assert vrew[i] == want, f"step {k} env {i}"
            pending[i] = term or trunc
    assert restarts >= n
    assert any(s != 0.0 for s in seen)


def test_an_ended_env_left_out_of_a_masked_reset_restarts_at_the_next_step():
    vec = BallPlateVectorEnv(2, **KW)
    vec.reset(seed=0)
    zero = np.zeros((2, 2), np.float32)
    while True:
        _, _, term, trunc, _ = vec.step(zero)
        if (term | trunc).all():
            break
    # Reset env 0 alone: env 1's episode is still over, so the next step restarts it.
    obs0, info = vec.reset(options={"reset_mask": np.array([True, False])})
    obs, rew, term, trunc, info = vec.step(zero)
    assert rew[1] == 0.0 and not term[1] and not trunc[1]
    assert info["_seed"][1] and not info["_seed"][0]
    assert rew[0] != 0.0
