#!/usr/bin/env python3
"""Explicit MPC with projection (eq. 34-36) against another MPC law on the same runs: by default
the MPC with its limits on every move of the horizon, solved each period (a QP); with
`--against nonlinear` the MPC that predicts with the uncut model (eq. 9-12). Figure 5's scene
on a plant (`--plant`, by default the calibrated rig `paper_rig.toml` that the paper scenes
carry; `scenes/studies/README.md` also gives the rig before, `paper_tables.toml`), MPC1-3, the
arm limit u_max at the paper's 20 deg and tighter, and
optionally a limit on the move per period. Prints a Markdown table: ISE, settling and
overshoot per axis, the MPC cost the run achieved, J = sum over periods and axes of
psi (y_sp - y)^2 + lambda du^2 (y the true position in m, du the commanded move in rad, the
preset's psi and lambda), and the share of periods with an arm at its limit. With several
seeds, each cell is the mean over the seeds (a settling time only where every seed settles).

    cargo build --release -p ballplate
    python3 bench/constrained_mpc.py [--seeds 0 1 2] [--scene FILE] [--plant FILE]
        [--u-max 20 10 5 3] [--du-max DEG] [--against qp|nonlinear] [--presets mpc1 mpc2 mpc3]

Both run through `ballplate run` on the same scene, plant and seed: the explicit law as the
presets fly it, the other with `--set controller.solver=qp` or
`--set controller.prediction=nonlinear`.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import pathlib
import subprocess
import tempfile

from cargo_bins import target_dir

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENE = "scenes/paper/fig05_mpc3.toml"
# The default rig: the plant every paper scene carries.
PLANT = "scenes/calibrated/paper_rig.toml"
# The law compared with the explicit one: its name in the table, the key that selects it.
AGAINST = {"qp": ("QP", "controller.solver=qp"), "nonlinear": ("nonlinear", "controller.prediction=nonlinear")}


def run(cmd: list[str]) -> dict:
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def achieved(csv_path: pathlib.Path, psi: list[float], lam: list[float], u_max_deg: float) -> tuple[float, float]:
    """The run's realised MPC cost J and the share of periods with an arm at +-u_max."""
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    cost, at_limit = 0.0, 0
    prev = [0.0, 0.0]
    for r in rows:
        u = [float(r["u1_cmd_deg"]), float(r["u2_cmd_deg"])]
        for a, (sp, y) in enumerate((("x_sp_mm", "x_true_mm"), ("y_sp_mm", "y_true_mm"))):
            e = (float(r[sp]) - float(r[y])) * 1e-3
            du = math.radians(u[a] - prev[a])
            cost += psi[a] * e * e + lam[a] * du * du
        at_limit += any(abs(v) >= u_max_deg - 1e-6 for v in u)
        prev = u
    return cost, at_limit / max(len(rows), 1)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--scene", default=SCENE)
    p.add_argument("--plant", default=PLANT, help="plant file (plant.* keys) every run takes")
    p.add_argument("--u-max", type=float, nargs="+", default=[20, 10, 5, 3], help="arm limits, deg")
    p.add_argument("--du-max", type=float, default=None, help="limit on the move per period, deg (unset: none)")
    p.add_argument("--against", choices=sorted(AGAINST), default="qp")
    p.add_argument("--presets", nargs="+", default=["mpc1", "mpc2", "mpc3"])
    args = p.parse_args()
    name = AGAINST[args.against][0]
    release = target_dir() / "release"
    cli = release / "ballplate"
    if not os.access(cli, os.X_OK):
        raise SystemExit(f"{cli}: not built (see the command in this script's docstring)")
    print(f"| preset | u_max ° | ISE x / y, explicit | ISE x / y, {name} | settling s x / y, explicit | "
          f"settling s x / y, {name} | overshoot % x / y, explicit | overshoot % x / y, {name} | "
          f"J achieved, explicit | J achieved, {name} | periods at a limit, explicit | {name} |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="ballplate-qp-study-") as tmp:
        table(cli, args, pathlib.Path(tmp))


def mean_cells(runs: list[dict], csvs: list[pathlib.Path], psi, lam, u_max: float) -> list[str]:
    """The cells of one law's runs over the seeds: ISE, settling, overshoot, J, share at a limit."""
    def pair(key: str) -> str:
        if key == "settling_s":
            if any(r[key]["x"] is None or r[key]["y"] is None for r in runs):
                return "—"
            return " / ".join(f"{sum(r[key][a]['avg'] for r in runs) / len(runs):.2f}" for a in "xy")
        return " / ".join(f"{sum(r[key][a] for r in runs) / len(runs):.1f}" for a in "xy")

    costs = [achieved(c, psi, lam, u_max) for c in csvs]
    return [pair("ise"), pair("settling_s"), pair("overshoot_pct"),
            f"{sum(j for j, _ in costs) / len(costs):.4f}", f"{100 * sum(l for _, l in costs) / len(costs):.1f} %"]


def table(cli: pathlib.Path, args: argparse.Namespace, out: pathlib.Path) -> None:
    """The table's rows, the runs' CSVs written under `out`."""
    other = AGAINST[args.against][1]
    for preset in args.presets:
        d = run([str(cli), "design", preset, "--json"])
        psi, lam = d["psi"], d["lambda"]
        for u_max in args.u_max:
            limits = ["--set", f"constraints.u_max_deg={u_max}"]
            if args.du_max is not None:
                limits += ["--set", f"constraints.du_max_deg={args.du_max}"]
            laws: dict[str, tuple[list[dict], list[pathlib.Path]]] = {"ex": ([], []), "other": ([], [])}
            for seed in args.seeds:
                common = [args.scene, "--plant", args.plant, "--seed", str(seed), "--json",
                          "--set", f"controller.preset={preset}", *limits]
                for law, extra in (("ex", []), ("other", ["--set", other])):
                    path = out / f"{preset}_{u_max}_{seed}_{law}.csv"
                    laws[law][0].append(run([str(cli), "run", *common, *extra, "--csv", str(path)]))
                    laws[law][1].append(path)
            ex, ot = (mean_cells(*laws[k], psi, lam, u_max) for k in ("ex", "other"))
            cells = [c for pair in zip(ex, ot) for c in pair]
            print(f"| {preset} | {u_max:g} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
