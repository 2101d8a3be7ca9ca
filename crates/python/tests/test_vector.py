"""The Rust-stepped vector env of ballplate/BallPlate-v1: make_vec returns it, and each of its
sub-environments is a single env with the same seed and actions, autoresets included."""

import numpy as np
import pytest
import gymnasium as gym
from gymnasium.vector import AutoresetMode

import ballplate
from ballplate.vector import BallPlateVectorEnv
from conftest import MPC3

ID = ballplate.ENV_ID
# 0.5 s episodes: ten steps, so autoresets happen within the tests.
KW = dict(scene=str(MPC3), duration_s=0.5)
RANDOMIZE = {"plant.ball.mass_kg": (0.05, 0.2), "plant.servo.lag_s[0]": (0.0, 0.08)}


def make_vec(n, **kw):
    return gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **{**KW, **kw})


def actions(n, steps, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, size=(steps, n, 2)).astype(np.float32)


def row(infos, i):
    """Sub-environment i's info out of a vector env's batched one (the rows its masks mark)."""
    out = {}
    for k, v in infos.items():
        if not k.startswith("_") and infos[f"_{k}"][i]:
            out[k] = row(v, i) if isinstance(v, dict) else v[i]
    return out


def assert_same_info(got, want, where):
    assert sorted(got) == sorted(want), where
    for k, w in want.items():
        if isinstance(w, dict):
            assert_same_info(got[k], w, f"{where}, {k}")
        else:
            np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(w), err_msg=f"{where}, {k}")


def test_make_vec_returns_the_rust_vector_env():
    env = make_vec(3)
    assert isinstance(env.unwrapped, BallPlateVectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=0)
    assert obs.shape == (3, 10) and obs.dtype == np.float32
    assert info["draw_seed"].tolist() == [0, 1, 2] and info["_seed"].all()
    assert env.observation_space.shape == (3, 10) and env.action_space.shape == (3, 2)
    assert env.unwrapped.observation_names == gym.make(ID, **KW).unwrapped.observation_names


@pytest.mark.parametrize("randomize, observe", [(None, None), (RANDOMIZE, ("raw", "truth"))])
def test_sub_env_k_steps_as_a_single_env_with_its_seed_and_actions_across_autoresets(randomize, observe):
    """Sub-environment k of make_vec reset with seed S is gymnasium.make reset with S + k, given
    the same actions: observation, reward, flags and info at every step, across autoresets
    (where the single env is reset by hand, as next-step autoreset does)."""
    n, steps = 3, 50
    # 1 s episodes; env 0 tilts the plate fully, so it loses the ball within most of them.
    kw = dict(randomize=randomize, observe=observe, duration_s=1.0)
    vec = make_vec(n, num_threads=2, **kw)
    singles = [gym.make(ID, **{**KW, **kw}) for _ in range(n)]
    acts = actions(n, steps)
    acts[:, 0] = 1.0
    vobs, vinfo = vec.reset(seed=10)
    for k, e in enumerate(singles):
        o, info = e.reset(seed=10 + k)
        np.testing.assert_array_equal(vobs[k], o)
        assert_same_info(row(vinfo, k), info, f"reset, env {k}")
    pending = [False] * n
    resets, falls, timeouts = 0, 0, 0
    for t in range(steps):
        vobs, vrew, vterm, vtrunc, vinfo = vec.step(acts[t])
        for k, e in enumerate(singles):
            where = f"step {t}, env {k}"
            if pending[k]:
                # Next-step autoreset: this step starts env k's next episode, its action unused.
                o, info = e.reset()
                r, term, trunc = 0.0, False, False
                resets += 1
                assert info["randomized"] or not randomize
            else:
                o, r, term, trunc, info = e.step(acts[t, k])
            np.testing.assert_array_equal(vobs[k], o, err_msg=where)
            assert (vrew[k], vterm[k], vtrunc[k]) == (r, term, trunc), where
            assert_same_info(row(vinfo, k), info, where)
            pending[k] = term or trunc
            falls += term
            timeouts += trunc
    assert resets >= 2 * n
    assert falls >= 1 and timeouts >= 1  # both kinds of end are met


