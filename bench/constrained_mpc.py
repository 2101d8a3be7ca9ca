#!/usr/bin/env python3
"""Explicit MPC with projection (eq. 34-36) against the MPC with its limits on every move of
the horizon, solved each period (a QP): Figure 5's scene on the calibrated rig, MPC1-3, the
arm limit u_max at the paper's 20 deg and tighter. Prints a Markdown table: ISE, settling and
overshoot per axis, the MPC cost the run achieved, J = sum over periods and axes of
psi (y_sp - y)^2 + lambda du^2 (y the true position in m, du the commanded move in rad, the
preset's psi and lambda), and the share of periods with an arm at its limit.

    cargo build --release -p ballplate
    python3 bench/constrained_mpc.py [--seed 0] [--scene FILE] [--u-max 20 10 5 3]

Both run through `ballplate run` on the same scene, plant and seed: the explicit law as the
presets fly it, the QP law with `--set controller.solver=qp`.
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

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENE = "scenes/paper/fig05_mpc3.toml"
PLANT = "scenes/calibrated/paper_rig.toml"


def target_dir() -> pathlib.Path:
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--offline"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return pathlib.Path(json.loads(meta.stdout)["target_directory"])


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
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scene", default=SCENE)
    p.add_argument("--u-max", type=float, nargs="+", default=[20, 10, 5, 3], help="arm limits, deg")
    args = p.parse_args()
    release = target_dir() / "release"
    cli = release / "ballplate"
    if not os.access(cli, os.X_OK):
        raise SystemExit(f"{cli}: not built (see the command in this script's docstring)")
    print("| preset | u_max ° | ISE x / y, explicit | ISE x / y, QP | settling s x / y, explicit | "
          "settling s x / y, QP | overshoot % x / y, explicit | overshoot % x / y, QP | "
          "J achieved, explicit | J achieved, QP | periods at a limit, explicit | QP |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="ballplate-qp-study-") as tmp:
        table(cli, args, pathlib.Path(tmp))


def table(cli: pathlib.Path, args: argparse.Namespace, out: pathlib.Path) -> None:
    """The table's rows, the runs' CSVs written under `out`."""
    for preset in ("mpc1", "mpc2", "mpc3"):
        d = run([str(cli), "design", preset, "--json"])
        psi, lam = d["psi"], d["lambda"]
        for u_max in args.u_max:
            common = [args.scene, "--plant", PLANT, "--seed", str(args.seed), "--json",
                      "--set", f"controller.preset={preset}", "--set", f"constraints.u_max_deg={u_max}"]
            ex_csv, qp_csv = out / f"{preset}_{u_max}_ex.csv", out / f"{preset}_{u_max}_qp.csv"
            ex = run([str(cli), "run", *common, "--csv", str(ex_csv)])
            qp = run([str(cli), "run", *common, "--set", "controller.solver=qp", "--csv", str(qp_csv)])
            (jx, lx), (jq, lq) = (achieved(c, psi, lam, u_max) for c in (ex_csv, qp_csv))

            def pair(d: dict, key: str) -> str:
                v = d[key]
                if key == "settling_s":
                    if v["x"] is None or v["y"] is None:
                        return "—"
                    return f"{v['x']['avg']:.2f} / {v['y']['avg']:.2f}"
                return f"{v['x']:.1f} / {v['y']:.1f}"

            cells = [pair(d, k) for k in ("ise", "settling_s", "overshoot_pct") for d in (ex, qp)]
            cells += [f"{jx:.4f}", f"{jq:.4f}", f"{100 * lx:.1f} %", f"{100 * lq:.1f} %"]
            print(f"| {preset} | {u_max:g} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
