"""What the single and the vector environment share: the names of the observation's entries,
the checks of ``observe`` and ``randomize``, the spaces, and the seed an episode is drawn
from."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

#: Draw seeds taken from an env's generator lie in [0, 2**63).
SEED_BOUND = 2**63

#: Names of the opt-in blocks' entries after the policy's ten: the truth block.
TRUTH_NAMES = ["x_true_m", "y_true_m", "vx_true_m_s", "vy_true_m_s",
               "tilt_phi_rad", "tilt_theta_rad", "servo_phi_rad", "servo_theta_rad"]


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


def observation_names(policy_names, samples_per_period: int, observe: tuple[str, ...]) -> list[str]:
    """The observation's entries by name, in order: the policy's, then the opt-in blocks."""
    names = list(policy_names)
    if "raw" in observe:
        for i in range(samples_per_period):
            names += [f"raw_x_{i}", f"raw_y_{i}"]
    if "truth" in observe:
        names += TRUTH_NAMES
    return names


def randomize_list(randomize: Mapping[str, Any] | None) -> list[tuple[str, float, float]]:
    """``randomize={"plant.KEY": (lo, hi)}`` as the core takes it (the core checks the keys
    and bounds against the scene)."""
    if randomize is None:
        return []
    if not isinstance(randomize, Mapping):
        raise ValueError('randomize must be a dict {"plant.KEY": (lo, hi)}')
    out = []
    for key, bounds in randomize.items():
        try:
            lo, hi = bounds
            out.append((str(key), float(lo), float(hi)))
        except (TypeError, ValueError):
            raise ValueError(f"randomize: key {key}: bounds must be a pair (lo, hi)") from None
    return out


def episode_seed(rng: np.random.Generator, seed: int | None) -> int:
    """The seed an episode is drawn from: ``seed`` when given (mod 2**64), else one drawn from
    ``rng``, the environment's ``np_random``."""
    if seed is not None:
        return int(seed) % 2**64
    return int(rng.integers(0, SEED_BOUND))
