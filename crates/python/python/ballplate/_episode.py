"""What the single and the vector environment share: the checks of ``randomize`` and the
draws that start an episode (twin seed and randomised plant keys) from an env's generator."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

#: Twin seeds drawn from an env's generator lie in [0, 2**63).
SEED_BOUND = 2**63


class Randomizer:
    """``randomize={"plant.KEY": (lo, hi), ...}``: checked at construction exactly as ``--set``
    checks a key (each bound is applied to the scene and the scene validated), drawn
    uniformly in [lo, hi) at each reset (integers in [lo, hi] when both bounds are ints)."""

    def __init__(self, randomize: Mapping[str, Any] | None, check_set) -> None:
        self.spec: list[tuple[str, Any, Any, bool]] = []
        if randomize is None:
            return
        if not isinstance(randomize, Mapping):
            raise ValueError("randomize must be a dict {\"plant.KEY\": (lo, hi)}")
        for key, bounds in randomize.items():
            if not isinstance(key, str) or not key.startswith("plant."):
                raise ValueError(
                    f"randomize: key {key}: only plant.* keys can be randomised "
                    "(the plant varies; the controller and the scene's schedule do not)"
                )
            try:
                lo, hi = bounds
            except (TypeError, ValueError):
                raise ValueError(f"randomize: key {key}: bounds must be a pair (lo, hi)") from None
            integer = all(isinstance(b, (int, np.integer)) and not isinstance(b, bool) for b in (lo, hi))
            for b in (lo, hi):
                if isinstance(b, bool) or not isinstance(b, (int, float, np.integer, np.floating)) or not math.isfinite(b):
                    raise ValueError(f"randomize: key {key}: bounds must be finite numbers, got {bounds!r}")
            if lo > hi:
                raise ValueError(f"randomize: key {key}: lower bound {lo} exceeds upper bound {hi}")
            for b in (lo, hi):
                try:
                    check_set({key: int(b) if integer else float(b)})
                except ValueError as e:
                    raise ValueError(f"randomize: key {key} = {b}: {e}") from None
            self.spec.append((key, lo, hi, integer))

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """One draw of every key, in the order given."""
        out: dict[str, Any] = {}
        for key, lo, hi, integer in self.spec:
            if integer:
                out[key] = int(rng.integers(lo, hi, endpoint=True))
            else:
                out[key] = float(rng.uniform(lo, hi))
        return out


def episode_inputs(
    rng: np.random.Generator,
    seed: int | None,
    randomizer: Randomizer,
    options: Mapping[str, Any] | None,
) -> tuple[int, Any, dict[str, Any]]:
    """The twin seed, the overrides and the drawn values of a new episode.

    A given ``seed`` seeds the twin itself (so an episode driven by the scene's preset equals
    ``ballplate run --seed SEED``); without one the twin's seed is drawn from ``rng``. The
    randomised keys are drawn next and win over ``options["set"]``.
    """
    options = dict(options or {})
    unknown = set(options) - {"set"}
    if unknown:
        raise ValueError(f"reset options: unknown {sorted(unknown)}; the only option is 'set'")
    if seed is not None:
        twin_seed = int(seed) % 2**64
    else:
        twin_seed = int(rng.integers(0, SEED_BOUND))
    drawn = randomizer.draw(rng)
    given = options.get("set")
    if given is None:
        overrides: Any = drawn or None
    elif isinstance(given, Mapping):
        overrides = {**given, **drawn}
    else:
        items = [given] if isinstance(given, str) else list(given)
        overrides = items + [f"{k}={v!r}" for k, v in drawn.items()]
    return twin_seed, overrides, drawn


def observation_names(samples_per_period: int, observe: tuple[str, ...]) -> list[str]:
    """The observation's entries by name, in order."""
    names = ["x_filtered_m", "y_filtered_m", "x_sp_m", "y_sp_m", "u_phi_rad", "u_theta_rad"]
    if "raw" in observe:
        for i in range(samples_per_period):
            names += [f"raw_x_{i}", f"raw_y_{i}"]
    if "truth" in observe:
        names += ["x_true_m", "y_true_m", "vx_true_m_s", "vy_true_m_s",
                  "tilt_phi_rad", "tilt_theta_rad", "servo_phi_rad", "servo_theta_rad"]
    return names


def parse_observe(observe) -> tuple[str, ...]:
    """``observe``: extra blocks of the observation, any of "raw" and "truth"."""
    if observe is None:
        return ()
    if isinstance(observe, str):
        observe = (observe,)
    observe = tuple(observe)
    bad = [o for o in observe if o not in ("raw", "truth")]
    if bad:
        raise ValueError(f"observe: unknown {bad}; the extra blocks are 'raw' and 'truth'")
    return observe


def core_options(set, plant, action_penalty, clip, observe) -> tuple[tuple[str, ...], dict]:
    """The extra observation blocks and the native core's keyword arguments, checked, for the
    single env and the vector env alike."""
    blocks = parse_observe(observe)
    return blocks, dict(
        set=set,
        plant=plant,
        action_penalty=float(action_penalty),
        clip=bool(clip),
        observe_raw="raw" in blocks,
        observe_truth="truth" in blocks,
    )


def checked_reward_fn(reward_fn):
    """``reward_fn`` when it is None or callable, else ``ValueError``."""
    if reward_fn is not None and not callable(reward_fn):
        raise ValueError("reward_fn must be callable (obs, action, info) -> float")
    return reward_fn


def action_bound(u_max: float) -> np.float32:
    """u_max as float32, rounded down so the action space's edge is a legal action."""
    b = np.float32(u_max)
    if float(b) > u_max:
        b = np.nextafter(b, np.float32(0))
    return b
