"""Policy files from Python: a network the policy law flies (``controller.policy`` in a scene),
from its layers or from a Stable-Baselines3 model's actor.

The policy law (``ballplate_control::controllers::policy``, on the host and on the M4) holds at
most :data:`LAYERS_MAX` dense layers of at most :data:`WIDTH_MAX` units, ``linear`` or ``tanh``,
from the ten observations of :data:`OBSERVATION` (what ``BallPlate-v1`` observes first) to the
two actions, clipped to [-1, 1]. Every file written here is checked by the Rust reader the
scene uses, so what it refuses is refused in the same one line, before anything is written.

A Stable-Baselines3 actor converts when it is made of those pieces:

* SAC: ``latent_pi`` then ``mu``, squashed by tanh (its deterministic action), so the last
  layer is ``tanh``;
* TD3 / DDPG: ``actor.mu``, whose last module is SB3's ``Tanh``;
* PPO / A2C with a Gaussian action: ``mlp_extractor.policy_net`` then ``action_net``, the last
  layer ``linear`` (the law clips it to [-1, 1] as the environment clips the action).

With ``policy_kwargs=dict(net_arch=[16], activation_fn=torch.nn.Tanh)`` (``net_arch`` as the
algorithm spells it) all of them fit. :func:`from_sb3` on the untrained model says before
training whether the trained one will fly.
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Sequence

import numpy as np

from . import _ballplate

LAYERS_MAX, WIDTH_MAX, _names = _ballplate.policy_limits()
#: The observation a policy file reads, in order (the first ten entries of ``BallPlate-v1``).
OBSERVATION: tuple[str, ...] = tuple(_names)

Layer = tuple[Any, Any, str]


def policy_json(layers: Iterable[Layer], training: dict | None = None) -> str:
    """A policy file's text from ``(weights (units, inputs), bias (units,), activation)`` layers,
    input to output; ``training`` is free-form provenance. Raises ``ValueError`` in one line
    when the policy law cannot fly it."""
    out = []
    for w, b, activation in layers:
        w = np.asarray(w, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64).reshape(-1)
        l = len(out)
        if w.ndim != 2:
            raise ValueError(f"layers[{l}].weights: expected a matrix, got shape {w.shape}")
        for key, v in (("weights", w), ("bias", b)):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"layers[{l}].{key}: every number must be finite")
        out.append({"weights": w.tolist(), "bias": b.tolist(), "activation": activation})
    text = json.dumps(
        {"format": "ballplate-policy", "version": 1, "observation": list(OBSERVATION),
         "layers": out, "training": training or {}},
        indent=1,
    )
    _ballplate.check_policy(text)
    return text


def write_policy(path: str | os.PathLike, layers: Iterable[Layer], training: dict | None = None) -> str:
    """Checks the layers (:func:`policy_json`) and writes the file whole (a temporary file
    renamed into place, so a stopped write leaves no half file). Returns the path."""
    text = policy_json(layers, training)
    path = os.fspath(path)
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    return path


def _sequential_layers(modules: Sequence[Any], what: str) -> list[Layer]:
    """``Linear`` modules, each optionally followed by ``Tanh``, as layers; anything else is
    refused, naming it."""
    layers: list[Layer] = []
    for m in modules:
        kind = type(m).__name__
        if kind == "Linear":
            layers.append((_weights(m), _bias(m), "linear"))
        elif kind == "Tanh" and layers and layers[-1][2] == "linear":
            w, b, _ = layers[-1]
            layers[-1] = (w, b, "tanh")
        elif kind in ("Identity", "Flatten"):
            continue
        else:
            raise ValueError(
                f"{what}: module {kind}: the policy law has Linear layers with tanh or no "
                "activation only (policy_kwargs=dict(activation_fn=torch.nn.Tanh))")
    return layers


def _weights(linear) -> np.ndarray:
    return linear.weight.detach().cpu().numpy().astype(np.float64)


def _bias(linear) -> np.ndarray:
    if linear.bias is None:
        return np.zeros(linear.weight.shape[0])
    return linear.bias.detach().cpu().numpy().astype(np.float64)


def _check_extractor(policy, what: str) -> None:
    extractor = getattr(policy, "features_extractor", None)
    if extractor is not None and type(extractor).__name__ != "FlattenExtractor":
        raise ValueError(f"{what}: features extractor {type(extractor).__name__}: the policy law "
                         "reads the observation as it is (FlattenExtractor only)")


def sb3_layers(model) -> list[Layer]:
    """The deterministic action of a Stable-Baselines3 model's actor as layers (see the
    module's documentation for what converts); ``ValueError`` in one line otherwise."""
    algo = type(model).__name__
    what = f"{algo} actor"
    if algo == "SAC":
        actor = model.actor
        _check_extractor(actor, what)
        layers = _sequential_layers(list(actor.latent_pi), what)
        layers += _sequential_layers([actor.mu], what)
        w, b, _ = layers[-1]
        layers[-1] = (w, b, "tanh")  # SAC squashes its mean by tanh
    elif algo in ("TD3", "DDPG"):
        actor = model.actor
        _check_extractor(actor, what)
        layers = _sequential_layers(list(actor.mu), what)
    elif algo in ("PPO", "A2C"):
        policy = model.policy
        _check_extractor(policy, what)
        dist = type(policy.action_dist).__name__
        if dist != "DiagGaussianDistribution":
            raise ValueError(f"{what}: action distribution {dist}: only a Gaussian's mean "
                             "converts (use_sde=False)")
        layers = _sequential_layers(list(policy.mlp_extractor.policy_net), what)
        layers += _sequential_layers([policy.action_net], what)
    else:
        raise ValueError(f"{algo}: no converter; SAC, TD3, DDPG, PPO and A2C actors convert")
    if not layers:
        raise ValueError(f"{what}: no Linear layer found")
    return layers


def from_sb3(model, path: str | os.PathLike, training: dict | None = None) -> str:
    """Writes a Stable-Baselines3 model's actor as a policy file at ``path`` (checked as the
    scene reads it) and returns the path; ``ValueError`` in one line if it cannot fly."""
    layers = sb3_layers(model)
    return write_policy(path, layers, {"method": f"stable-baselines3 {type(model).__name__}",
                                       **(training or {})})
