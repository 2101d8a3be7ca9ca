#!/usr/bin/env python3
"""What each reading of the paper's printed PID, PD and PI settings predicts, on candidate plants.

    python3 bench/pid_readings.py [--seeds 2] [--plant NAME=PLANT.toml ...] [--core]

The paper prints K, T_i and T_d (§5) but not their units. A reading is a choice of
- the error's unit: millimetres or centimetres (a gain per cm is a tenth of one per mm);
- the output's unit: degrees of the servo arm, or degrees of the plate (the arm turns L/d =
  6.875 times the plate's angle on x, 5.625 on y, eq. 11-12);
- the unit of T_i and T_d: seconds, or sampling periods of 50 ms;
- with ``--core``, two readings of the law itself, each on the two unit readings that matter
  (error in mm, times in s, output in arm or plate degrees): the derivative on the Kalman
  velocity or on the change of the Kalman position over a period
  (``controller.derivative = "estimate_difference"``), and the integral's conditional
  integration alone or also emptied at each set-point step
  (``controller.integral = "reset_at_step"``).
Each reading is the law `ballplate` runs (error in mm, arm degrees out, times in s) with its
gains scaled, so every combination runs as `ballplate run --set controller.k=… --set
controller.ti=… --set controller.td=…`. Figures 7-9 run on each candidate plant over
``--seeds`` panel-noise seeds; per reading the table gives what Tables 3 and 4 say of those
rows: the settle / never-settle flags (PI and PD never settle, the PID does: 6 flags, settling
on at least half the seeds), the PID's average settling times against 3.75 / 4.5 s, its
overshoot (§5: "significant overshoot is present"), and the ISE sums against Table 3 as the
mean |log(twin / paper)|. The binary is cargo's (`cargo build --release -p ballplate`;
``BALLPLATE_BIN`` overrides it).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import itertools
import math
import os
import statistics

from cargo_bins import BALLPLATE, binaries, run_json

# Printed settings (§5): K per axis, T_i, T_d (None: no integral / no derivative).
PRINTED = {
    "pi": ("scenes/paper/fig07_pi.toml", (0.06, 0.06), 5.0, None),
    "pd": ("scenes/paper/fig08_pd.toml", (0.09, 0.07), None, 0.6),
    "pid": ("scenes/paper/fig09_pid.toml", (0.09, 0.08), 1.5, 0.6),
}
TABLE3 = {"pi": 10087.1, "pd": 6083.6, "pid": 1321.8}
SETTLES = {"pi": False, "pd": False, "pid": True}
PID_SETTLING = (3.75, 4.5)
# Arm angle per plate angle, eq. 11-12 (small angles): L / d.
ARM_PER_PLATE = (0.165 / 0.024, 0.135 / 0.024)
TS = 0.05
PLANTS = {
    "ideal lab": "scenes/labs/ideal_lab.toml",
    "rig before": "scenes/calibrated/paper_tables.toml",
    "adopted rig": "scenes/calibrated/paper_rig.toml",
}


def readings(core=False):
    """(error, output, times, derivative, integral) of every reading the table scores."""
    if core:
        for output, derivative, integral in itertools.product(
                ("arm", "plate"), ("estimate", "estimate_difference"), ("anti_windup", "reset_at_step")):
            yield "mm", output, "s", derivative, integral
        return
    for error, output, times in itertools.product(("mm", "cm"), ("arm", "plate"), ("s", "periods")):
        yield error, output, times, "estimate", "anti_windup"


def settings(name, reading):
    """The `--set` overrides that make the law run the printed settings read as `reading`."""
    _, k, ti, td = PRINTED[name]
    error, output, times, derivative, integral = reading
    scale = [1.0, 1.0]
    if error == "cm":
        scale = [s / 10.0 for s in scale]
    if output == "plate":
        scale = [s * f for s, f in zip(scale, ARM_PER_PLATE)]
    time = TS if times == "periods" else 1.0
    out = [f"controller.k=[{k[0] * scale[0]!r}, {k[1] * scale[1]!r}]"]
    if ti is not None:
        out.append(f"controller.ti=[{ti * time!r}, {ti * time!r}]")
    if td is not None:
        out.append(f"controller.td=[{td * time!r}, {td * time!r}]")
        if derivative != "estimate":
            out.append(f'controller.derivative="{derivative}"')
    if ti is not None and integral != "anti_windup":
        out.append(f'controller.integral="{integral}"')
    return out


def run(bin_, plant, name, reading, seed):
    scene = PRINTED[name][0]
    cmd = [bin_, "run", scene, "--plant", plant, "--seed", str(seed), "--json"]
    for s in settings(name, reading):
        cmd += ["--set", s]
    return run_json(cmd)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--plant", action="append", default=[], metavar="NAME=PLANT.toml")
    ap.add_argument("--core", action="store_true",
                    help="the law's own readings (derivative, integral) in place of the units'")
    a = ap.parse_args()
    plants = dict(p.split("=", 1) for p in a.plant) if a.plant else PLANTS
    bin_ = binaries({"ballplate": BALLPLATE})["ballplate"]
    jobs = [(pn, r, c, s) for pn in plants for r in readings(a.core) for c in PRINTED for s in range(a.seeds)]
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        results = dict(zip(jobs, pool.map(lambda j: run(bin_, plants[j[0]], j[2], j[1], j[3]), jobs)))
    print("| plant | error | output | T_i, T_d | derivative on | integral | Table 4 flags right (of 6) | PID settles in (s, x / y; paper 3.75 / 4.5) | PID overshoot (%, x / y) | ISE sums PI / PD / PID (paper 10 087 / 6 084 / 1 322) | mean abs log ISE |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for pn in plants:
        for r in readings(a.core):
            flags, logs, ises = 0, [], []
            for c in PRINTED:
                runs = [results[(pn, r, c, s)] for s in range(a.seeds)]
                for axis in ("x", "y"):
                    settles = sum(m["settling_s"][axis] is not None for m in runs) * 2 >= len(runs)
                    flags += settles == SETTLES[c]
                total = statistics.mean(m["ise"]["x"] + m["ise"]["y"] for m in runs)
                ises.append(total)
                logs.append(abs(math.log(total / TABLE3[c])))
            pid = [results[(pn, r, "pid", s)] for s in range(a.seeds)]
            times = []
            for axis in ("x", "y"):
                got = [m["settling_s"][axis]["avg"] for m in pid if m["settling_s"][axis] is not None]
                times.append(f"{statistics.mean(got):.2f}" if got else "never")
            over = [statistics.mean(m["overshoot_pct"][axis] for m in pid) for axis in ("x", "y")]
            ended = {m["end"] for c in PRINTED for s in range(a.seeds) for m in [results[(pn, r, c, s)]]}
            lost = "" if ended == {"completed"} else " (a run lost the ball)"
            print(f"| {pn} | {r[0]} | {r[1]} degrees | {r[2]} | {r[3].replace('_', ' ')} | {r[4].replace('_', ' ')} | {flags}{lost} | {times[0]} / {times[1]} | "
                  f"{over[0]:.0f} / {over[1]:.0f} | {ises[0]:.0f} / {ises[1]:.0f} / {ises[2]:.0f} | "
                  f"{statistics.mean(logs):.2f} |")


if __name__ == "__main__":
    main()
