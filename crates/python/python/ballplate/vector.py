"""``gymnasium.make_vec("ballplate/BallPlate-v1", num_envs=N,
vectorization_mode="vector_entry_point", ...)``: N learning environments stepped in Rust, in
lock-step, in one call.

Each ``step`` hands the (N, 2) actions to the native core, which steps every sub-environment
with the GIL released and returns the batch of observations, rewards, flags and infos. The
sub-environments are split once over ``num_threads`` threads (default: one per core), the
calling thread stepping the first share and each worker its own, spinning briefly between
steps instead of sleeping, so N = 2 on two cores runs about as fast as two separate processes.

Everything else is :class:`ballplate.env_v1.BallPlateEnvV1`'s: the options (``scene``,
``randomize``, ``duration_s``, ``observe``, …), the observation, action, reward and task,
computed by the same Rust code; ``info`` carries the single env's fields batched as Gymnasium
batches them (a value per sub-environment and a ``_key`` mask of those that have it).

Seeds: ``reset(seed=S)`` resets sub-environment ``i`` with ``seed=S + i`` (Gymnasium's
``SyncVectorEnv`` rule; a list gives each its own), and each sub-environment keeps its own
generator, seeded as a single env's ``np_random`` is, from which its later episodes are drawn.
So sub-environment ``i`` steps exactly as ``gymnasium.make(...)`` reset with ``seed=S + i``
and given the same actions, autoresets included, and its draws (plant, start, set-points) are
independent of the others'.

Autoreset: Gymnasium 1.x's next-step mode (``AutoresetMode.NEXT_STEP``, the default of
Gymnasium's own vector envs): the step after a sub-environment's episode ends resets it
instead of stepping it (its action is ignored) and returns the first observation of its new
episode with reward 0, both flags false and the reset's info. ``options={"reset_mask": m}``
resets only the sub-environments of ``m``; v1 takes no other reset option.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _ballplate
from ._episode import episode_seed
from .env_v1 import BallPlateEnvV1


class BallPlateVectorEnv(VectorEnv):
    """N ``BallPlate-v1`` environments stepped together in Rust (see the module's documentation)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scene=None, *, num_threads: int | None = None,
                 render_mode: str | None = None, **options: Any) -> None:
        if scene is None:
            raise ValueError("scene is required: a scene file's path or its TOML text")
        if render_mode is not None:
            raise ValueError("the vector env does not render; record single envs with render_mode='rerun'")
        # One single env checks the options and gives the spaces; the sub-environments are
        # copies of its core.
        self._template = BallPlateEnvV1(scene, **options)
        self._core = _ballplate.PolicyVecCore(self._template._core, int(num_envs), num_threads)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.single_action_space = self._template.action_space
        self.single_observation_space = self._template.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.observation_names = self._template.observation_names
        self.u_max = self._template.u_max
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._started = False
        # {i: draw seed} of the sub-environments the next step autoresets, drawn when their
        # episode ended (nothing touches their generator in between).
        self._pending: dict[int, int] = {}

    def _rng(self, i: int, seed: int | None) -> np.random.Generator:
        """Sub-environment ``i``'s generator, (re)seeded as ``Env.reset(seed=seed)`` does."""
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        return self._rngs[i]

    def _add_start(self, infos: dict, i: int, start: dict, draw: int) -> dict:
        """The single env's reset info of sub-environment ``i``. Seeds span 64 bits: uint64, so
        that a row batches them without overflow (an int64 row cannot hold half of them)."""
        start["seed"] = np.uint64(start["seed"])
        start["draw_seed"] = np.uint64(draw)
        return self._add_info(infos, start, i)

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
        if options:
            raise ValueError(f"reset options: unknown {sorted(options)}; v1 takes only reset_mask")
        mask = np.ones(self.num_envs, bool) if mask is None else np.asarray(mask, bool)
        if mask.shape != (self.num_envs,):
            raise ValueError(f"reset: reset_mask must have shape ({self.num_envs},), got {mask.shape}")
        if not self._started and not mask.all():
            raise ValueError("reset: the first reset must reset every environment")
        draws = {int(i): episode_seed(self._rng(int(i), seeds[i]), seeds[i]) for i in np.flatnonzero(mask)}
        obs, starts = self._core.reset(list(draws.items()))
        infos: dict[str, Any] = {}
        for i, start in starts:
            infos = self._add_start(infos, i, start, draws[i])
            self._pending.pop(i, None)
        self._started = True
        return obs, infos

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        # The hot loop: with nothing to restart a step is the core's call alone (it keeps the
        # autoreset flags, reads float32 and float64 arrays as they are and builds the info).
        seeds = list(self._pending.items()) if self._pending else None
        try:
            out = self._core.step(actions, seeds)
        except TypeError:
            out = self._core.step(np.asarray(actions, dtype=np.float64), seeds)
        obs, rewards, terminated, truncated, infos, ended, starts = out
        for i, start in starts:
            infos = self._add_start(infos, i, start, self._pending[i])
        self._pending = {i: episode_seed(self._rng(i, None), None) for i in ended}
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        # Dropping the core stops and joins its threads.
        self._core = None
