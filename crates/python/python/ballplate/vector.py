"""``gymnasium.make_vec("ballplate/BallPlate-v0", num_envs=N,
vectorization_mode="vector_entry_point")``: N twins stepped in Rust in one call.

Each ``step`` hands the (N, 2) actions to the native core, which steps every twin with the
GIL released and returns the batch of observations, rewards and flags. The twins are split
once over ``num_threads`` threads (default: one per core), the calling thread stepping the
first share and each worker its own, spinning briefly between steps instead of sleeping, so
N = 2 on two cores runs about as fast as two separate processes.
Observation, action, reward and randomisation are those of :class:`ballplate.env.BallPlateEnv`
(the same Rust code computes them). Autoreset is Gymnasium 1.x's default, next-step: the step
after a sub-environment ends resets it (its action is ignored) and returns the first
observation of its new episode with reward 0 and both flags false. ``reset(seed=S)`` seeds
sub-environment ``i`` with ``S + i``, so sub-environment ``i`` follows a single env reset
with ``seed=S + i`` step for step.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _ballplate
from ._episode import (
    Randomizer,
    action_bound,
    checked_reward_fn,
    core_options,
    episode_inputs,
    observation_names,
)


class BallPlateVectorEnv(VectorEnv):
    """N ball-on-plate twins stepped together in Rust (see the module's documentation)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        scene=None,
        *,
        set=None,
        plant=None,
        randomize=None,
        action_penalty: float = 0.1,
        reward_fn: Callable[[np.ndarray, np.ndarray, dict], float] | None = None,
        clip: bool = True,
        observe=None,
        num_threads: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        if scene is None:
            raise ValueError("scene is required: a scene file's path or its TOML text")
        if render_mode is not None:
            raise ValueError("the vector env does not render; record single envs with render_mode='rerun'")
        self._observe, kw = core_options(set, plant, action_penalty, clip, observe)
        # One single core for the spaces and the checks of `randomize`, as the single env has.
        probe = _ballplate.EnvCore(scene, **kw)
        self._randomizer = Randomizer(randomize, probe.check_set)
        self._core = _ballplate.VecCore(int(num_envs), scene, num_threads=num_threads, **kw)
        self._reward_fn = checked_reward_fn(reward_fn)
        self.num_envs = int(num_envs)
        self.render_mode = None
        u = action_bound(probe.u_max)
        self.single_action_space = spaces.Box(-u, u, shape=(2,), dtype=np.float32)
        low, high = probe.bounds()
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.observation_names = observation_names(probe.samples_per_period, self._observe)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._started = False
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, np.float32)

    def _reset_one(self, i: int, seed: int | None, options) -> tuple[np.ndarray, dict]:
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        twin_seed, overrides, drawn = episode_inputs(self._rngs[i], seed, self._randomizer, options)
        obs = self._core.reset_one(i, twin_seed, overrides)
        return obs, {"seed": twin_seed, "randomized": drawn}

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed if isinstance(seed, int) else None)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        mask = np.ones(self.num_envs, bool) if mask is None else np.asarray(mask, bool)
        if not self._started and not mask.all():
            raise ValueError("reset: the first reset must reset every environment")
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask):
            self._obs[i], info = self._reset_one(int(i), seeds[i], options)
            infos = self._add_info(infos, info, int(i))
        self._started = True
        return self._obs.copy(), infos

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        # The hot loop: with nothing to restart and no reward function of the user's, a step
        # is the core's call alone (it keeps the autoreset flags and reads float32 and
        # float64 arrays as they are).
        want_details = self._reward_fn is not None
        try:
            out = self._core.step(actions, want_details)
        except TypeError:
            out = self._core.step(np.asarray(actions, dtype=np.float64), want_details)
        obs, rewards, terminated, truncated, details, ends, restart = out
        infos: dict[str, Any] = {}
        if details is not None:
            error, delta_u = details
            skip = set(restart)
            for i in range(self.num_envs):
                if i not in skip:
                    info = {"error": error[i], "delta_u": delta_u[i]}
                    rewards[i] = float(self._reward_fn(obs[i], obs[i, 4:6].astype(np.float64), info))
        for i, end in ends:
            infos = self._add_info(infos, {"end": end}, i)
        for i in restart:
            obs[i], info = self._reset_one(i, None, None)
            infos = self._add_info(infos, info, i)
        self._obs = obs
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        self._core = None
