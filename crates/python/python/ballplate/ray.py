"""A sweep's points as Ray tasks: ``ballplate.ray.sweep(path, ...)`` gives the table
``ballplate sweep`` writes, with the runs spread over a Ray cluster (or a local
``ray.init()``).

The library does each step: it expands and validates the sweep on the driver (a bad key
raises ``ValueError`` before any task starts), each task runs one point with the sweep's point
runner (the scene's preset, software in the loop) inside a worker's ``ballplate`` — the point
travels as its scene's TOML text, so the workers need the package but not the scene files —
and the driver writes the table with the sweep's table writer (``OUT/sweep.csv`` and its
manifest, or the shard's, for ``ballplate sweep-merge``). There is no journal: Ray retries a
lost task itself; Ctrl-C cancels the tasks and writes nothing.
"""

from __future__ import annotations

from . import _ballplate
from .studies import Sweep

__all__ = ["sweep"]


def _run_point(point: dict) -> dict:
    from ballplate import _ballplate as native  # imported in the Ray worker

    return native.sweep_point(point)


def sweep(sweep, *, out=None, shard=None, set=None, plant=None, num_cpus: float = 1,
          **remote_options) -> Sweep:
    """Runs the sweep file's points (or a shard's, ``"I/N"``) as Ray tasks of ``num_cpus``
    each and returns the :class:`ballplate.studies.Sweep` that ``ballplate.sweep`` returns for
    the same file: the same table, byte for byte. ``out``: also write the table and manifest
    there. ``set``/``plant``: as ``--set``/``--plant``. Other keyword arguments go to
    ``ray.remote`` (``memory=``, ``resources=``, ``max_retries=``, …). Ray must be initialised
    (``ray.init(...)``) or it starts a local instance, as any first task does.
    """
    import ray

    plan = _ballplate.sweep_points(sweep, shard=shard, set=set, plant=plant)
    task = ray.remote(num_cpus=num_cpus, **remote_options)(_run_point)
    refs = [task.remote(p) for p in plan["points"]]
    try:
        entries = ray.get(refs)
    except BaseException:
        for r in refs:
            ray.cancel(r)
        raise
    return Sweep(_ballplate.sweep_table(plan, entries, out))
