#!/usr/bin/env python3
"""Microsoft's Moab simulator and the ballplate environment (``ballplate/BallPlate-v1``), side by
side (not run in CI).

    python bench/moab_side_by_side.py MOAB_DIR [--rounds 5] [--seconds 3]

MOAB_DIR holds `moab_model.py` from github.com/microsoft/moabsim-py (MIT; it needs numpy and
pyrr: `pip install pyrr`). Each round times, one after the other, Moab's `MoabModel.step()`
(its own analytic plant, one 45 ms step per call, its default noise) and ballplate's
`env.step` through `gymnasium.make` on Figure 5's scene (50 rigid-body steps of 1 ms per
50 ms control period, zero action, reset at each episode's end), each for about `--seconds`
of wall time. Prints simulated seconds per wall second for both, and their ratio, per round:
alternating keeps the ratio fair when the machine's speed drifts.
"""

import argparse
import pathlib
import sys
import time

import gymnasium as gym
import numpy as np

import ballplate

ROOT = pathlib.Path(__file__).resolve().parents[1]


def moab_rate(model_cls, seconds):
    model = model_cls()
    model.reset()
    model.update_plate(True)
    start = time.perf_counter()
    sim0 = model.elapsed_time
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            model.step()
    return (model.elapsed_time - sim0) / (time.perf_counter() - start)


def ballplate_rate(env, seconds, ts):
    env.reset(seed=0)
    a = np.zeros(2, np.float32)
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(20):
            _, _, term, trunc, _ = env.step(a)
            steps += 1
            if term or trunc:
                env.reset()
    return steps * ts / (time.perf_counter() - start)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("moab_dir", help="folder with moabsim-py's moab_model.py")
    p.add_argument("--scene", default=str(ROOT / "scenes/paper/fig05_mpc3.toml"))
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--seconds", type=float, default=3.0, help="wall time per measurement")
    args = p.parse_args()
    sys.path.insert(0, args.moab_dir)
    from moab_model import MoabModel

    env = gym.make(ballplate.ENV_ID, scene=args.scene)
    ts = 0.05
    print("round | Moab sim s / wall s | ballplate env.step sim s / wall s | ballplate / Moab")
    ratios = []
    for r in range(args.rounds):
        moab = moab_rate(MoabModel, args.seconds)
        ours = ballplate_rate(env, args.seconds, ts)
        ratios.append(ours / moab)
        print(f"{r + 1:5d} | {moab:19.1f} | {ours:33.1f} | {ours / moab:5.2f}")
    ratios.sort()
    print(f"median ratio {ratios[len(ratios) // 2]:.2f} (min {ratios[0]:.2f}, max {ratios[-1]:.2f})")


if __name__ == "__main__":
    main()
