"""``ballplate/BallPlate-v1``: an environment a policy can be learned on, whose one step is one
tick of the paper's loop with the policy as its law (``ballplate_lab::policy_env``).

Each step runs the firmware's filters, supervision rules and Kalman filter on the period's
panel samples, hands the observation to the agent, and sends the agent's action through the
projection (eq. 36), ball-lost levelling and the PWM scaling: what a policy is trained on is
what the policy law (``controller.policy`` in a scene) flies.

Observation (float32, 10 entries, ``observation_names``)
    The Kalman estimate ``x_hat / 0.1 m, vx_hat / 0.2 m/s, y_hat, vy_hat``, the error to the
    set-point ``error_x, error_y`` (/ 0.05 m), its integral clipped to ±0.05 m·s
    (``integral_x, integral_y``, / 0.05 m·s; it stops on an axis whose action is clipped or
    limited), and u(k-1) / u_max (``u_prev_x, u_prev_y``). Before the ball is first seen and
    while it is lost there is no estimate: all zeros but u(k-1), ``info["estimate"]`` is False,
    and the loop levels the plate whatever the action. Opt-in: ``observe=("raw",)``
    appends the period's raw panel samples ``[x_0, y_0, x_1, ...]`` (ADC counts, no touch as 0),
    ``observe=("truth",)`` the privileged ``[x, y, vx, vy, tilt_phi, tilt_theta, servo_phi,
    servo_theta]`` (m, m/s, rad). A policy file observes the first ten entries only.

Action
    ``Box(-1, 1, (2,))``, clipped; u = a · u_max per axis (``constraints.u_max_deg``). A NaN
    raises ``ValueError``.

Reward
    ``1 / (1 + (d / distance_scale_m)**2) * (1 - smoothness * |Δa|**2 / 8)`` in [0, 1], d the
    true distance of the ball from the set-point after the step, Δa the change of the clipped
    action. A ball that leaves the plate ends the episode (``terminated``) with reward
    ``-fall_penalty`` (10): every step kept earns at least 0, so ending early never pays.

Task
    Each ``reset`` draws from a generator seeded with ``seed`` (or one drawn from
    ``self.np_random``): the ``randomize`` plant keys (uniform in ``(lo, hi)``), the ball's start
    within ±``start_fraction`` of the panel's half-sizes rolling at up to ``start_speed_mm_s``
    per axis, and set-points held ``hold_s`` each, uniform within ±``setpoint_mm``;
    ``duration_s`` long (``truncated`` at the end). ``info`` of ``reset`` reports the draw.
    The draw is Rust's (Xoshiro256++), not NumPy's.
"""

from __future__ import annotations

import os
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from . import _ballplate
from ._episode import episode_seed, observation_names, parse_observe, randomize_list


class BallPlateEnvV1(gym.Env):
    """The twin as a learning task (see the module's documentation)."""

    metadata = {"render_modes": ["rerun"], "render_fps": 20}

    def __init__(
        self,
        scene,
        *,
        set=None,
        plant=None,
        randomize: Mapping[str, Any] | None = None,
        duration_s: float = 20.0,
        start_fraction: float = 0.5,
        start_speed_mm_s: float = 100.0,
        setpoint_mm=(80.0, 60.0),
        hold_s=(2.0, 6.0),
        distance_scale_m: float = 0.02,
        smoothness: float = 0.5,
        fall_penalty: float = 10.0,
        observe=None,
        render_mode: str | None = None,
        rrd_dir: str | os.PathLike = ".",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rerun', got {render_mode!r}")
        blocks = parse_observe(observe)
        self._core = _ballplate.PolicyEnvCore(
            scene,
            set=set,
            plant=plant,
            duration_s=float(duration_s),
            start_fraction=float(start_fraction),
            start_speed_mm_s=float(start_speed_mm_s),
            setpoint_mm=tuple(float(v) for v in setpoint_mm),
            hold_s=tuple(float(v) for v in hold_s),
            randomize=randomize_list(randomize),
            distance_scale_m=float(distance_scale_m),
            smoothness=float(smoothness),
            fall_penalty=float(fall_penalty),
            observe_raw="raw" in blocks,
            observe_truth="truth" in blocks,
        )
        self.render_mode = render_mode
        self._rrd_dir = os.fspath(rrd_dir)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_names = observation_names(
            self._core.observation_names, self._core.samples_per_period, blocks)
        n = len(self.observation_names)
        # Entries are scaled to order 1; the estimate is unbounded in principle.
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.u_max = tuple(self._core.u_max)
        self._episode = 0
        self._running = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"reset options: unknown {sorted(options)}; v1 takes none")
        draw = episode_seed(self.np_random, seed)
        obs, start = self._core.reset(draw)
        # Seeds span 64 bits: uint64, so that Gymnasium's vector envs batch them without
        # overflow (the int64 row they would make of a Python int cannot hold half of them).
        start["seed"] = np.uint64(start["seed"])
        start["draw_seed"] = np.uint64(draw)
        self._episode += 1
        self._running = True
        return obs, start

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must be two numbers in [-1, 1], got shape {a.shape}")
        obs, reward, terminated, truncated, info = self._core.step((float(a[0]), float(a[1])))
        if (terminated or truncated) and self._running:
            self._running = False
            if self.render_mode == "rerun":
                info["rrd"] = self.render()
        return obs, reward, terminated, truncated, info

    def render(self):
        """With ``render_mode="rerun"``: writes the episode so far, returns the file's path."""
        if self.render_mode != "rerun":
            return None
        path = os.path.join(self._rrd_dir, f"ballplate_v1_ep{self._episode}.rrd")
        self._core.save_rrd(path)
        return path

    def evaluate(self, policies, seeds, jobs: int | None = None):
        """Returns and completions of policy files (paths or JSON text) on the episodes of
        ``seeds``, flown by the policy law in Rust on every core: two (P, S) arrays."""
        texts = []
        for p in policies:
            if isinstance(p, (str, os.PathLike)) and os.path.exists(p):
                with open(p) as f:
                    texts.append(f.read())
            else:
                texts.append(str(p))
        return self._core.evaluate(texts, [int(s) for s in seeds], jobs)

    def truth(self) -> dict:
        """The privileged ground truth now."""
        return self._core.truth()

    def episode_scene(self) -> str:
        """The episode's scene as TOML (run it with the reset's ``info["seed"]``)."""
        return self._core.episode_scene()
