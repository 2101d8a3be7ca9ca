#!/usr/bin/env python3
"""The paper's ledger on a plant over a grid of scene keys: which signal claims each point holds.

    python3 bench/ledger_grid.py --plant scenes/calibrated/paper_tables.toml \\
        --grid plant.panel.hum_counts=0,10,20,40 --grid kalman.sigma_position_mm=0.4,1,2 \\
        [--set plant.panel.hum_hz=50.05] [--seed 0]

Each point of the grid (every combination of the ``--grid`` values, the ``--set`` keys on
top) is one ``ballplate replay --plant P --json`` (the nine figures and the ledger's variant
runs, about 5 s). One Markdown row per point: the signal claims held (of those the ledger
marks as claims a plant model must not break), the table claims (the nine of Tables 3-4 and
§5), all claims, and what each broken signal claim measured. The binary is cargo's (``cargo
build --release -p ballplate``; ``BALLPLATE_BIN`` overrides it).
"""

from __future__ import annotations

import argparse
import itertools
import tempfile

from cargo_bins import BALLPLATE, binaries, run_json


def grid_axis(text: str) -> tuple[str, list[str]]:
    key, sep, values = text.partition("=")
    if not sep or not key or not values:
        raise argparse.ArgumentTypeError(f"--grid {text!r}: expected KEY=V1,V2,...")
    return key, values.split(",")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", required=True, help="plant file (plant.* keys)")
    ap.add_argument("--grid", type=grid_axis, action="append", default=[],
                    help="KEY=V1,V2,...: one axis of the grid (repeatable)")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE on every point")
    args = ap.parse_args()
    ballplate = binaries({"ballplate": BALLPLATE})["ballplate"]
    keys = [k for k, _ in args.grid]
    head = " | ".join(keys)
    print(f"| {head} | signal claims | table claims | all | signal claims broken |")
    print("|" + "---|" * (len(keys) + 4))
    with tempfile.TemporaryDirectory() as out:
        for values in itertools.product(*(v for _, v in args.grid)):
            sets = args.set + [f"{k}={v}" for k, v in zip(keys, values)]
            cmd = [ballplate, "replay", "--plant", args.plant, "--out", out, "--json"]
            for s in sets:
                cmd += ["--set", s]
            ledger = run_json(cmd)["ledger"]
            signal = [e for e in ledger if e["signal"]]
            table = [e for e in ledger if not e["signal"] and e["runs"] == "figures"]
            broken = "; ".join(f"{e['controller']} {e['claim'][:50]}: {e['measured']}"
                               for e in signal if not e["holds"])
            held = lambda es: sum(e["holds"] for e in es)  # noqa: E731
            print(f"| {' | '.join(values)} | {held(signal)}/{len(signal)} | "
                  f"{held(table)}/{len(table)} | {held(ledger)}/{len(ledger)} | {broken} |",
                  flush=True)


if __name__ == "__main__":
    main()
