"""Trains a policy for ``ballplate/BallPlate-v1`` with Augmented Random Search (Mania, Guy &
Recht 2018, "Simple random search provides a competitive approach to reinforcement learning",
V1-t) — NumPy only, no PyTorch — and writes it as a policy file a scene can name
(``controller.policy``).

    python crates/python/examples/train_policy.py --minutes 10 --out out/policy

The policy is the core's policy law (``ballplate_control::controllers::policy``): a linear
map (``--hidden 0``, the baseline) or a one-hidden-layer tanh network (``--hidden N``) from
the firmware loop's observation to the two actions. Every rollout is flown by that law in
Rust (``BallPlateEnvV1.evaluate``, both cores), on a plant drawn each episode from the
calibrated rig's 90 % intervals (``scenes/calibrated/paper_rig_report.json``), from a random
start towards random set-points. Each iteration draws ``--directions`` perturbations, flies
each both ways on the same episodes, and steps along the best ``--top`` of them.

Writes ``OUT/policy.json`` (weights, what it observes, the seed and settings),
``OUT/final.json`` (iterations, wall time, Figure 5's ISE and completion at the end),
``OUT/curve.csv`` (wall time, mean training return, Figure 5's ISE on the calibrated rig)
and ``OUT/curve.png`` when matplotlib is there.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from _training import RIG, RIG_NAME, SCENE, figure5_ise, rig_intervals, write_curve
from ballplate.env_v1 import BallPlateEnvV1
from ballplate.policy import policy_json


def layers(theta: list[np.ndarray]) -> list:
    """``theta`` is [W] (linear) or [W1, b1, W2, b2] (a tanh hidden layer)."""
    if len(theta) == 1:
        return [(theta[0], np.zeros(2), "linear")]
    w1, b1, w2, b2 = theta
    return [(w1, b1, "tanh"), (w2, b2, "linear")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="wall-time budget")
    ap.add_argument("--out", type=Path, default=Path("out/policy"))
    ap.add_argument("--iterations", type=int, default=None,
                    help="stop after this many iterations (or the budget, whichever is first)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--hidden", type=int, default=0, help="tanh units (0: linear)")
    ap.add_argument("--directions", type=int, default=8)
    ap.add_argument("--top", type=int, default=4)
    ap.add_argument("--sigma", type=float, default=0.05, help="exploration noise")
    ap.add_argument("--step", type=float, default=0.02, help="step size")
    ap.add_argument("--episodes", type=int, default=2, help="episodes per rollout")
    ap.add_argument("--duration", type=float, default=20.0, help="training episode, s")
    ap.add_argument("--eval-every", type=int, default=10, help="iterations between Figure-5 checks")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)

    env = BallPlateEnvV1(SCENE, plant=RIG, randomize=rig_intervals(), duration_s=args.duration)
    names = env.observation_names
    n_obs = len(names)
    if args.hidden == 0:
        theta = [np.zeros((2, n_obs))]
    else:
        h = args.hidden
        theta = [rng.normal(0, 1 / np.sqrt(n_obs), (h, n_obs)), np.zeros(h),
                 np.zeros((2, h)), np.zeros(2)]
    settings = {k: v for k, v in vars(args).items() if k != "out"}
    settings["out"] = str(args.out)
    training = {"method": "ars-v1t", "settings": settings, "plant": RIG_NAME}
    policy_path = args.out / "policy.json"

    def text(t):
        return policy_json(layers(t), training)

    mpc3_ise, _ = figure5_ise(None)
    start = time.monotonic()
    curve = []
    it = 0
    while True:
        elapsed = time.monotonic() - start
        if elapsed > args.minutes * 60 or (args.iterations is not None and it >= args.iterations):
            break
        seeds = rng.integers(0, 2**63, args.episodes).tolist()
        deltas = [[rng.standard_normal(p.shape) for p in theta] for _ in range(args.directions)]
        candidates = []
        for d in deltas:
            candidates.append(text([p + args.sigma * q for p, q in zip(theta, d)]))
            candidates.append(text([p - args.sigma * q for p, q in zip(theta, d)]))
        returns, _ = env.evaluate(candidates, seeds)
        r = returns.mean(axis=1).reshape(args.directions, 2)
        best = np.argsort(-r.max(axis=1))[: args.top]
        spread = r[best].std()
        if spread > 0:
            for i in best:
                for p, q in zip(theta, deltas[i]):
                    p += args.step / (args.top * spread) * (r[i, 0] - r[i, 1]) * q
        it += 1
        if it % args.eval_every == 1 or args.eval_every == 1:
            policy_path.write_text(text(theta))
            ise, done = figure5_ise(policy_path)
            curve.append((time.monotonic() - start, it, float(r.mean()), ise, done))
            print(f"{curve[-1][0]:7.1f} s  iteration {it:4d}  return {r.mean():8.2f}  "
                  f"Figure 5 ISE {ise:8.1f} ({'completed' if done else 'ball lost'})", flush=True)

    training["iterations"] = it
    training["wall_time_s"] = round(time.monotonic() - start, 1)
    policy_path.write_text(text(theta))
    ise, done = figure5_ise(policy_path)
    curve.append((time.monotonic() - start, it, float("nan"), ise, done))
    print(f"final: {it} iterations in {training['wall_time_s']} s, Figure 5 ISE {ise:.1f} "
          f"({'completed' if done else 'ball lost'}) -> {policy_path}")
    write_curve(
        args.out, ["wall_s", "iteration", "mean_return", "figure5_ise", "figure5_completed"], curve,
        {"iterations": it, "wall_time_s": training["wall_time_s"], "figure5_ise": ise,
         "figure5_completed": done, "mpc3_figure5_ise": mpc3_ise},
        f"ARS ({'linear' if args.hidden == 0 else f'{args.hidden} tanh units'}), seed {args.seed}",
        x=0, y=2, ise=3, mpc3_ise=mpc3_ise)


if __name__ == "__main__":
    os.environ.setdefault("RAYON_NUM_THREADS", str(os.cpu_count() or 1))
    main()
