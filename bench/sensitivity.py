#!/usr/bin/env python3
"""A grid of scene keys on a fitted plant, scored against Tables 3 and 4 as the calibration does.

    python3 bench/sensitivity.py --plant PLANT.toml --grid KEY=V1,V2,... [--grid ...] [--seeds 4]

Every combination of the ``--grid`` values (their cartesian product, in the order given) runs
`ballplate replay` over ``--seeds`` panel-noise seeds, plus the cascade of
`crates/lqi/examples/custom_controller.rs` (u = −5 (x − x_sp) − 2.5 ẋ per axis) on Figure 5's
scene. Per cell:

- Table 3's ISE as mean |log(twin / paper)| over its 18 cells;
- Table 4's 18 settle / never-settle flags by the point prediction (settles on at least half the
  seeds) and by the Brier score of the shares;
- the settling times as the geometric mean of twin / paper where both settle (below 1: the twin
  settles faster than the rig);
- the cascade's ISE (x + y) against MPC3's on Figure 5's scene: on the rig MPC3 was the best of
  ten tuned laws, so a plant where the cascade wins is easier than the rig in that respect.

A grid tells whether a mechanism can move the predictions at all, and which way, at the cost of
a replay per cell (seconds), before a fit (half an hour) is worth running. The binaries are
cargo's: `cargo build --release -p ballplate -p ballplate-lqi --examples` (``BALLPLATE_BIN`` and
``CUSTOM_CONTROLLER_BIN`` override them).
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import statistics
import sys
import tempfile

from cargo_bins import BALLPLATE, CUSTOM_CONTROLLER, binaries, run_json

AXES = ("x", "y")
FIG05 = "scenes/paper/fig05_mpc3.toml"


def replay(bin_: str, plant: str, seed: int, sets: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as out:
        cmd = [bin_, "replay", "--json", "--out", out, "--plant", plant, "--set", f"seed={seed}"]
        for s in sets:
            cmd += ["--set", s]
        return run_json(cmd)


def cascade_ise(bin_: str, plant: str, seed: int, sets: list[str]) -> float | None:
    """The cascade's ISE (x + y) on Figure 5's scene; None when the ball left the plate."""
    cmd = [bin_, FIG05, "--law", "cascade", "--plant", plant, "--seed", str(seed), "--json"]
    for s in sets:
        cmd += ["--set", s]
    m = run_json(cmd)
    return m["ise"]["x"] + m["ise"]["y"] if m["end"] == "completed" else None


def score(runs: list[dict]) -> dict:
    """Scores the replays of one cell (one per seed) against the paper."""
    paper = {p["controller"]: p for p in runs[0]["paper"]}
    ise_err, flags_right, brier, ratios, settles = [], 0, [], [], 0
    for c, p in paper.items():
        mine = [next(r for r in rep["runs"] if r["controller"] == c) for rep in runs]
        for a in AXES:
            ise = statistics.mean(r["ise"][a] for r in mine)
            ise_err.append(abs(math.log(ise / p["ise"][a])))
            observed = p["settling_s"] is not None and p["settling_s"][a] is not None
            times = [r["settling_s"][a]["avg"] for r in mine if r["settling_s"][a] is not None]
            share = len(times) / len(mine)
            flags_right += (share >= 0.5) == observed
            brier.append((share - float(observed)) ** 2)
            settles += share >= 0.5
            if observed and share >= 0.5:
                ratios.append(statistics.mean(times) / p["settling_s"][a]["avg"])
    mpc3 = [next(r for r in rep["runs"] if r["controller"] == "mpc3") for rep in runs]
    return {
        "ise_log_err": statistics.mean(ise_err),
        "flags_right": flags_right,
        "brier": statistics.mean(brier),
        "settles": settles,
        "settling_ratio": math.exp(statistics.mean(math.log(r) for r in ratios)) if ratios else float("nan"),
        "cells": len(ratios),
        "mpc3_ise": statistics.mean(r["ise"]["x"] + r["ise"]["y"] for r in mpc3),
    }


def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    grid = []
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or not key or not values:
            raise SystemExit(f"--grid {item!r}: expected KEY=V1,V2,...")
        grid.append((key, values.split(",")))
    return grid


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", required=True,
                    help="a fitted plant fragment (scenes/labs/ideal_lab.toml: the unfitted lab)")
    ap.add_argument("--grid", action="append", required=True, metavar="KEY=V1,V2,...")
    ap.add_argument("--seeds", type=int, default=4)
    args = ap.parse_args()
    if not os.path.isfile(args.plant):
        raise SystemExit(f"{args.plant}: no such plant file")
    grid = parse_grid(args.grid)
    bins = binaries({"replay": BALLPLATE, "cascade": CUSTOM_CONTROLLER})
    print(f"plant: `{args.plant}`; {args.seeds} seeds per cell")
    print()
    print("| " + " | ".join(f"`{k}`" for k, _ in grid) + " | Table 3 ISE \\|log error\\| | Table 4 flags right "
          "(point) | Brier of the flags | axes that settle | settling twin / paper (cells) "
          "| Figure 5: MPC3 ISE, cascade ISE |")
    print("|" + "---|" * (len(grid) + 6))
    for values in itertools.product(*(v for _, v in grid)):
        sets = [f"{k}={v}" for (k, _), v in zip(grid, values)]
        s = score([replay(bins["replay"], args.plant, seed, sets) for seed in range(args.seeds)])
        cascade = [cascade_ise(bins["cascade"], args.plant, seed, sets) for seed in range(args.seeds)]
        done = [c for c in cascade if c is not None]
        off = f" ({len(cascade) - len(done)} off the plate)" if len(done) < len(cascade) else ""
        shown = f"{statistics.mean(done):.0f}{off}" if done else "off the plate"
        print("| " + " | ".join(values) + f" | {s['ise_log_err']:.3f} | {s['flags_right']} of 18 "
              f"| {s['brier']:.3f} | {s['settles']} | {s['settling_ratio']:.2f} ({s['cells']}) "
              f"| {s['mpc3_ise']:.0f}, {shown} |", flush=True)


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        sys.exit(130)
