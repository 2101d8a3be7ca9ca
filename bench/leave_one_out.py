#!/usr/bin/env python3
"""Leave one controller out: fit Tables 3 + 4 on eight of the paper's nine controllers and
predict the ninth, for every one in turn (model selection on held-out data, beside the
Table 3 -> Table 4 hold-out of `bench/model_selection.py`).

    python3 bench/leave_one_out.py write CALIBRATION.toml DIR [--start PLANT]
        writes DIR/<stem>_without_<figure>.toml, one per scene of the file's targets: the same
        fit with that scene's targets held out (weight 0), searched from scratch by the swarm
        (20 particles, 24 generations, as the Table 3 hold-out); then, for each file,
        ballplate calibrate DIR/<file>.toml --out DIR/<file>
        With --start, CMA-ES refits from PLANT instead (10 candidates, 8 generations, a tenth
        of each range). PLANT must be a fit that saw none of the data
        held out, or only part of it (a fit of Table 3 alone has seen each controller's ISE
        but none of Table 4's flags): the report then predicts the flags, not the ISE.
    python3 bench/leave_one_out.py points MODEL_DIR...
        one row per model over the point fits of `bench/examples/leave_one_out.rs` (each
        MODEL_DIR holds its <file>.json): the held-out controllers' settling flags right by the
        point prediction, the Brier score of those flags by the share of the noise seeds that
        match the rig's (a noise-only spread), and how many fits put each parameter within
        1 % of its range from a bound
    python3 bench/leave_one_out.py report DIR/*/report.json
        one row over the held-out controllers: their settling flags right by the point
        prediction at each fit, the Brier score of those flags by the predicted shares, and the
        mean |log(twin / paper)| of their ISE per axis

A calibration took 15-25 minutes on two idle cores, most of it the interval profile (about 7
with a model's [optimiser.search_twin], which `write` carries over), so one model's nine take
one to a few hours; `bench/examples/leave_one_out.rs` fits the same files without the
profile (a point prediction, about 2 minutes each with --start) and `points` scores those.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import statistics
import sys
import tomllib


def value(v) -> str:
    """A TOML value of the kinds calibration files hold."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    raise ValueError(f"cannot write {v!r}")


def moved(path: str, src: pathlib.Path, dst: pathlib.Path) -> str:
    """A path relative to `src`'s folder, rewritten relative to `dst`."""
    return os.path.relpath((src / path).resolve(), dst.resolve())


def write(base: pathlib.Path, out: pathlib.Path, start: pathlib.Path | None) -> None:
    with open(base, "rb") as f:
        cal = tomllib.load(f)
    out.mkdir(parents=True, exist_ok=True)
    src = base.parent
    scenes = list(dict.fromkeys(t["scene"] for t in cal.get("target", [])))
    if not scenes:
        raise SystemExit(f"{base}: no [[target]] to leave out")
    for left_out in scenes:
        name = f"{base.stem}_without_{pathlib.Path(left_out).stem}"
        lines = [
            "#:schema " + moved("../schema/calibration.schema.json", src, out)
            if (src / "../schema/calibration.schema.json").exists() else "",
            f"# Written by bench/leave_one_out.py from {moved(base.name, src, out)}: its fit with the",
            f"# targets of {pathlib.Path(left_out).name} held out (weight 0), which the report then predicts.",
            f"description = {value(cal.get('description', base.stem) + ', without ' + pathlib.Path(left_out).stem)}",
        ]
        if "plant" in cal:
            lines += ["# The scenes' plant keys this model held fixed when it was fitted (no slow read noise; the\n"
                      "# breakaway ratio where it is not fitted)." if "before_slow_noise" in cal["plant"] else "",
                      f"plant = {value(moved(cal['plant'], src, out))}"]
        # The swarm from scratch, as the Table 3 hold-out fits: a refit started at a rig fitted
        # on every controller would have seen the one left out.
        if start is None:
            lines += ["\n[optimiser]", "particles = 20", "iterations = 24"]
        else:
            rel = os.path.relpath(start.resolve(), out.resolve())
            lines += ["\n[optimiser]", 'method = "cmaes"', "particles = 10", "iterations = 8",
                      f"start = {value(rel)}", "step = 0.1"]
        # The model's cheaper twin for the search, if it has one: its fits are judged as its own.
        if "search_twin" in cal.get("optimiser", {}):
            lines.append("\n[optimiser.search_twin]")
            lines += [f"{k} = {value(v)}" for k, v in cal["optimiser"]["search_twin"].items()]
        if "objective" in cal:
            lines.append("\n[objective]")
            lines += [f"{k} = {value(v)}" for k, v in cal["objective"].items()]
        for fit in cal.get("fit", []):
            lines.append("\n[[fit]]")
            lines += [f"{k} = {value(v)}" for k, v in fit.items()]
        for t in cal.get("target", []):
            lines.append("\n[[target]]")
            for k, v in t.items():
                if k == "weight":
                    continue
                lines.append(f"{k} = {value(moved(v, src, out) if k == 'scene' else v)}")
            weight = 0.0 if t["scene"] == left_out else t.get("weight", 1.0)
            lines.append(f"weight = {value(float(weight))}")
        for table in ("trajectory", "candidate", "prediction"):
            for entry in cal.get(table, []):
                lines.append(f"\n[[{table}]]")
                for k, v in entry.items():
                    lines.append(f"{k} = {value(moved(v, src, out) if k in ('scene', 'csv') else v)}")
        (out / f"{name}.toml").write_text("\n".join(l for l in lines if l != "") + "\n")
        print(out / f"{name}.toml")


