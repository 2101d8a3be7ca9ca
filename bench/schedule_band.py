#!/usr/bin/env python3
"""Do the set-point schedule and the settling band explain Table 4? (issue 31, part 2)

The paper prints neither its set-point schedule nor its settling band; the twin's are chosen
(`SetpointSchedule::paper()` in crates/lab/src/schedule.rs: six set-points held 10 s, steps of
10-30 mm per axis; a 3 mm band, crates/lab/src/metrics.rs). This script replays the nine paper
figures over a grid of schedules and bands, on the calibrated rig (the paper scenes' own plant
block) and on the ideal lab, and scores every point against Tables 3 and 4:

- Table 3: the geometric mean of twin ISE / paper ISE over the nine controllers and both axes,
  the standard deviation of the log ratios about it (what no common factor such as the ISE's
  unit removes), and the Spearman rho of the nine ISE sums (replay's own score);
- Table 4: how many of the 18 (controller, axis) settle / never-settle flags match the paper,
  and the geometric means of twin / paper average and maximum settling time over the cells
  that settle in both (with the log-SD of the average's ratios, and the average again with
  each time rounded up to whole seconds, as Table 4's numbers read).

The schedule keeps today's six set-points and scales them by `--scales` (the step sizes scale
with them, so each axis still sees six changes: Table 4's averages have denominators of 6);
each set-point is held `--holds` seconds and the run lasts 6 holds. The band is
`metrics.settling_band_mm`. A change counts as a step only when it exceeds the band
(metrics.rs), so a band as large as the smallest scaled step drops that step; the CSV's
`steps_x` / `steps_y` say how many were counted. Holds shorter than Table 4's longest time
(9 s) are run but never picked as a match: they cannot have produced it.

    cargo build --release -p ballplate
    python bench/schedule_band.py --bin target/release/ballplate --out out/schedule_band

The default grid (5 scales x 3 holds x 4 bands x 2 labs x 2 noise seeds = 240 replays) takes
about 14 min on two shared cores. Writes OUT/points.csv (one row per lab, scale, hold, band
and seed), OUT/cells.csv (the same points per controller and axis) and OUT/schedule_band.md
(the informative rows), and prints a short summary; `--tabulate` remakes the Markdown from
the CSVs alone. The same inputs give the same files.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes" / "paper"
IDEAL = ROOT / "scenes" / "labs" / "ideal_lab.toml"

# SetpointSchedule::paper(): the set-point of each hold, mm from the panel centre.
PAPER_POINTS = [(25.0, 20.0), (-5.0, -10.0), (20.0, 15.0), (-10.0, -15.0), (15.0, 10.0), (0.0, 0.0)]
# Panel half-sizes (322 x 247 mm). A set-point must stay this far from a rim: the ball's
# radius (14.5 mm for 100 g of steel) plus room for a 30 % overshoot of the largest step at x3.
HALF_PANEL_MM = (161.0, 123.5)
RIM_MARGIN_MM = 50.0
CONTROLLERS = ["pi", "pd", "pid", "lqr1", "lqr2", "lqr3", "mpc1", "mpc2", "mpc3"]
BASELINE = {"scale": 1.0, "hold_s": 10.0, "band_mm": 3.0}
# Table 4's longest settling time (PID, y): a hold shorter than this cannot have produced it.
TABLE4_MAX_S = 9.0


class Fail(Exception):
    """A bad argument: reported on one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line instead of argparse's usage block
        raise Fail(message)


def schedule(scale: float, hold: float) -> list[tuple[float, float, float]]:
    return [(hold * i, scale * x, scale * y) for i, (x, y) in enumerate(PAPER_POINTS)]


def write_scenes(src: pathlib.Path, dst: pathlib.Path, scale: float, hold: float) -> None:
    """Copies the paper scenes with the scaled schedule and a run of six holds."""
    steps = "".join(
        f"\n[[setpoints.steps]]\nt_s = {t!r}\nx_mm = {x!r}\ny_mm = {y!r}\n"
        for t, x, y in schedule(scale, hold)
    )
    for scene in sorted(src.glob("*.toml")):
        text = scene.read_text()
        if re.search(r"^\s*(duration_s\s*=|\[setpoints)", text, re.M):
            raise Fail(f"{scene}: already sets duration_s or [setpoints]; the grid sets both")
        # A top-level key must come before the first table, so duration_s opens the file.
        text = f"duration_s = {6 * hold!r}\n" + text
        text += f"\n# schedule_band.py: today's set-points x{scale:g}, held {hold:g} s\n"
        text += '[setpoints]\nkind = "steps"\n' + steps
        (dst / scene.name).write_text(text)


