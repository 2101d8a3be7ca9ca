"""``ballplate.replay``, ``ballplate.sweep`` and ``ballplate.calibrate``: the command line's
``replay``, ``sweep`` and ``calibrate`` verbs, each one call of the library function the
command calls, with the same options. The results are the objects the command's ``--json``
prints, with DataFrames beside them (pandas when installed, else dicts of lists).

Bad input raises ``ValueError`` with the command line's one-line message; Ctrl-C raises
``KeyboardInterrupt``, leaves no partial file (a stopped sweep keeps its journal: the same
call finishes it) and a stopped calibration writes nothing.
"""

from __future__ import annotations

import csv
import io
import os
from typing import Any

from . import _ballplate

__all__ = ["Calibration", "Replay", "Sweep", "calibrate", "replay", "sweep"]


def _frame(rows: list[dict[str, Any]], columns: list[str]):
    """A DataFrame of ``rows`` (pandas), or ``{column: list}`` without pandas."""
    try:
        import pandas as pd
    except ImportError:
        return {c: [r.get(c) for r in rows] for c in columns}
    return pd.DataFrame(rows, columns=columns)


def _csv_frame(text: str):
    """A CSV's text as the DataFrame ``pandas.read_csv`` makes of its file (an empty field is
    NaN), or ``{column: list of str}`` without pandas."""
    try:
        import pandas as pd
    except ImportError:
        rows = list(csv.reader(io.StringIO(text)))
        return {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}
    return pd.read_csv(io.StringIO(text))


class Replay:
    """Every paper figure scene on the twin (``ballplate replay``): its runs, Tables 3 and 4
    beside the paper's, the verdicts and the scores."""

    def __init__(self, native):
        self._native = native
        #: The object ``ballplate replay --json`` prints.
        self.json: dict = native.to_json()

    @property
    def runs(self) -> list:
        """The figures' runs (:class:`ballplate.Run`), in figure order."""
        return self._native.runs

    @property
    def stems(self) -> list[str]:
        """The figures' scene stems (``fig05_mpc3``, …), in the order of :attr:`runs`."""
        return self._native.stems

    @property
    def scores(self) -> dict:
        """``spearman_ise`` (None when undefined, with ``spearman_ise_undefined`` saying why:
        "all values tie" when the twin's nine ISE sums are equal), ``settling_pattern`` {right,
        of}, ``claims`` {hold, of}."""
        return self.json["scores"]

    @property
    def verdicts(self) -> list[dict]:
        """Each claim of the paper judged on the runs."""
        return self.json["verdicts"]

    @property
    def ledger(self) -> list[dict]:
        """The paper's ledger: every statement about behaviour, each with ``section``,
        ``claim``, ``metric``, ``threshold``, ``measured``, ``holds`` and ``signal`` (a claim a
        plant model must never break)."""
        return self.json["ledger"]

    def _paper(self) -> dict[str, dict]:
        return {p["controller"]: p for p in self.json["paper"]}

    def table3(self):
        """Table 3 beside the paper's: ISE per axis and summed (cm² per 50 ms sample), twin
        and paper, and their ratio; one row per figure."""
        paper = self._paper()
        rows = []
        for stem, run in zip(self.stems, self.json["runs"]):
            p = paper.get(run["controller"])
            twin = run["ise"]
            row = {"scene": stem, "controller": run["controller"],
                   "twin_x": twin["x"], "twin_y": twin["y"], "twin_sum": twin["x"] + twin["y"]}
            if p:
                row.update(paper_x=p["ise"]["x"], paper_y=p["ise"]["y"],
                           paper_sum=p["ise"]["x"] + p["ise"]["y"])
                row["ratio"] = row["twin_sum"] / row["paper_sum"]
            rows.append(row)
        return _frame(rows, ["scene", "controller", "twin_x", "twin_y", "twin_sum",
                             "paper_x", "paper_y", "paper_sum", "ratio"])

    def table4(self):
        """Table 4 beside the paper's: settling times (s, avg and max per axis; None or NaN
        where they cannot be determined), twin and paper; one row per figure."""
        paper = self._paper()
        cols = ["x_avg", "x_max", "y_avg", "y_max"]
        rows = []

        def flat(prefix, s):
            out = {}
            for axis in ("x", "y"):
                a = (s or {}).get(axis)
                out[f"{prefix}_{axis}_avg"] = a["avg"] if a else None
                out[f"{prefix}_{axis}_max"] = a["max"] if a else None
            return out

        for stem, run in zip(self.stems, self.json["runs"]):
            p = paper.get(run["controller"])
            row = {"scene": stem, "controller": run["controller"]}
            row.update(flat("twin", run["settling_s"]))
            row.update(flat("paper", p["settling_s"] if p else None))
            rows.append(row)
        return _frame(rows, ["scene", "controller"] + [f"twin_{c}" for c in cols]
                      + [f"paper_{c}" for c in cols])

    def metrics(self):
        """Every figure's metrics (the ``run --json`` of each), one row per figure, nested
        keys joined by ``.`` (``ise.x``, ``settling_s.x.avg``)."""
        rows = []
        for stem, run in zip(self.stems, self.json["runs"]):
            row = {"figure": stem}
            _flatten(run, "", row)
            rows.append(row)
        columns = list(dict.fromkeys(k for r in rows for k in r))
        return _frame(rows, columns)

    def __repr__(self) -> str:
        return repr(self._native)


