#!/usr/bin/env python3
"""Which of the paper's claims (§5) hold on which plant?

Replays the nine paper figures over a grid of plant variants (`ballplate replay --set`, the
same change in every scene) and tabulates the replay's own verdicts: how often each claim holds
over the grid, and the plant variants that satisfy the most claims. The verdicts are the ones
`ballplate replay` prints (crates/lab/src/verdict.rs); this script only counts them.

    cargo build --release -p ballplate
    python3 bench/paper_claims.py [--binary PATH] [--out DIR] > claims.md

The grid spans values a real rig could have: rolling resistance of a steel ball on the panel's
PET film, the servo's dead band and its lag under load, a plate that is not level, and the
settling band the paper does not print.
"""

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile

GRID = {
    "plant.ball.rolling_resistance": ["0.0005", "0.001", "0.002"],
    "plant.servo.deadband_us": ["2.0", "5.0", "8.0"],
    "plant.servo.lag_s": ["0.0", "0.04", "0.08"],
    "plant.plate.level_error_rad": ["[0.0, 0.0]", "[0.001, 0.001]"],
    "metrics.settling_band_mm": ["3.0", "5.0"],
}


def replay(binary, out, values):
    # The grid varies the ideal lab (the twin's defaults), as when the results were made; the
    # paper scenes themselves now carry the calibrated rig.
    args = [binary, "replay", "--json", "--out", out, "--plant", "scenes/labs/ideal_lab.toml"]
    for key, value in values.items():
        args += ["--set", f"{key}={value}"]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"paper_claims: {' '.join(args)}: {done.stderr.strip()}")
    return json.loads(done.stdout)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(here, "..", "target"))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=os.path.join(target, "release", "ballplate"))
    parser.add_argument("--out", help="folder for the recordings (default: a temporary one)")
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="ballplate-claims-")

    keys = list(GRID)
    points = []
    for combo in itertools.product(*(GRID[k] for k in keys)):
        values = dict(zip(keys, combo))
        result = replay(args.binary, out, values)
        verdicts = {v["controller"]: v["holds"] for v in result["verdicts"]}
        points.append((values, verdicts))
        print(f"{len(points)} points", file=sys.stderr, end="\r")
    print(file=sys.stderr)

    claims = {v["controller"]: v["claim"] for v in result["verdicts"]}
    n = len(points)
    print(f"## The paper's claims over {n} plant variants\n")
    print("Grid: " + "; ".join(f"`{k}` ∈ {{{', '.join(v)}}}" for k, v in GRID.items()) + ".\n")
    print("| figure | claim | holds on |")
    print("|---|---|---|")
    for c, claim in claims.items():
        held = sum(1 for _, v in points if v.get(c))
        print(f"| {c.upper()} | {claim} | {held}/{n} |")

    best = max(sum(v.values()) for _, v in points)
    winners = [(p, v) for p, v in points if sum(v.values()) == best]
    print(f"\nAt most {best} of {len(claims)} claims hold together, on {len(winners)} variants;")
    print("the claims none of them meets:\n")
    always = [c for c in claims if all(not v[c] for _, v in winners)]
    print(", ".join(c.upper() for c in always) or "none")
    print("\n| " + " | ".join(keys) + " | fails |")
    print("|" + "---|" * (len(keys) + 1))
    for p, v in winners[:12]:
        fails = ", ".join(c.upper() for c, ok in v.items() if not ok)
        print("| " + " | ".join(p[k] for k in keys) + f" | {fails} |")
    if len(winners) > 12:
        print(f"\n({len(winners) - 12} more)")


if __name__ == "__main__":
    main()
