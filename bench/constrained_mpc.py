#!/usr/bin/env python3
"""Explicit MPC with projection (eq. 34-36) against the MPC with its limits on every move of
the horizon, solved each period (a QP): Figure 5's scene on the calibrated rig, MPC1-3, the
arm limit u_max at the paper's 20 deg and tighter. Prints a Markdown table.

    cargo build --release -p ballplate
    python3 bench/constrained_mpc.py [--seed 0]

Both run through `ballplate run` on the same scene, plant and seed: the explicit law as the
presets fly it, the QP law with `--set controller.solver=qp`.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess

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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    release = target_dir() / "release"
    cli = release / "ballplate"
    if not os.access(cli, os.X_OK):
        raise SystemExit(f"{cli}: not built (see the command in this script's docstring)")
    print("| preset | u_max ° | ISE x / y, explicit | ISE x / y, QP | settling s x / y, explicit | "
          "settling s x / y, QP | overshoot % x / y, explicit | overshoot % x / y, QP |")
    print("|---|---|---|---|---|---|---|---|")
    for preset in ("mpc1", "mpc2", "mpc3"):
        for u_max in (20, 10, 5, 3):
            common = [SCENE, "--plant", PLANT, "--seed", str(args.seed), "--json",
                      "--set", f"controller.preset={preset}", "--set", f"constraints.u_max_deg={u_max}"]
            ex = run([str(cli), "run", *common])
            qp = run([str(cli), "run", *common, "--set", "controller.solver=qp"])

            def pair(d: dict, key: str) -> str:
                v = d[key]
                if key == "settling_s":
                    if v["x"] is None or v["y"] is None:
                        return "—"
                    return f"{v['x']['avg']:.2f} / {v['y']['avg']:.2f}"
                return f"{v['x']:.1f} / {v['y']:.1f}"

            cells = [pair(d, k) for k in ("ise", "settling_s", "overshoot_pct") for d in (ex, qp)]
            print(f"| {preset} | {u_max} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
