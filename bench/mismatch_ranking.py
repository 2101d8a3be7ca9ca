#!/usr/bin/env python3
"""The model-mismatch study's ranking over the plausible rigs.

The study (scenes/studies/README.md, "Model mismatch") ran the ten presets on one plant, with
the servo arm from 0.7 to 1.3 times the 24 mm the controllers were designed for, and ranked
them: LQR2 degrades first (below the design's gain it settles in no run), PD and PID lose the
most ISE, while LQR3, MPC3 and MPC1 still settle in every run at x 0.7. This script asks how
often each of those sentences holds on a rig the data leave plausible. It reads two
comparisons of the same laws over the same rig set, one at the design's arm and one at the
shorter arm (`ballplate compare ... --set plant.linkage.arm_m=...`), pairs their runs case by
case (rig and seed), and gives each claim's weighted share of cases with Wilson's 90 %
interval on Kish's effective number of cases, as `ballplate compare` does.

  python3 bench/mismatch_ranking.py out/r_mismatch_0.024 out/r_mismatch_0.0168 [--model NAME]

`--model` keeps that model's rigs only, each weighing the same: the verdict of a set made by
another rule that keeps only that model (`ballplate rigs --rule ledger` keeps the slow-noise
model, with the same draws).
"""

import argparse
import csv
import json
import math
import sys
from pathlib import Path

Z90 = 1.6448536269514722


def load(folder: Path):
    c = json.loads((folder / "compare.json").read_text())
    with open(folder / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    laws = [law["spec"] for law in c["laws"]]
    weight = {r["rig"]: r["weight"] for r in c["rigs"]}
    model = {r["rig"]: r["model"] for r in c["rigs"]}
    runs = {}
    for r in rows:
        settles = r["end"] == "completed" and r["settling_x_avg_s"] != "" and r["settling_y_avg_s"] != ""
        ise = float(r["ise"]) if r["end"] == "completed" and r["ise"] != "" else math.inf
        runs[(int(r["rig"]), int(r["seed"]), r["spec"])] = (settles, ise)
    return laws, weight, model, runs, c


def wilson(p: float, n: float):
    if n <= 0:
        return (0.0, 1.0)
    d = 1 + Z90**2 / n
    centre = (p + Z90**2 / (2 * n)) / d
    half = Z90 * math.sqrt(p * (1 - p) / n + Z90**2 / (4 * n * n)) / d
    return (max(0.0, centre - half), min(1.0, centre + half))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("nominal", type=Path, help="the comparison at the design's arm")
    ap.add_argument("reduced", type=Path, help="the same comparison at the shorter arm")
    ap.add_argument("--model", help="keep this model's rigs only, each weighing the same")
    a = ap.parse_args()
    laws, weight, model, nominal, cn = load(a.nominal)
    laws_r, weight_r, _, reduced, cr = load(a.reduced)
    if laws != laws_r or weight != weight_r or cn["rig_set"] != cr["rig_set"]:
        print(f"{a.reduced}: not the same laws and rig set as {a.nominal}", file=sys.stderr)
        return 2
    need = ["pd", "pid", "lqr2", "lqr3", "mpc1", "mpc3"]
    missing = [n for n in need if n not in laws]
    if missing:
        print(f"{a.nominal}: the comparison lacks the laws {', '.join(missing)}", file=sys.stderr)
        return 2
    rigs = sorted(weight)
    if a.model:
        rigs = [r for r in rigs if model[r] == a.model]
        if not rigs:
            print(f"{a.nominal}: no rig of model {a.model}", file=sys.stderr)
            return 2
    seeds = sorted({s for (_, s, _) in nominal})
    cases = [(r, s, 1.0 if a.model else weight[r] / len(seeds)) for r in rigs for s in seeds]
    total = sum(w for *_, w in cases)
    kish = total**2 / sum(w * w for *_, w in cases)

    def share(test):
        p = sum(w for r, s, w in cases if test(r, s)) / total
        lo, hi = wilson(p, kish)
        return f"{p:.3f} ({lo:.3f}-{hi:.3f})"

    def change(r, s, law):
        return reduced[(r, s, law)][1] / nominal[(r, s, law)][1] - 1

    print(f"{len(rigs)} rigs x {len(seeds)} seeds ({a.model or 'the set'}'s weights), "
          f"Kish's effective cases {kish:.0f}; laws {', '.join(laws)}\n")
    def rank(r, s, law):
        """1 for the largest ISE rise of the laws on this case."""
        ranked = sorted(laws, key=lambda other: change(r, s, other), reverse=True)
        return ranked.index(law) + 1

    print("| preset | settles at the design's arm | settles at the shorter arm "
          "| ISE rise, weighted median | the largest rise of all | mean rank of its rise |")
    print("|---|---|---|---|---|---|")
    for law in laws:
        changes = sorted((change(r, s, law), w) for r, s, w in cases)
        acc, median = 0.0, changes[-1][0]
        for c, w in changes:
            acc += w
            if acc >= total / 2:
                median = c
                break
        mean_rank = sum(w * rank(r, s, law) for r, s, w in cases) / total
        print(f"| {law} | {share(lambda r, s: nominal[(r, s, law)][0])} "
              f"| {share(lambda r, s: reduced[(r, s, law)][0])} | {100 * median:+.1f} % "
              f"| {share(lambda r, s: rank(r, s, law) == 1)} | {mean_rank:.2f} |")

    def settles(runs, r, s, law):
        return runs[(r, s, law)][0]

    def lqr2_loses_settling(r, s):
        return settles(nominal, r, s, "lqr2") and not settles(reduced, r, s, "lqr2")

    def others_settle(r, s):
        return all(settles(reduced, r, s, law) for law in ["lqr3", "mpc1", "mpc3"])

    def two_largest(r, s):
        return {law for law in laws if rank(r, s, law) <= 2}

    def two_smallest(r, s):
        return {law for law in laws if rank(r, s, law) >= len(laws) - 1}

    print("\n| the study's sentence (at the shorter arm) | weighted share of cases (90 %) |")
    print("|---|---|")
    print(f"| LQR2 settles at the design's arm and not at the shorter one | {share(lqr2_loses_settling)} |")
    print(f"| LQR3, MPC1 and MPC3 all still settle | {share(others_settle)} |")
    print(f"| both: LQR2 degrades first | {share(lambda r, s: lqr2_loses_settling(r, s) and others_settle(r, s))} |")
    print(f"| PD and PID lose the most ISE (the two largest rises of the {len(laws)}) | {share(lambda r, s: two_largest(r, s) == {'pd', 'pid'})} |")
    print(f"| MPC1 and MPC3 lose the least ISE (the two smallest rises) | {share(lambda r, s: two_smallest(r, s) == {'mpc1', 'mpc3'})} |")
    print(f"| LQR2's ISE rises more than LQR3's | {share(lambda r, s: change(r, s, 'lqr2') > change(r, s, 'lqr3'))} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
