#!/usr/bin/env python3
"""The set-point schedule's axis balance, before physics.

Table 3's x / y ISE ratio is a property of the rig and of its schedule: the three LQRs agree on
it (0.80-0.86), and the twin has it the other way round (1.10-1.28 on the adopted rig). The
paper prints no schedule; ours (`SetpointSchedule::paper`, crates/lab/src/schedule.rs) has
steps of 15-30 mm per axis, Σ step² 3 900 mm² on x and 3 275 on y. This scales every x
set-point by one factor and every y set-point by another, replays the paper on each schedule
(`ballplate replay --set setpoints=...`), and prints the nine controllers' x / y ratios beside
the rig's, the mean |log(twin / rig)| of those ratios, and what stays of Table 3 and 4: the
geometric mean of twin / paper ISE sums, Spearman's ρ and the controllers whose settle /
never-settle matches Table 4 on both axes. Means over the panel-noise seeds.

  python3 bench/schedule_balance.py [--seeds 0,1] [--plant PLANT.toml]

The binary is cargo's (`cargo build --release -p ballplate`; BALLPLATE_BIN overrides it).
"""

import argparse
import concurrent.futures
import json
import math
import statistics
import subprocess

from cargo_bins import BALLPLATE, binaries

X_MM = [25.0, -5.0, 20.0, -10.0, 15.0, 0.0]
Y_MM = [20.0, -10.0, 15.0, -15.0, 10.0, 0.0]
HOLD_S = 10.0
# Table 3's x / y ISE per controller (the paper's rig).
RIG = {"mpc1": 1.77, "mpc2": 0.92, "mpc3": 0.49, "pi": 2.66, "pd": 0.38, "pid": 0.58,
       "lqr1": 0.84, "lqr2": 0.86, "lqr3": 0.80}
SCALES = [(1.0, 1.0), (0.9, 1.0), (1.0, 1.1), (0.9, 1.1), (0.85, 1.15), (0.8, 1.2)]


def schedule(a: float, b: float) -> str:
    steps = ", ".join(f"{{t_s = {HOLD_S * i}, x_mm = {x * a}, y_mm = {y * b}}}"
                      for i, (x, y) in enumerate(zip(X_MM, Y_MM)))
    return f'setpoints={{kind = "steps", steps = [{steps}]}}'


def replay(bin_, a, b, seed, plant):
    cmd = [bin_, "replay", "--out", f"/tmp/schedule_balance_{a}_{b}_{seed}", "--json", "--jobs", "1",
           "--set", schedule(a, b), "--set", f"seed={seed}"]
    if plant:
        cmd += ["--plant", plant]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd[:3])}: {out.stderr.strip().splitlines()[-1]}")
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1", help="panel-noise seeds, comma-separated")
    ap.add_argument("--plant", help="a plant file replayed in place of the paper scenes' rig")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    bin_ = binaries({"ballplate": BALLPLATE})["ballplate"]
    jobs = [(x, y, s) for x, y in SCALES for s in seeds]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(jobs, pool.map(lambda j: replay(bin_, *j, a.plant), jobs)))
    print("| x × | y × | Σ step² x / y, mm² | LQR1 / LQR2 / LQR3 x/y (rig 0.84 / 0.86 / 0.80) "
          "| MPC1 MPC2 MPC3 PI PD PID x/y (rig 1.77 0.92 0.49 2.66 0.38 0.58) "
          "| mean abs log(twin / rig), 9 | ISE twin/paper (gm) | ρ | Table 4's pattern, controllers right of 9 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for x, y in SCALES:
        reps = [done[(x, y, s)] for s in seeds]
        ratio = {c: statistics.mean(next(r["ise"]["x"] / r["ise"]["y"] for r in d["runs"]
                                         if r["controller"] == c) for d in reps) for c in RIG}
        paper = {p["controller"]: p["ise"]["x"] + p["ise"]["y"] for p in reps[0]["paper"]}
        gm = statistics.mean(math.exp(statistics.mean(
            math.log((r["ise"]["x"] + r["ise"]["y"]) / paper[r["controller"]]) for r in d["runs"]))
            for d in reps)
        rho = statistics.mean(d["scores"]["spearman_ise"] for d in reps)
        pattern = statistics.mean(d["scores"]["settling_pattern"]["right"] for d in reps)
        gap = statistics.mean(abs(math.log(ratio[c] / RIG[c])) for c in RIG)
        sx = sum((b - a_) ** 2 for a_, b in zip([0.0] + X_MM, X_MM)) * x * x
        sy = sum((b - a_) ** 2 for a_, b in zip([0.0] + Y_MM, Y_MM)) * y * y
        lqr = " / ".join(f"{ratio[c]:.2f}" for c in ("lqr1", "lqr2", "lqr3"))
        rest = " ".join(f"{ratio[c]:.2f}" for c in ("mpc1", "mpc2", "mpc3", "pi", "pd", "pid"))
        print(f"| {x} | {y} | {sx:.0f} / {sy:.0f} | {lqr} | {rest} | {gap:.2f} | {gm:.2f} | {rho:.2f} | {pattern:.1f} |")


if __name__ == "__main__":
    main()
