"""What the training recipes share: the scene and the calibrated rig they train and judge on,
the rig's 90 % intervals the episodes draw their plants from, Figure 5's ISE of a policy file,
and the learning curve's files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import ballplate

ROOT = Path(__file__).resolve().parents[3]
SCENE = ROOT / "scenes/paper/fig05_mpc3.toml"
RIG = ROOT / "scenes/calibrated/paper_rig.toml"
REPORT = ROOT / "scenes/calibrated/paper_rig_report.json"
RIG_NAME = "scenes/calibrated/paper_rig.toml + its 90 % intervals"


def rig_intervals() -> dict[str, tuple[float, float]]:
    """The calibrated rig's 90 % intervals: the plants the training draws from."""
    with open(REPORT) as f:
        return {k: (float(lo), float(hi)) for k, (lo, hi) in json.load(f)["intervals"].items()}


def figure5_ise(path: Path | None, seed: int = 0) -> tuple[float, bool]:
    """Figure 5's scene on the calibrated rig flown by the policy file at ``path`` (MPC3 when
    None): ISE x + y, completed."""
    overrides = {} if path is None else {"controller.policy": str(path)}
    m = ballplate.run(SCENE, plant=RIG, seed=seed, set=overrides).metrics
    return float(m["ise"]["x"] + m["ise"]["y"]), m["end"] == "completed"


def write_curve(out: Path, header: list[str], rows: list[tuple], final: dict, title: str,
                x: int, y: int, ise: int, mpc3_ise: float) -> None:
    """``OUT/final.json``, ``OUT/curve.csv`` and, when matplotlib is there, ``OUT/curve.png``:
    column ``y`` (the return) and ``ise`` (Figure 5's ISE) against column ``x`` (wall time)."""
    (out / "final.json").write_text(json.dumps(final, indent=1))
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    col = lambda k: [float(r[k]) for r in rows]
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax[0].plot(col(x), col(y), "o-")
    ax[0].set_ylabel(header[y].replace("_", " "))
    ax[1].plot(col(x), col(ise), "o-", label="policy")
    ax[1].axhline(mpc3_ise, color="grey", ls="--", label="MPC3 (same scene, rig, seed)")
    ax[1].set_yscale("log")
    ax[1].set_ylabel("Figure 5 ISE x+y (cm²·sample)")
    ax[1].set_xlabel("wall time (s)")
    ax[1].legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=100)