def _flatten(obj: dict, prefix: str, out: dict) -> None:
    for k, v in obj.items():
        if isinstance(v, dict):
            _flatten(v, f"{prefix}{k}.", out)
        else:
            out[f"{prefix}{k}"] = v


def replay(*, out=None, scenes=None, jobs=None, set=None, plant=None) -> Replay:
    """Runs every paper figure scene as ``ballplate replay`` does.

    ``out``: also write each figure's recording and table (``figNN_name.rrd`` / ``.csv``)
    there, as ``replay --out`` does (default: no files). ``scenes``: read the paper scenes
    from this folder (``--scenes``). ``jobs``: parallel runs (default one per core). ``set``
    and ``plant``: the shared lab's changes (``--set``, ``--plant``); controller keys are
    refused, as by the command.
    """
    return Replay(_ballplate.replay(out=out, scenes=scenes, jobs=jobs, set=set, plant=plant))


class Sweep:
    """A finished sweep (``ballplate sweep``): its table (the CSV written), its runs' JSON."""

    def __init__(self, d: dict):
        #: The table written (``OUT/sweep.csv`` or the shard's), its manifest beside it;
        #: None when the table was only returned.
        self.file = None if d["file"] is None else os.fspath(d["file"])
        #: The table's text, the bytes of the CSV.
        self.csv_text: str = d["table"]
        #: Each run as ``ballplate sweep --json`` prints it (with ``index`` and ``values``).
        self.runs: list[dict] = d["runs"]
        #: Runs that did not complete (see their ``end``).
        self.early: int = d["early"]
        #: What the command would have said on stderr (a resume, dropped journal lines).
        self.notices: list[str] = d.get("notices", [])

    def table(self):
        """The table as ``pandas.read_csv`` reads the CSV: ``index``, the grid keys, ``seed``,
        ``end``, then the metrics (a run that did not complete leaves them NaN)."""
        return _csv_frame(self.csv_text)

    def __repr__(self) -> str:
        return f"Sweep(file={self.file!r}, runs={len(self.runs)}, early={self.early})"


def sweep(sweep, *, out="out", jobs=None, shard=None, set=None, plant=None) -> Sweep:
    """Runs a sweep file as ``ballplate sweep SWEEP --out OUT`` does.

    Each finished run is appended to ``OUT/sweep.journal.jsonl``; once all are there the table
    ``OUT/sweep.csv`` and its manifest are written atomically and the journal removed. A call
    stopped by Ctrl-C keeps the journal; the same call again runs only what is left (a journal
    of another sweep or another build of the extension is refused with ``ValueError``).
    ``shard``: ``"I/N"`` or ``(I, N)``, run every N-th point from I (``--shard``; the files are
    then ``sweep_I_of_N.*`` for ``ballplate sweep-merge``). ``set``/``plant``: applied to every
    point (``--set``, ``--plant``).
    """
    return Sweep(_ballplate.sweep(sweep, out=out, jobs=jobs, shard=shard, set=set, plant=plant))


class Calibration:
    """A finished calibration (``ballplate calibrate``): the object ``--json`` prints, and the
    report."""

    def __init__(self, d: dict):
        #: The object ``ballplate calibrate --json`` prints.
        self.json: dict = d["json"]
        #: The text of ``report.md``.
        self.report_md: str = d["markdown"]

    @property
    def fitted(self) -> dict[str, float]:
        return self.json["fitted"]

    @property
    def objective(self) -> float:
        return self.json["objective"]

    @property
    def evaluations(self) -> int:
        return self.json["evaluations"]

    @property
    def targets(self) -> list[dict]:
        """Each observation: ``scene``, ``metric``, ``observed``, ``measured``, ``cost``, …"""
        return self.json["targets"]

    @property
    def sensitivity(self) -> dict[str, float]:
        """Curvature of the objective at the fit, per key (see the report)."""
        return self.json["sensitivity"]

    @property
    def intervals(self) -> dict | None:
        """90 % intervals {key: [lo, hi]} when the report has them."""
        return self.json.get("intervals")

    @property
    def predictions(self) -> list[dict]:
        """What the plausible plants predict for the file's ``[[prediction]]`` scenes, one
        dict per metric: ``scene``, ``controller``, ``metric``, ``predicted`` (``range``,
        ``share_true``, ``undefined``, ``runs``)."""
        return self.json.get("predictions", [])

    @property
    def plant_toml(self) -> str:
        """The fitted plant as a plant file (``--plant``, ``plant=``)."""
        return self.json["plant_toml"]

    def targets_table(self):
        """The observations as a DataFrame, one row each."""
        cols = list(dict.fromkeys(k for t in self.targets for k in t))
        return _frame(self.targets, cols)

    def parameters(self):
        """The fitted parameters as a DataFrame: key, value, bounds, position in them,
        sensitivity (curvature, rise, pinned)."""
        rows = []
        for p in self.json["parameters"]:
            row = {k: v for k, v in p.items() if k != "sensitivity"}
            for k, v in p["sensitivity"].items():
                if k != "key":
                    row[f"sensitivity.{k}"] = v
            rows.append(row)
        cols = list(dict.fromkeys(k for r in rows for k in r))
        return _frame(rows, cols)

    def __repr__(self) -> str:
        return (f"Calibration(objective={self.objective!r}, evaluations={self.evaluations}, "
                f"fitted={self.fitted!r})")


