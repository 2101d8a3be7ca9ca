#!/usr/bin/env python3
"""The paper's MPC against the lag-aware MPC (`controller.lag_s`: the same horizons and weights
designed on the model with the servo's first-order lag, a Kalman filter on it), MPC1-3, on
Figure 5's scene and on the scene of large set-point steps, on a rig (`--plant`, by default the
calibrated rig `paper_rig.toml` that the paper scenes carry; its servo lag is what the
lag-aware law is given) and on the ideal lab with that lag alone. Prints a Markdown
table: mean over the seeds of ISE, settling and overshoot per axis, the MPC cost the run
achieved (J = sum of psi e^2 + lambda du^2, as in `constrained_mpc.py`: the cost both laws
minimise, on their own models), stalls, runs completed.

    cargo build --release -p ballplate
    python3 bench/lag_aware_mpc.py [--seeds 0 1 2 3] [--plant FILE]

Every run goes through `ballplate run` on the same scene, plant and seed.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import tempfile
import tomllib

from constrained_mpc import ROOT, achieved, run, target_dir

SCENES = {
    "Figure 5": "scenes/paper/fig05_mpc3.toml",
    "large steps": "scenes/studies/mpc3_large_steps.toml",
}
# The default rig: the plant every paper scene carries.
RIG = "scenes/calibrated/paper_rig.toml"


def rig_lag(rig: str) -> list[float]:
    """The rig's servo lag [x, y], s."""
    with open(ROOT / rig, "rb") as f:
        lag = tomllib.load(f)["plant"]["servo"]["lag_s"]
    return lag if isinstance(lag, list) else [lag, lag]


def mean_of(runs: list[dict], key: str) -> str:
    """'x / y' means over the runs, or '—' when a run has no value (it never settles)."""
    cells = []
    for axis in ("x", "y"):
        values = []
        for r in runs:
            v = r[key]
            if key == "settling_s":
                v = v[axis]["avg"] if v[axis] is not None else None
            else:
                v = v[axis]
            values.append(v)
        cells.append("—" if None in values else f"{statistics.mean(values):.{2 if key == 'settling_s' else 0}f}")
    return " / ".join(cells)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    p.add_argument("--plant", default=RIG, help="the rig: a plant file (plant.* keys)")
    args = p.parse_args()
    cli = target_dir() / "release" / "ballplate"
    if not os.access(cli, os.X_OK):
        raise SystemExit(f"{cli}: not built (see the command in this script's docstring)")
    lag = rig_lag(args.plant)
    lag_set = f"controller.lag_s=[{lag[0]}, {lag[1]}]"
    labs = {
        pathlib.Path(args.plant).stem: ["--plant", args.plant],
        "ideal lab + the rig's lag": ["--plant", "scenes/labs/ideal_lab.toml",
                                      "--set", f"plant.servo.lag_s=[{lag[0]}, {lag[1]}]"],
    }
    print(f"Servo lag given to the lag-aware law: {lag[0]:.4f} / {lag[1]:.4f} s; seeds {args.seeds}.\n")
    print("| scene | plant | preset | law | ISE x / y | settling s x / y | overshoot % x / y | J achieved | stalls | completed |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="ballplate-lag-study-") as tmp:
        table(cli, args, labs, lag_set, pathlib.Path(tmp))


def table(cli, args, labs: dict, lag_set: str, tmp: pathlib.Path) -> None:
    """The table's rows; each run's CSV under `tmp` for its achieved cost."""
    for scene_name, scene in SCENES.items():
        for lab_name, lab in labs.items():
            for preset in ("mpc1", "mpc2", "mpc3"):
                d = run([str(cli), "design", preset, "--json"])
                for law, extra in (("paper's", []), ("lag-aware", ["--set", lag_set])):
                    runs, costs = [], []
                    for seed in args.seeds:
                        path = tmp / f"{preset}_{seed}.csv"
                        runs.append(run([str(cli), "run", scene, *lab, "--seed", str(seed), "--json",
                                         "--set", f"controller.preset={preset}", *extra,
                                         "--csv", str(path)]))
                        costs.append(achieved(path, d["psi"], d["lambda"], 20.0)[0])
                    done = [r for r in runs if r["end"] == "completed"]
                    cells = [mean_of(done, k) for k in ("ise", "settling_s", "overshoot_pct")] if done else ["—"] * 3
                    stalls = statistics.mean(r["stalls"] for r in done) if done else float("nan")
                    print(f"| {scene_name} | {lab_name} | {preset} | {law} | " + " | ".join(cells)
                          + f" | {statistics.mean(costs):.4f} | {stalls:.1f} | {len(done)} of {len(runs)} |")


if __name__ == "__main__":
    main()