def replay(binary: pathlib.Path, scenes: pathlib.Path, plant: pathlib.Path | None,
           band: float, seed: int, jobs: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="ballplate-schedule-band-") as out:
        cmd = [str(binary), "replay", "--scenes", str(scenes), "--out", out, "--json",
               "--jobs", str(jobs), "--set", f"metrics.settling_band_mm={band!r}",
               "--set", f"seed={seed}"]
        if plant is not None:
            cmd += ["--plant", str(plant)]
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            sys.exit(f"schedule_band: {' '.join(cmd)} failed: {last}")
        return json.loads(done.stdout)


def gmean(ratios: list[float]) -> float:
    return math.exp(sum(math.log(r) for r in ratios) / len(ratios)) if ratios else math.nan


def log_sd(ratios: list[float]) -> float:
    """Spread of the log ratios about their mean: what a common factor (a unit) cannot remove."""
    if not ratios:
        return math.nan
    logs = [math.log(r) for r in ratios]
    mean = sum(logs) / len(logs)
    return math.sqrt(sum((v - mean) ** 2 for v in logs) / len(logs))


def whole_seconds(t: float) -> float:
    # Times are whole control periods (50 ms) up to float noise, which must not round up.
    return float(math.ceil(round(t / 0.05) * 0.05 - 1e-9))


def score(result: dict) -> tuple[dict, list[dict]]:
    """The point's scores against Tables 3 and 4, and its per-cell rows."""
    paper = {p["controller"]: p for p in result["paper"]}
    runs = {r["controller"]: r for r in result["runs"]}
    missing = [c for c in CONTROLLERS if c not in runs or c not in paper]
    if missing:
        sys.exit(f"schedule_band: replay returned no run for {', '.join(missing)}")
    cells, ise_r, avg_r, max_r, ceil_r = [], [], [], [], []
    flags = 0
    for c in CONTROLLERS:
        run, ref = runs[c], paper[c]
        for a in ("x", "y"):
            tw = run["settling_s"][a]
            pp = (ref["settling_s"] or {}).get(a)
            ise_r.append(run["ise"][a] / ref["ise"][a])
            flags += (tw is not None) == (pp is not None)
            each = run["settling_each_s"][a]
            # Table 4 reads like whole seconds (every maximum an integer, nine of the ten
            # averages k/6): the twin's times rounded up to the second bound that reading.
            ceil = sum(whole_seconds(t) for t in each) / len(each) if tw is not None else None
            if tw is not None and pp is not None:
                avg_r.append(tw["avg"] / pp["avg"])
                max_r.append(tw["max"] / pp["max"])
                ceil_r.append(ceil / pp["avg"])
            cells.append({
                "controller": c, "axis": a, "ise_twin": run["ise"][a], "ise_paper": ref["ise"][a],
                "settles_twin": int(tw is not None), "settles_paper": int(pp is not None),
                "avg_twin_s": tw["avg"] if tw else None, "max_twin_s": tw["max"] if tw else None,
                "avg_ceil_twin_s": ceil,
                "avg_paper_s": pp["avg"] if pp else None, "max_paper_s": pp["max"] if pp else None,
                "overshoot_pct": run["overshoot_pct"][a], "completed": int(run["end"] == "completed"),
            })
    counted = {(len(r["settling_each_s"]["x"]), len(r["settling_each_s"]["y"])) for r in result["runs"]
               if r["end"] == "completed"}
    steps = counted.pop() if len(counted) == 1 else (None, None)
    rho = result["scores"]["spearman_ise"]
    return {
        "ise_gm": gmean(ise_r), "ise_log_sd": log_sd(ise_r),
        "rho": rho if rho is not None else math.nan,
        "flags": flags, "both_settle": len(avg_r),
        "avg_gm": gmean(avg_r), "avg_log_sd": log_sd(avg_r), "max_gm": gmean(max_r),
        "avg_ceil_gm": gmean(ceil_r),
        "pattern": result["scores"]["settling_pattern"]["right"],
        "claims": result["scores"]["claims"]["hold"],
        "left_plate": sum(r["end"] != "completed" for r in result["runs"]),
        "steps_x": steps[0], "steps_y": steps[1],
    }, cells