def report(paths: list[str]) -> None:
    flags, ise = [], []
    for path in paths:
        with open(path) as f:
            r = json.load(f)
        for t in r["targets"]:
            if not t["held_out"]:
                continue
            if t["metric"].startswith("settles."):
                share = t["predicted"]["share_true"]
                flags.append((t["measured"] == t["observed"],
                              ((share if share is not None else float(t["measured"])) - float(t["observed"])) ** 2))
            elif t["metric"].startswith("ise.") and isinstance(t["measured"], (int, float)):
                ise.append(abs(math.log((t["measured"] + 1) / (t["observed"] + 1))))
    if not flags:
        raise SystemExit("no held-out settling flag in these reports")
    print("| fits | held-out flags right (point) | Brier of the flags (shares) | ISE \\|log error\\| (cells) |")
    print("|---|---|---|---|")
    print(f"| {len(paths)} | {sum(ok for ok, _ in flags)} of {len(flags)} | "
          f"{statistics.mean(b for _, b in flags):.3f} | "
          f"{statistics.mean(ise) if ise else float('nan'):.2f} ({len(ise)}) |")


def points(dirs: list[str]) -> None:
    print("| model | fits | held-out flags right (point) | Brier of the flags (noise seeds) "
          "| objective at the fit (mean) | fits with a parameter at a bound |")
    print("|---|---|---|---|---|---|")
    for d in dirs:
        paths = sorted(pathlib.Path(d).glob("*.json"))
        if not paths:
            raise SystemExit(f"{d}: no point fit (<file>.json) in it")
        right, brier, objective, bounded = 0, [], [], {}
        for path in paths:
            with open(path) as f:
                r = json.load(f)
            objective.append(r["objective"])
            # Within 1 % of its range from a bound, as bench/model_selection.py counts them.
            with open(r["calibration"], "rb") as f:
                bounds = {fit["key"]: (fit["min"], fit["max"]) for fit in tomllib.load(f)["fit"]}
            for key, v in r["fitted"].items():
                lo, hi = bounds[key]
                if min(v - lo, hi - v) <= 0.01 * (hi - lo):
                    bounded[key] = bounded.get(key, 0) + 1
            for t in r["held_out"]:
                if not t["metric"].startswith("settles."):
                    continue
                right += t["measured"] == t["observed"]
                brier.append((1.0 - t["share_matching"]) ** 2)
        at = ", ".join(f"`{k.removeprefix('plant.')}` {n}" for k, n in sorted(bounded.items()))
        print(f"| {pathlib.Path(d).name} | {len(paths)} | {right} of {len(brier)} | "
              f"{statistics.mean(brier):.3f} | {statistics.mean(objective):.4f} | {at or 'none'} |")


def main() -> None:
    if len(sys.argv) in (4, 6) and sys.argv[1] == "write":
        start = None
        if len(sys.argv) == 6:
            if sys.argv[4] != "--start":
                raise SystemExit(__doc__.split("\n\n")[1])
            start = pathlib.Path(sys.argv[5])
            if not start.is_file():
                raise SystemExit(f"{start}: no such plant file (--start)")
        write(pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3]), start)
    elif len(sys.argv) >= 3 and sys.argv[1] == "points":
        try:
            points(sys.argv[2:])
        except (OSError, KeyError, ValueError, TypeError) as e:
            raise SystemExit(f"not a point fit of bench/examples/leave_one_out.rs ({e})")
    elif len(sys.argv) >= 3 and sys.argv[1] == "report":
        try:
            report(sys.argv[2:])
        except (OSError, KeyError, ValueError) as e:
            raise SystemExit(f"not a calibration report ({e})")
    else:
        raise SystemExit(__doc__.split("\n\n")[1])


if __name__ == "__main__":
    main()