def calibrate(calibration, *, out="out/calibration", jobs=None, seed=0, at=None, set=None,
              plant=None, fresh=False) -> Calibration:
    """Fits a calibration file as ``ballplate calibrate`` does and writes ``OUT/plant.toml``,
    ``OUT/report.md`` and ``OUT/report.json`` (``out=None``: no files).

    ``seed``: the search's, swarm or CMA-ES (the same seed gives the same fit). ``at``: a
    plant file; no search, the report at its values of the fitted keys (``--at``). ``jobs``: parallel
    evaluations. ``set``/``plant``: the base lab (``--set``, ``--plant``). Ctrl-C stops the
    calibration once the runs in flight end and writes no report; with ``out``, the journal
    ``OUT/calibration.journal.jsonl`` keeps what was computed and the same call goes on from
    there (``fresh=True`` starts over).
    """
    return Calibration(_ballplate.calibrate(calibration, out=out, jobs=jobs, seed=seed, at=at,
                                            set=set, plant=plant, fresh=fresh))


class Comparison:
    """A finished comparison (``ballplate compare``): ``compare.json``'s object, the table
    ``ballplate compare`` prints, and every run as a DataFrame."""

    def __init__(self, d: dict):
        #: The object of ``OUT/compare.json`` (``ballplate compare --json``).
        self.json: dict = d["json"]
        #: The table ``ballplate compare`` prints.
        self.table: str = d["table"]
        #: The files written: ``compare.json``, ``runs.csv``, the worst rigs' plant files.
        # Absolute, so that ``.runs`` reads the same file wherever the caller is later.
        self.files: list[str] = [os.path.abspath(f) for f in d["files"]]
        #: Each pair's picture (``compare_A_vs_B.png``): A's ISE against B's per rig, the
        #: diagonal drawn, as ``ballplate compare`` draws it.
        self.plots: list[str] = [os.path.abspath(f) for f in d["plots"]]
        #: Lines worth telling (a resume, a run that failed).
        self.notices: list[str] = d["notices"]

    @property
    def verdicts(self) -> list[dict]:
        """Every ordered pair (A, B): ``a_beats`` (the weighted share of cases A wins),
        ``a_beats_interval``, ``b_beats``, the margin's quantiles, the worst case, …"""
        return self.json["verdicts"]

    @property
    def runs(self):
        """``OUT/runs.csv``: one row per law, rig and seed (pandas DataFrame)."""
        import pandas as pd

        return pd.read_csv(self.files[1])

    def __repr__(self) -> str:
        return self.table


def compare(scene, laws, *, rigs="scenes/rigs/plausible.toml", out="out/compare", jobs=None,
            set=None) -> Comparison:
    """Compares two or more laws on ``scene`` over the plausible-rig set ``rigs``, as
    ``ballplate compare SCENE --law … --rigs RIGS --out OUT`` does: journal and resume, the
    verdicts, ``compare.json``, ``runs.csv``, the worst rigs' plant files and each pair's
    picture (``.plots``).

    A law is a name as ``--law`` takes it (``"mpc3"``, ``"mpc3:solver=qp"``, a policy file), a
    Python callable ``law(x, setpoint, u_prev) -> [phi, theta]`` as ``ballplate.run(scene,
    law=f)`` takes it (named by its ``__name__``), or a ``(name, callable)`` pair. A callable
    runs in the scene's preset's loop; its runs take turns for the GIL, the others run beside
    them. A journal knows a callable by its name only: give a changed function a new name, or
    a new ``out``. ``set``: applied to every run, after the rig's plant (``--set``).
    """
    names: list[str] = []
    own: dict = {}
    for law in laws:
        if isinstance(law, (str, os.PathLike)):
            name, f = os.fspath(law), None
        elif isinstance(law, tuple) and len(law) == 2 and callable(law[1]):
            name, f = str(law[0]), law[1]
        elif callable(law):
            name, f = getattr(law, "__name__", "law"), law
        else:
            raise TypeError(f"law {law!r}: a name, a callable or a (name, callable) pair")
        if name in names:
            raise ValueError(f"law `{name}` is given twice: name each law once")
        names.append(name)
        if f is not None:
            own[name] = f
    return Comparison(_ballplate.compare(os.fspath(scene), names, rigs=os.fspath(rigs),
                                         out=os.fspath(out), jobs=jobs, set=set, own=own))