POINT_COLS = ["lab", "scale", "hold_s", "band_mm", "seed", "steps_x", "steps_y", "ise_gm",
              "ise_log_sd", "rho", "flags", "both_settle", "avg_gm", "avg_log_sd", "max_gm",
              "avg_ceil_gm", "pattern", "claims", "left_plate"]
CELL_COLS = ["lab", "scale", "hold_s", "band_mm", "seed", "controller", "axis", "ise_twin",
             "ise_paper", "settles_twin", "settles_paper", "avg_twin_s", "avg_ceil_twin_s",
             "avg_paper_s", "max_twin_s", "max_paper_s", "overshoot_pct", "completed"]


def fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def mean_over_seeds(rows: list[dict]) -> dict:
    """One row per (lab, scale, hold, band): ratios as geometric means over the seeds, counts
    and rho as arithmetic means."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["lab"], r["scale"], r["hold_s"], r["band_mm"]), []).append(r)
    out = {}
    for key, rs in groups.items():
        m = dict(zip(("lab", "scale", "hold_s", "band_mm"), key))
        for k in ("ise_gm", "avg_gm", "max_gm", "avg_ceil_gm"):
            vals = [r[k] for r in rs if not math.isnan(r[k])]
            m[k] = gmean(vals)
        for k in ("ise_log_sd", "avg_log_sd", "rho", "flags", "both_settle", "pattern", "claims",
                  "left_plate"):
            vals = [r[k] for r in rs if not (isinstance(r[k], float) and math.isnan(r[k]))]
            m[k] = sum(vals) / len(vals) if vals else math.nan
        m["steps"] = f"{rs[0]['steps_x']}/{rs[0]['steps_y']}"
        m["seeds"] = len(rs)
        out[key] = m
    return out


def distance(m: dict) -> float:
    """How far a point is from Tables 3 and 4 in magnitude: log-distance of the three ratios."""
    parts = [m["ise_gm"], m["avg_gm"], m["max_gm"]]
    if any(math.isnan(p) for p in parts):
        return math.inf
    return math.sqrt(sum(math.log(p) ** 2 for p in parts))


def f(v, spec: str) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


POINT_HEAD = (
    "| lab | set-points | hold s | band mm | steps counted x/y | ISE twin/paper (gm) | ISE log-SD | "
    "ρ (Table 3) | flags of 18 | cells both settle | T avg twin/paper (gm) | T avg log-SD | "
    "T max twin/paper (gm) | T avg, whole s, twin/paper (gm) | row |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
# The cells Table 4 gives times for (the paper settles there).
TIMED = [(c, a) for c in ("pid", "lqr2", "lqr3", "mpc1", "mpc3") for a in ("x", "y")]


def md_point(m: dict, note: str) -> str:
    return (f"| {m['lab']} | ×{m['scale']:g} | {m['hold_s']:g} | {m['band_mm']:g} | {m['steps']} | "
            f"{f(m['ise_gm'], '.2f')} | {f(m['ise_log_sd'], '.2f')} | {f(m['rho'], '.2f')} | "
            f"{f(m['flags'], '.1f')} | {f(m['both_settle'], '.1f')} | {f(m['avg_gm'], '.2f')} | "
            f"{f(m['avg_log_sd'], '.2f')} | {f(m['max_gm'], '.2f')} | {f(m['avg_ceil_gm'], '.2f')} | "
            f"{note} |")


def md_cells(key: tuple, cells: dict) -> str:
    out = []
    for c, a in TIMED:
        ts = cells.get((*key, c, a), [])
        got = [t for t in ts if t is not None]
        if not got:
            out.append("–")
        elif len(got) == len(ts):
            out.append(f"{sum(got) / len(got):.2f}")
        else:  # settles on some seeds only
            out.append(f"{sum(got) / len(got):.2f} ({len(got)}/{len(ts)})")
    return f"| {key[0]} | ×{key[1]:g} | {key[2]:g} | {key[3]:g} | " + " | ".join(out) + " |"


def report(agg: dict, cells: dict, paper: dict, args: argparse.Namespace) -> tuple[str, str, list[str]]:
    """The Markdown tables of the informative rows (scores, then cells), and the summary lines."""
    picked: dict[tuple, list[str]] = {}
    summary = []
    b = BASELINE

    def add(key, note):
        # The baseline is every slice's origin; it keeps its own name only.
        if key in agg and not (note.endswith(" only") and key in picked and key[1:] == (
                b["scale"], b["hold_s"], b["band_mm"])):
            notes = picked.setdefault(key, [])
            if note not in notes:
                notes.append(note)

    def describe(m):
        return (f"steps ×{m['scale']:g}, hold {m['hold_s']:g} s, band {m['band_mm']:g} mm: "
                f"ISE ×{m['ise_gm']:.2f}, rho {m['rho']:.2f}, flags {m['flags']:.1f}/18, "
                f"{m['both_settle']:.1f} cells timed, T avg ×{f(m['avg_gm'], '.2f')}, "
                f"T max ×{f(m['max_gm'], '.2f')}")

    def key_of(m):
        return (m["lab"], m["scale"], m["hold_s"], m["band_mm"])

    for lab in args.labs:
        bkey = (lab, b["scale"], b["hold_s"], b["band_mm"])
        base = agg.get(bkey)
        add(bkey, "**baseline** (today)")
        # One factor at a time from the baseline: which of the three moves Table 4.
        for s in args.scales:
            add((lab, s, b["hold_s"], b["band_mm"]), "steps only")
        for h in args.holds:
            add((lab, b["scale"], h, b["band_mm"]), "hold only")
        for w in args.bands:
            add((lab, b["scale"], b["hold_s"], w), "band only")
        pts = [m for (l, *_), m in sorted(agg.items()) if l == lab]
        tie = lambda m: (m["scale"], m["hold_s"], m["band_mm"])
        if base is None:
            continue
        summary.append(f"{lab}: baseline (today): {describe(base)}")
        # Keeps Table 3 (ISE within 25 %; rho no lower than the baseline's less 0.05, its spread
        # over seeds) and Table 4's flags (no fewer than the baseline's): closest to Tables 3-4.
        held = [m for m in pts if m["hold_s"] >= TABLE4_MAX_S]
        keep = [m for m in held if 0.8 <= m["ise_gm"] <= 1.25 and m["rho"] >= base["rho"] - 0.05
                and m["flags"] >= base["flags"] and not math.isnan(m["avg_gm"])]
        keep.sort(key=lambda m: (distance(m), *tie(m)))
        for m in keep[:3]:
            add(key_of(m), "keeps Table 3 and the flags: closest")
        if keep:
            summary.append(f"{lab}: keeps Table 3 and the flags, closest: {describe(keep[0])}")
        # The flags kept, Table 3 let go: how slow can the twin's settling get?
        flags = [m for m in held if m["flags"] >= base["flags"] and not math.isnan(m["avg_gm"])]
        flags.sort(key=lambda m: (-m["avg_gm"], *tie(m)))
        for m in flags[:2]:
            add(key_of(m), "keeps the flags: slowest settling")
        if flags:
            summary.append(f"{lab}: keeps the flags, slowest settling: {describe(flags[0])}")
        # Everything let go but the settling times (at least 4 of Table 4's 10 timed cells).
        free = [m for m in held if not math.isnan(m["avg_gm"]) and m["both_settle"] >= 4]
        free.sort(key=lambda m: (abs(math.log(m["avg_gm"])) + abs(math.log(m["max_gm"])), *tie(m)))
        for m in free[:2]:
            add(key_of(m), "settling times alone: closest")
        if free:
            summary.append(f"{lab}: settling times alone, closest: {describe(free[0])}")

    order = lambda k: (args.labs.index(k[0]),) + k[1:]
    keys = sorted(picked, key=order)
    lines = [POINT_HEAD] + [md_point(agg[k], "; ".join(picked[k])) for k in keys]
    cell_head = ("| lab | set-points | hold s | band mm | "
                 + " | ".join(f"{c.upper()} {a}" for c, a in TIMED) + " |\n"
                 + "|---|---|---|---|" + "---|" * len(TIMED))
    paper_row = "| **Table 4** | | | | " + " | ".join(
        f"{paper[(c, a)]:g}" for c, a in TIMED) + " |"
    cell_lines = [cell_head, paper_row] + [md_cells(k, cells) for k in keys]
    return "\n".join(lines) + "\n", "\n".join(cell_lines) + "\n", summary


def number(kind):
    """An argparse type: a positive float, or an int >= 0."""
    def parse(s: str):
        v = kind(s)
        if not (v > 0 if kind is float else v >= 0) or (kind is float and not math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"{s!r} must be {'positive' if kind is float else '≥ 0'}")
        return v
    parse.__name__ = kind.__name__  # argparse names the type in its message
    return parse


def main() -> int:
    p = Parser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default=str(ROOT / "target" / "release" / "ballplate"),
                   help="the ballplate CLI (default: target/release/ballplate)")
    p.add_argument("--out", default=str(ROOT / "out" / "schedule_band"), help="output folder")
    p.add_argument("--scenes", default=str(SCENES), help="the paper scenes (default scenes/paper)")
    p.add_argument("--ideal-plant", default=str(IDEAL), help="the ideal lab's plant file")
    p.add_argument("--scales", type=number(float), nargs="+", default=[0.5, 1.0, 1.5, 2.0, 3.0],
                   help="multipliers of today's set-points (and so of its steps)")
    p.add_argument("--holds", type=number(float), nargs="+", default=[5.0, 10.0, 15.0],
                   help="hold of each set-point, s (the run is six holds)")
    p.add_argument("--bands", type=number(float), nargs="+", default=[1.0, 2.0, 3.0, 5.0],
                   help="settling bands, mm")
    p.add_argument("--seeds", type=number(int), nargs="+", default=[0, 1],
                   help="panel-noise seeds every point runs on")
    p.add_argument("--labs", nargs="+", choices=["calibrated", "ideal"],
                   default=["calibrated", "ideal"])
    p.add_argument("--jobs", type=number(int), default=2, help="replay's parallel runs")
    p.add_argument("--tabulate", action="store_true",
                   help="rewrite OUT/schedule_band.md from OUT's CSVs without running anything")
    args = p.parse_args()
    out = pathlib.Path(args.out)
    if args.tabulate:
        rows, cell_rows = load(out)
        for name, col in (("scales", "scale"), ("holds", "hold_s"), ("bands", "band_mm"),
                          ("seeds", "seed"), ("labs", "lab")):
            setattr(args, name, sorted({r[col] for r in rows}))
        return write(out, rows, cell_rows, args)

    binary = pathlib.Path(args.bin)
    if not binary.is_file() or not os.access(binary, os.X_OK):
        raise Fail(f"--bin {binary}: no executable there (build it: cargo build --release -p ballplate)")
    scenes = pathlib.Path(args.scenes)
    if not sorted(scenes.glob("fig*.toml")):
        raise Fail(f"--scenes {scenes}: no paper figure scenes (fig*.toml) there")
    ideal = pathlib.Path(args.ideal_plant)
    if "ideal" in args.labs and not ideal.is_file():
        raise Fail(f"--ideal-plant {ideal}: no such file")
    if args.jobs < 1:
        raise Fail("--jobs must be at least 1")
    reach = (HALF_PANEL_MM[0] - RIM_MARGIN_MM, HALF_PANEL_MM[1] - RIM_MARGIN_MM)
    for s in args.scales:
        for x, y in PAPER_POINTS:
            if abs(s * x) > reach[0] or abs(s * y) > reach[1]:
                raise Fail(f"--scales {s:g}: set-point ({s * x:g}, {s * y:g}) mm is closer than "
                           f"{RIM_MARGIN_MM:g} mm to the panel's rim")
    # The ball starts at the centre, so the first step is from (0, 0).
    smallest = min(abs(b[i] - a[i]) for a, b in zip([(0.0, 0.0)] + PAPER_POINTS, PAPER_POINTS)
                   for i in (0, 1))
    for s in args.scales:
        for w in args.bands:
            if s * smallest <= w:
                print(f"schedule_band: note: steps ×{s:g} with band {w:g} mm: a step no larger than "
                      "the band is not counted (see steps_x/steps_y)", file=sys.stderr)
    for name in ("scales", "holds", "bands", "seeds", "labs"):
        setattr(args, name, sorted(dict.fromkeys(getattr(args, name))))
    if 1.0 not in args.scales or 10.0 not in args.holds or 3.0 not in args.bands:
        print("schedule_band: note: the grid lacks the baseline (×1, 10 s, 3 mm); no row is "
              "compared with it", file=sys.stderr)

    out.mkdir(parents=True, exist_ok=True)
    rows, cell_rows = [], []
    tty = sys.stderr.isatty()
    total = len(args.labs) * len(args.scales) * len(args.holds) * len(args.bands) * len(args.seeds)
    with tempfile.TemporaryDirectory(prefix="ballplate-schedule-scenes-") as tmp:
        done = 0
        for scale in args.scales:
            for hold in args.holds:
                folder = pathlib.Path(tmp) / f"x{scale:g}_h{hold:g}"
                folder.mkdir()
                write_scenes(scenes, folder, scale, hold)
                for lab in args.labs:
                    plant = ideal if lab == "ideal" else None
                    for band in args.bands:
                        for seed in args.seeds:
                            s, cells = score(replay(binary, folder, plant, band, seed, args.jobs))
                            key = {"lab": lab, "scale": scale, "hold_s": hold, "band_mm": band,
                                   "seed": seed}
                            rows.append({**key, **s})
                            cell_rows += [{**key, **c} for c in cells]
                            done += 1
                            if tty or done % 24 == 0 or done == total:
                                print(f"schedule_band: {done}/{total} points", file=sys.stderr,
                                      end="\r" if tty else "\n")
    if tty:
        print(file=sys.stderr)
    return write(out, rows, cell_rows, args)


def load(out: pathlib.Path) -> tuple[list[dict], list[dict]]:
    """The rows of a finished grid's CSVs, typed as the grid made them."""
    text = ("lab", "controller", "axis")
    integer = ("seed", "steps_x", "steps_y", "flags", "both_settle", "pattern", "claims",
               "left_plate", "settles_twin", "settles_paper", "completed")
    optional = ("avg_twin_s", "avg_ceil_twin_s", "avg_paper_s", "max_twin_s", "max_paper_s")

    def typed(r: dict) -> dict:
        t = {}
        for k, v in r.items():
            if k in text:
                t[k] = v
            elif v == "":
                t[k] = None if k in optional or k in integer else math.nan
            else:
                t[k] = int(v) if k in integer else float(v)
        return t
    tables = []
    for name in ("points.csv", "cells.csv"):
        try:
            with open(out / name, newline="") as fh:
                tables.append([typed(r) for r in csv.DictReader(fh)])
        except OSError as e:
            raise Fail(f"--tabulate: {out / name}: {e.strerror}")
    if not tables[0]:
        raise Fail(f"--tabulate: {out / 'points.csv'} holds no points")
    return tables[0], tables[1]


