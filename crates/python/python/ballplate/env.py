"""``ballplate/BallPlate-v0``: the twin as a Gymnasium 1.x environment.

One step is one control period of the scene (50 ms in the paper's scenes: 50 physics steps
of 1 ms, 50 panel samples, one PWM frame update).

Action
    The two servo-arm angles ``[phi, theta]`` in rad, ``Box(-u_max, u_max, (2,), float32)``
    with ``u_max`` the scene's ``constraints.u_max_deg``. They reach the servos as the
    firmware sends them: scaled and truncated to whole timer ticks by the scene's ``[pwm]``.
    Outside the box an action is clipped (``clip=True``, the default) or refused with
    ``ValueError`` (``clip=False``); a NaN or infinite action always raises ``ValueError``.

Observation (float32, a flat ``Box``)
    ``[x_f, y_f, x_sp, y_sp, u_phi, u_theta]``: the twin's filtered panel position (the
    paper's filters on the period's samples, what the firmware's filters would make of them;
    0 before the panel saw the ball), the set-point of the coming period and the last action,
    in m and rad, positions within the panel's range. ``observe=("raw",)`` appends the
    period's raw samples ``[x_0, y_0, x_1, ...]`` in ADC counts (no touch as 0);
    ``observe=("truth",)`` appends the privileged truth ``[x, y, vx, vy, tilt_phi,
    tilt_theta, servo_phi, servo_theta]`` (m, m/s, rad). ``env.unwrapped.observation_names``
    names every entry.

Reward
    ``-(e_x**2 + e_y**2) - action_penalty * (du_phi**2 + du_theta**2)``, with ``e`` the
    filtered position minus the set-point of the period just run [m] and ``du`` the change of
    the action [rad] (``action_penalty=0.1``). ``reward_fn(obs, action, info) -> float``
    replaces it; ``info`` carries ``error`` and ``delta_u``.

Episode
    ``terminated`` when the plant ends the run (the ball left the plate, or the state
    diverged), ``truncated`` at the scene's duration. ``reset(seed=S)`` seeds the env's
    generator and the twin with ``S`` (so the scene's preset driven through the env equals
    ``ballplate run --seed S``); ``reset()`` draws the twin's seed from the generator.
    ``options={"set": {KEY: value}}`` changes scene keys for that episode, checked as
    ``--set``.

Domain randomisation
    ``randomize={"plant.ball.rolling_resistance": (lo, hi), ...}``: plant keys only, both
    bounds checked at construction as ``--set`` checks a key (``ValueError`` naming it);
    drawn at each reset from ``self.np_random`` and reported in ``info["randomized"]``.

Rendering
    ``render_mode="rerun"`` writes each episode as a Rerun recording when it ends (and
    ``render()`` the episode so far), to ``rrd_dir`` (default ``.``), named
    ``{scene}_seed{seed}_ep{n}.rrd``; ``info["rrd"]`` gives the path.
"""

from __future__ import annotations

import os
from typing import Any, Callable

import gymnasium as gym
import numpy as np

from . import _ballplate
from ._episode import (
    Randomizer,
    action_bound,
    checked_reward_fn,
    core_options,
    episode_inputs,
    observation_names,
)


class BallPlateEnv(gym.Env):
    """The ball-on-plate twin, one control period per step (see the module's documentation)."""

    metadata = {"render_modes": ["rerun"], "render_fps": 20}

    def __init__(
        self,
        scene,
        *,
        set=None,
        plant=None,
        randomize=None,
        action_penalty: float = 0.1,
        reward_fn: Callable[[np.ndarray, np.ndarray, dict], float] | None = None,
        clip: bool = True,
        observe=None,
        render_mode: str | None = None,
        rrd_dir: str | os.PathLike = ".",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rerun', got {render_mode!r}")
        self._observe, kw = core_options(set, plant, action_penalty, clip, observe)
        self._core = _ballplate.EnvCore(scene, **kw)
        self._randomizer = Randomizer(randomize, self._core.check_set)
        self._reward_fn = checked_reward_fn(reward_fn)
        self.render_mode = render_mode
        self._rrd_dir = os.fspath(rrd_dir)
        u = action_bound(self._core.u_max)
        self.action_space = gym.spaces.Box(-u, u, shape=(2,), dtype=np.float32)
        low, high = self._core.bounds()
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.observation_names = observation_names(self._core.samples_per_period, self._observe)
        self._episode = 0
        self._running = False
        self._last_rrd: str | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        twin_seed, overrides, drawn = episode_inputs(self.np_random, seed, self._randomizer, options)
        obs = self._core.reset(twin_seed, overrides)
        self._episode += 1
        self._running = True
        return obs, {"seed": twin_seed, "randomized": drawn}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must be two servo-arm angles [phi, theta] (rad), got shape {a.shape}")
        obs, reward, terminated, truncated, info = self._core.step((float(a[0]), float(a[1])))
        if self._reward_fn is not None:
            reward = float(self._reward_fn(obs, obs[4:6].astype(np.float64), info))
        if (terminated or truncated) and self._running:
            self._running = False
            if self.render_mode == "rerun":
                info["rrd"] = self._write_rrd()
        return obs, reward, terminated, truncated, info

    def render(self):
        """With ``render_mode="rerun"``: writes the episode so far, returns the file's path."""
        if self.render_mode != "rerun":
            return None
        return self._write_rrd()

    def _write_rrd(self) -> str:
        name = f"{self._core.scene_name}_seed{self._core.seed}_ep{self._episode}.rrd"
        path = os.path.join(self._rrd_dir, name)
        self._core.save_rrd(path)
        self._last_rrd = path
        return path

    # The twin behind the env, for analysis: not part of the observation.
    def truth(self) -> dict:
        """The privileged ground truth now (ball, plate, servos, contact)."""
        return self._core.truth()

    def raw(self) -> np.ndarray:
        """The last period's raw panel samples, (n, 2) float32 ADC counts."""
        return self._core.raw()

    def result(self) -> _ballplate.Run:
        """The episode so far as a ``Run``: trace (``.table()``), metrics, ``.save()``."""
        return self._core.result()
