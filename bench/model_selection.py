#!/usr/bin/env python3
"""Model selection on held-out data: for each calibration report fitted on Table 3 alone, how
well the fitted twin predicts Table 4, which it never saw (weight 0).

    python3 bench/model_selection.py REPORT.json [REPORT.json ...]

Each REPORT is what `ballplate calibrate FILE --out DIR` writes (`DIR/*_report.json`). Per
report (one row): the parameters fitted and how many sit at a bound of their range (within 1 %
of it); Table 4's 18 settle / never-settle flags right by the point prediction at the fit; the
Brier score of those flags by the predicted shares (the share of the plausible plants, those
inside the 90 % intervals, that settle: a proper score, lower is better, 0.25 for a coin); the
mean |log(twin / paper)| of the average settling times where both settle; the Spearman ρ of
Table 3's nine ISE sums at the fit; and the three LQRs' x / y ISE balance against the rig's
(Table 3: 0.84, 0.86, 0.80), as the largest |twin ratio / rig ratio − 1| of the three.
"""

from __future__ import annotations

import json
import math
import statistics
import sys


def row(path: str) -> str:
    with open(path) as f:
        r = json.load(f)
    flags = [t for t in r["targets"] if t["held_out"] and t["metric"].startswith("settles.")]
    right = sum(t["measured"] == t["observed"] for t in flags)
    brier = statistics.mean(
        ((t["predicted"]["share_true"] if t["predicted"]["share_true"] is not None else float(t["measured"]))
         - float(t["observed"])) ** 2
        for t in flags
    )
    times = [t for t in r["targets"] if t["held_out"] and t["metric"].startswith("settling_avg.")
             and isinstance(t["measured"], (int, float)) and t["observed"]]
    log_err = statistics.mean(abs(math.log(t["measured"] / t["observed"])) for t in times) if times else float("nan")
    at_bound = []
    for p in r["parameters"]:
        lo, hi, v = p["min"], p["max"], r["fitted"][p["key"]]
        if min(v - lo, hi - v) <= 0.01 * (hi - lo):
            at_bound.append(f"`{p['key'].removeprefix('plant.')}` {v:.4g}")
    ise = {(t["scene"], t["metric"]): t for t in r["targets"] if t["metric"].startswith("ise.")}
    balance = max(
        abs((ise[(s, "ise.x")]["measured"] / ise[(s, "ise.y")]["measured"])
            / (ise[(s, "ise.x")]["observed"] / ise[(s, "ise.y")]["observed"]) - 1.0)
        for s in ("fig10_lqr1", "fig11_lqr2", "fig12_lqr3")
    )
    rho = r["spearman_ise"]
    rho_text = "–" if rho is None else f"{rho:.2f}"
    return (f"| `{r['calibration']}` | {len(r['parameters'])} | {r['objective']:.4f} | {right} of {len(flags)} "
            f"| {brier:.3f} | {log_err:.2f} ({len(times)}) | {rho_text} | {100 * balance:.0f} % "
            f"| {', '.join(at_bound) or 'none'} |")


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit("usage: model_selection.py REPORT.json [REPORT.json ...]")
    print("| calibration (fitted on Table 3) | parameters | objective | Table 4 flags right (point) "
          "| Brier of the flags (shares) | settling |log error| (cells) | Spearman ρ (Table 3) "
          "| LQR x / y balance off the rig's (largest) | at a bound |")
    print("|---|---|---|---|---|---|---|---|---|")
    for path in sys.argv[1:]:
        try:
            print(row(path))
        except (OSError, KeyError, ValueError) as e:
            raise SystemExit(f"{path}: not a calibration report ({e})")


if __name__ == "__main__":
    main()