def write(out: pathlib.Path, rows: list[dict], cell_rows: list[dict], args: argparse.Namespace) -> int:
    order = lambda r: (args.labs.index(r["lab"]), r["scale"], r["hold_s"], r["band_mm"], r["seed"])
    rows.sort(key=order)
    cell_rows.sort(key=lambda r: (*order(r), CONTROLLERS.index(r["controller"]), r["axis"]))
    for name, cols, data in (("points.csv", POINT_COLS, rows), ("cells.csv", CELL_COLS, cell_rows)):
        with open(out / name, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(cols)
            for r in data:
                w.writerow([fmt(r[c]) for c in cols])
    # The tables are made from the CSVs as written, so that --tabulate gives the same file.
    rows, cell_rows = load(out)
    cells: dict[tuple, list] = {}
    paper = {}
    for r in cell_rows:
        k = (r["lab"], r["scale"], r["hold_s"], r["band_mm"], r["controller"], r["axis"])
        cells.setdefault(k, []).append(r["avg_twin_s"])
        paper[(r["controller"], r["axis"])] = r["avg_paper_s"]
    table, cell_table, summary = report(mean_over_seeds(rows), cells, paper, args)
    seeds = ", ".join(map(str, args.seeds))
    (out / "schedule_band.md").write_text(
        f"Set-points ×{{{', '.join(f'{s:g}' for s in args.scales)}}} of today's, holds "
        f"{{{', '.join(f'{h:g}' for h in args.holds)}}} s, bands "
        f"{{{', '.join(f'{b:g}' for b in args.bands)}}} mm; seeds {seeds} (ratios: geometric "
        "means over the seeds; counts and ρ: means over the seeds).\n\n" + table
        + "\nAverage settling time of each cell Table 4 times, s (mean over the seeds that settle; "
        "(k/n): settles on k of n seeds; –: never settles):\n\n" + cell_table)
    print("\n".join(summary))
    print(f"wrote {out / 'points.csv'}, {out / 'cells.csv'}, {out / 'schedule_band.md'}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Fail as e:
        print(f"schedule_band: error: {e}", file=sys.stderr)
        sys.exit(2)
