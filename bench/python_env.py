#!/usr/bin/env python3
"""Throughput of the Python environments, alternated round by round (not run in CI).

    python bench/python_env.py [--scene scenes/paper/fig05_mpc3.toml] [--rounds 5] [--window 1.0]

Variants, each a loop sending a zero action to ``ballplate/BallPlate-v1`` (``ballplate.ENV_ID``)
and resetting at each episode's end (the vector env autoresets by itself):

- ``plain``: ``env.step`` through ``gymnasium.make`` (with its checker wrappers);
- ``vecN``: the Rust-stepped vector env (``gymnasium.make_vec``, ``vector_entry_point``) with
  N = 1, 2, 4, 8 sub-environments;
- ``ceiling``: two independent processes, each a ``plain`` loop, at the same time: what two
  cores give with nothing shared, the bound a vector env of two can reach.

Every round runs each variant for ``--window`` seconds of wall time, in the same order
(plain, vec1, vec2, …, ceiling, then again), so a machine that gets busier or quieter shifts
every variant alike and the ratios within a round stay fair. The report gives, for each
variant, its rate (simulated seconds per wall second) and, pair by pair, the ratios of the
rounds (median, min, max). A round whose ceiling is below 1.7 x plain is void (the machine was
busy: two processes could not use two cores) and is left out of the ratios.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import pathlib
import statistics
import time

import gymnasium as gym
import numpy as np

import ballplate

ROOT = pathlib.Path(__file__).resolve().parents[1]
TS = 0.05
VECTOR_SIZES = (1, 2, 4, 8)
# Below this, two processes did not get two cores: the round says nothing about the env.
CEILING_MIN = 1.7


def plain_window(env, window: float) -> float:
    """Steps `env` for `window` seconds; simulated seconds per wall second."""
    a = np.zeros(2, np.float32)
    steps = 0
    start = time.perf_counter()
    while True:
        for _ in range(20):
            _, _, term, trunc, _ = env.step(a)
            steps += 1
            if term or trunc:
                env.reset()
        elapsed = time.perf_counter() - start
        if elapsed >= window:
            return steps * TS / elapsed


def vector_window(env, n: int, window: float) -> float:
    a = np.zeros((n, 2), np.float32)
    steps = 0
    start = time.perf_counter()
    while True:
        for _ in range(5):
            env.step(a)
            steps += n
        elapsed = time.perf_counter() - start
        if elapsed >= window:
            return steps * TS / elapsed


def ceiling_worker(scene: str, conn) -> None:
    """One of the two ceiling processes: a plain loop for each window it is asked for."""
    env = gym.make(ballplate.ENV_ID, scene=scene)
    env.reset(seed=0)
    plain_window(env, 0.2)  # warm
    conn.send("ready")
    while True:
        msg = conn.recv()
        if msg is None:
            return
        conn.send(plain_window(env, msg))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default=str(ROOT / "scenes/paper/fig05_mpc3.toml"))
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--window", type=float, default=1.0, help="wall seconds per variant per round")
    args = p.parse_args()
    scene = args.scene

    plain = gym.make(ballplate.ENV_ID, scene=scene)
    plain.reset(seed=0)
    vectors = {}
    for n in VECTOR_SIZES:
        env = gym.make_vec(ballplate.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", scene=scene)
        env.reset(seed=0)
        vectors[n] = env
    ctx = mp.get_context("spawn")
    pipes, procs = [], []
    for _ in range(2):
        here, there = ctx.Pipe()
        proc = ctx.Process(target=ceiling_worker, args=(scene, there), daemon=True)
        proc.start()
        pipes.append(here)
        procs.append(proc)
    for c in pipes:
        assert c.recv() == "ready"

    def ceiling(window: float) -> float:
        for c in pipes:
            c.send(window)
        return sum(c.recv() for c in pipes)

    variants = {"plain": lambda w: plain_window(plain, w)}
    for n, env in vectors.items():
        variants[f"vec{n}"] = lambda w, env=env, n=n: vector_window(env, n, w)
    variants["ceiling"] = ceiling

    # Warm every variant once, then alternate.
    for f in variants.values():
        f(0.2)
    rates: dict[str, list[float]] = {k: [] for k in variants}
    for r in range(args.rounds):
        for name, f in variants.items():
            rates[name].append(f(args.window))
        line = "  ".join(f"{k} {v[-1]:6.1f}" for k, v in rates.items())
        print(f"round {r + 1}: {line}  (sim s / wall s)", flush=True)
    for c in pipes:
        c.send(None)
    for proc in procs:
        proc.join()

    valid = [i for i in range(args.rounds) if rates["ceiling"][i] >= CEILING_MIN * rates["plain"][i]]
    print()
    print(f"{'variant':8s} {'median':>8s} {'min':>8s} {'max':>8s}  sim s / wall s over {args.rounds} rounds")
    for k, v in rates.items():
        print(f"{k:8s} {statistics.median(v):8.1f} {min(v):8.1f} {max(v):8.1f}")
    print()
    void = args.rounds - len(valid)
    print(f"ratios, round by round ({len(valid)} valid rounds; {void} void: ceiling below {CEILING_MIN} x plain)")
    pairs = [("ceiling", "plain"), ("vec1", "plain"), ("vec2", "plain"), ("vec2", "ceiling")]
    pairs += [(f"vec{n}", "vec2") for n in VECTOR_SIZES if n > 2]
    for a, b in pairs:
        ratios = [rates[a][i] / rates[b][i] for i in (valid if (a, b) != ("ceiling", "plain") else range(args.rounds))]
        if not ratios:
            print(f"{a:>7s} / {b:<7s}  no valid round")
            continue
        print(
            f"{a:>7s} / {b:<7s} median {statistics.median(ratios):5.2f}  "
            f"min {min(ratios):5.2f}  max {max(ratios):5.2f}"
        )


if __name__ == "__main__":
    main()
