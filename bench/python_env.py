#!/usr/bin/env python3
"""Throughput of the Python environments against the native Rust loop (not run in CI).

    python bench/python_env.py [--scene scenes/paper/fig05_mpc3.toml] [--steps 2400]

Prints simulated seconds per wall second for: the environment's core stepped by a Rust loop
(`ballplate._ballplate.native_steps`, the same work without Python), `env.step` through
`gymnasium.make` (with its checker wrappers) and unwrapped, `ballplate.run` (the firmware's
MPC in the loop, for reference), and the Rust-stepped vector env for N = 1, 2, 4, 8. Every
loop sends a zero action and resets at each episode's end. Take the best of `--repeat` runs:
the machine may be shared.
"""

import argparse
import pathlib
import time

import gymnasium as gym
import numpy as np

import ballplate
from ballplate import _ballplate

ROOT = pathlib.Path(__file__).resolve().parents[1]


def best(f, repeat):
    return min(f() for _ in range(repeat))


def env_loop(env, steps):
    env.reset(seed=0)
    a = np.zeros(2, np.float32)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return time.perf_counter() - start


def vec_loop(env, n, steps):
    env.reset(seed=0)
    a = np.zeros((n, 2), np.float32)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(a)
    return time.perf_counter() - start


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default=str(ROOT / "scenes/paper/fig05_mpc3.toml"))
    p.add_argument("--steps", type=int, default=2400, help="control periods per measurement")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    scene, steps = args.scene, args.steps
    ts = 0.05
    sim = steps * ts

    native = best(lambda: _ballplate.native_steps(scene, steps), args.repeat)
    print(f"native Rust loop        {sim / native:8.1f} sim s / wall s  ({native / steps * 1e6:6.1f} µs/step)")
    for label, env in [
        ("env.step (gym.make)", gym.make(ballplate.ENV_ID, scene=scene)),
        ("env.step (unwrapped)", gym.make(ballplate.ENV_ID, scene=scene).unwrapped),
    ]:
        t = best(lambda: env_loop(env, steps), args.repeat)
        print(f"{label:23s} {sim / t:8.1f} sim s / wall s  ({t / steps * 1e6:6.1f} µs/step, {native / t:.2f} of native)")
    run = best(lambda: ballplate.run(scene).metrics["wall_s"], args.repeat)
    print(f"ballplate.run (MPC3)    {60.0 / run:8.1f} sim s / wall s  (60 s scene in {run:.3f} s)")
    base = None
    for n in (1, 2, 4, 8):
        env = gym.make_vec(ballplate.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", scene=scene)
        per = max(steps // n, 200)
        t = best(lambda: vec_loop(env, n, per), args.repeat)
        rate = n * per * ts / t
        base = base or rate
        print(f"vector N={n}              {rate:8.1f} sim s / wall s  ({rate / base:.2f}× N=1)")


if __name__ == "__main__":
    main()