def test_draws_are_reproducible_from_the_seed_and_independent_across_sub_envs():
    def starts(seed, steps=25):
        vec = make_vec(3, randomize=RANDOMIZE)
        _, info = vec.reset(seed=seed)
        seen = [[row(info, k)["ball_mm"] for k in range(3)]]
        for a in actions(3, steps):
            _, _, _, _, info = vec.step(a)
            if "_ball_mm" in info:
                seen.append([row(info, k).get("ball_mm") for k in range(3)])
        return seen, info

    a, _ = starts(4)
    b, _ = starts(4)
    c, _ = starts(5)
    assert a == b and len(a) >= 3
    assert a != c
    # Within a batch the sub-environments draw different episodes (starts and plants).
    first = a[0]
    assert first[0] != first[1] != first[2] != first[0]
    vec = make_vec(2, randomize=RANDOMIZE)
    _, info = vec.reset(seed=9)
    drawn = info["randomized"]["plant.ball.mass_kg"]
    assert drawn[0] != drawn[1] and all(0.05 <= m <= 0.2 for m in drawn)
    # No seed: each sub-environment from fresh entropy.
    _, i1 = make_vec(2).reset()
    _, i2 = make_vec(2).reset()
    assert i1["draw_seed"].tolist() != i2["draw_seed"].tolist()


def test_vector_refuses_bad_input_without_stepping():
    vec = BallPlateVectorEnv(2, **KW)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    bad = np.zeros((2, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="env 1: action must be two finite"):
        vec.step(bad)
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        vec.step(np.zeros((3, 2)))
    # Nothing moved: the same first step as a fresh vector env.
    fresh = BallPlateVectorEnv(2, **KW)
    fresh.reset(seed=0)
    a = np.full((2, 2), 0.3)
    np.testing.assert_array_equal(vec.step(a)[0], fresh.step(a)[0])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"set": {}})
    with pytest.raises(ValueError, match="num_envs"):
        BallPlateVectorEnv(0, **KW)
    with pytest.raises(ValueError, match="render"):
        BallPlateVectorEnv(2, render_mode="rerun", **KW)
    with pytest.raises(ValueError, match="distance_scale_m"):
        BallPlateVectorEnv(2, distance_scale_m=-1.0, **KW)


def test_threads_do_not_change_results():
    a = BallPlateVectorEnv(4, num_threads=1, **KW)
    b = BallPlateVectorEnv(4, num_threads=3, **KW)
    a.reset(seed=5)
    b.reset(seed=5)
    for act in actions(4, 25, seed=1):
        ra, rb = a.step(act), b.step(act)
        for x, y in zip(ra[:4], rb[:4]):
            np.testing.assert_array_equal(x, y)


def test_actions_of_any_float_or_int_type_and_layout_step_alike():
    """The core reads float32 and float64 arrays in place (any strides); lists and integer
    arrays are converted first. Every form steps the same sub-environments the same way."""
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
    obs = vec.step(np.ones((2, 2), np.int64))[0]
    fresh = BallPlateVectorEnv(2, **KW)
    fresh.reset(seed=4)
    np.testing.assert_array_equal(obs, fresh.step(np.ones((2, 2), np.float32))[0])


def test_an_ended_env_left_out_of_a_masked_reset_restarts_at_the_next_step():
    vec = BallPlateVectorEnv(2, **KW)
    vec.reset(seed=0)
    zero = np.zeros((2, 2), np.float32)
    while True:
        _, _, term, trunc, _ = vec.step(zero)
        if (term | trunc).all():
            break
    # Reset env 0 alone: env 1's episode is still over, so the next step restarts it.
    _, info = vec.reset(options={"reset_mask": np.array([True, False])})
    assert info["_seed"].tolist() == [True, False]
    _, rew, term, trunc, info = vec.step(zero)
    assert rew[1] == 0.0 and not term[1] and not trunc[1]
    assert info["_seed"].tolist() == [False, True]
    assert info["_estimate"].tolist() == [True, False]
    assert rew[0] > 0.0


def test_gymnasiums_own_sync_vector_env_batches_the_64_bit_seeds_of_unseeded_resets():
    # An unseeded reset draws seeds over all 64 bits; Gymnasium batches a Python int into an
    # int64 row, which overflows for half of them. The env gives them as uint64.
    vec = gym.make_vec(ID, num_envs=3, vectorization_mode="sync", **KW)
    seeds = []
    for _ in range(4):
        _, info = vec.reset()
        assert info["seed"].dtype == np.uint64 and info["draw_seed"].dtype == np.uint64
        seeds += list(zip(info["draw_seed"].tolist(), info["seed"].tolist()))
    assert max(max(pair) for pair in seeds) >= 2**63, seeds  # 24 below 2**63: 1 in 16 million
    single = gym.make(ID, **KW)
    draw, seed = seeds[0]
    _, info = single.reset(seed=draw)  # the draw seed reproduces the episode, as a single env
    assert int(info["seed"]) == seed
