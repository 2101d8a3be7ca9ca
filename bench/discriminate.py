#!/usr/bin/env python3
"""Which run on the rig would tell the fitted models apart.

    python3 bench/discriminate.py [--seeds N] PLANT.toml [PLANT.toml ...]

Each PLANT is a fitted plant fragment (`scenes/calibrated/*.toml`, or `scenes/labs/ideal_lab.toml`
for the unfitted lab). Every experiment below runs on every plant over N panel-noise seeds
(default 4). Per experiment: each model's mean ISE (x + y) ± its standard deviation over the
seeds and the share of axes with set-point changes that settle (or when the ball left the plate,
on the seeds it did: a sum over a run cut short says nothing); then, over the models whose runs
all completed, how far apart the predictions lie, as the factor between the largest mean and the smallest (the calibration's own
unit: a factor e costs 1) and in noise widths, (largest - smallest) / the pooled standard
deviation over the seeds. The twin's panel noise is all that the seeds vary, so the noise widths
overstate what one run on the rig, with its own run-to-run spread, would resolve; the factor
does not depend on it.

The experiments are the calibration's candidates (`scenes/calibration/candidates/`), MPC3 on
Figure 5's scene (fitted already, for scale) and the cascade of `crates/lqi/examples/
custom_controller.rs` on the same scene: a stiff law the twin rewards and the rig evidently did
not. The binaries are cargo's: `cargo build --release -p ballplate -p ballplate-lqi --examples`
first (`BALLPLATE_BIN` and `CUSTOM_CONTROLLER_BIN` override them).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys

from cargo_bins import BALLPLATE, CUSTOM_CONTROLLER, binaries, run_json

# (label, law, scene, metric): the metric is the ISE (x + y), or for a run without set-point
# steps the steady error (x + y, mm).
EXPERIMENTS = [
    ("MPC3, Figure 5's scene", "run", "scenes/paper/fig05_mpc3.toml", "ise"),
    ("the cascade, Figure 5's scene", "cascade", "scenes/paper/fig05_mpc3.toml", "ise"),
    ("PID, 60 mm steps (candidate)", "run", "scenes/calibration/candidates/pid_wide_steps.toml", "ise"),
    ("MPC3, 10 mm steps (candidate)", "run", "scenes/calibration/candidates/mpc3_small_steps.toml", "ise"),
    ("LQR2 holding the centre (candidate), steady error mm", "run",
     "scenes/calibration/candidates/lqr2_hold_centre.toml", "steady_error_mm"),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plants", nargs="+")
    ap.add_argument("--seeds", type=int, default=4)
    a = ap.parse_args()
    for plant in a.plants:
        if not os.path.isfile(plant):
            raise SystemExit(f"{plant}: no such plant file")
    bins = binaries({"run": BALLPLATE, "cascade": CUSTOM_CONTROLLER})

    names = [os.path.splitext(os.path.basename(p))[0] for p in a.plants]
    print("| experiment | " + " | ".join(f"`{n}`" for n in names) + " | largest / smallest, noise widths |")
    print("|---|" + "---|" * (len(names) + 1))
    for label, kind, scene, metric in EXPERIMENTS:
        cells, means, variances = [], [], []
        for plant in a.plants:
            values, settled, off = [], [], []
            for seed in range(a.seeds):
                if kind == "run":
                    cmd = [bins["run"], "run", scene, "--plant", plant, "--seed", str(seed), "--json"]
                else:
                    cmd = [bins["cascade"], scene, "--law", "cascade", "--plant", plant, "--seed", str(seed), "--json"]
                m = run_json(cmd)
                if m["end"] != "completed":  # a sum over a run cut short says nothing
                    off.append(m["duration_s"])
                    continue
                values.append(m[metric]["x"] + m[metric]["y"])
                for axis in ("x", "y"):
                    if m["settling_each_s"][axis]:  # an axis with set-point changes
                        settled.append(m["settling_s"][axis] is not None)
            if off:
                cells.append(f"off the plate at {statistics.mean(off):.1f} s ({len(off)} of {a.seeds})")
                continue
            means.append(statistics.mean(values))
            variances.append(statistics.variance(values) if len(values) > 1 else 0.0)
            share = f", {100 * sum(settled) / len(settled):.0f} %" if settled else ""
            digits = 0 if metric == "ise" else 2
            sd = statistics.stdev(values) if len(values) > 1 else 0.0
            cells.append(f"{statistics.mean(values):.{digits}f} ± {sd:.{digits}f}{share}")
        if len(means) < 2:
            print(f"| {label} | " + " | ".join(cells) + " | – |")
            continue
        pooled = statistics.mean(variances) ** 0.5
        spread = max(means) - min(means)
        if spread < 1e-6:  # every model predicts the same (a ball that never starts to roll)
            factor, sep = 1.0, 0.0
        else:
            sep = spread / pooled if pooled > 0 else float("inf")
            # A model that predicts 0 (the ball never leaves the centre) against one that does not.
            factor = max(means) / min(means) if min(means) > 1e-6 * max(means) else float("inf")
        shown = "∞" if factor == float("inf") else f"{factor:.2f}"
        print(f"| {label} | " + " | ".join(cells) + f" | {shown}, {sep:.0f} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
