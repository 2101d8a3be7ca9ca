"""ballplate: the ball-on-plate digital twin (Zarzycki & Ławryńczuk, Sensors 2021) from Python.

Everything here calls the library the ``ballplate`` command calls:

* :func:`run` — one scene run as ``ballplate run`` runs it; ``.metrics`` is the dict
  ``ballplate run --json`` prints, ``.table()`` the run CSV's columns, ``.save(rrd, csv)``
  its files.
* :func:`replay`, :func:`sweep`, :func:`calibrate` — ``ballplate replay``, ``sweep`` (journal
  and resume included) and ``calibrate`` with the same options; results as the commands'
  ``--json`` objects with DataFrames (:mod:`ballplate.studies`). :func:`ballplate.ray.sweep`
  runs a sweep's points as Ray tasks and gives the same table.
* :class:`Twin` — the steppable twin, one control period per ``step``.
* :class:`PresetController` — the firmware's control loop with a scene's preset.
* ``gymnasium.make("ballplate/BallPlate-v0", scene=...)`` and
  ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` once this package is
  imported (see :mod:`ballplate.env` and :mod:`ballplate.vector`);
  ``gymnasium.make("ballplate/BallPlate-v1", scene=...)``, the environment a policy is learned
  on, one tick of the firmware's loop per step (:mod:`ballplate.env_v1`).

Bad input (a scene, a ``set`` key) raises ``ValueError`` with the command line's one-line
message; Ctrl-C during a run, replay, sweep or calibration raises ``KeyboardInterrupt`` and leaves no
partial file.
"""

from ._ballplate import (
    CSV_HEADER,
    PresetController,
    Run,
    TickRecord,
    Twin,
    __version__,
    load_scene as check,
    run,
)
from .studies import Calibration, Replay, Sweep, calibrate, replay, sweep

__all__ = [
    "CSV_HEADER",
    "Calibration",
    "Replay",
    "Sweep",
    "calibrate",
    "replay",
    "sweep",
    "PresetController",
    "Run",
    "TickRecord",
    "Twin",
    "__version__",
    "check",
    "run",
]

ENV_ID = "ballplate/BallPlate-v0"
#: The learning environment: one step is one tick of the loop with the policy as its law.
ENV_V1_ID = "ballplate/BallPlate-v1"


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # the environments need gymnasium; the rest does not
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="ballplate.env:BallPlateEnv",
            vector_entry_point="ballplate.vector:BallPlateVectorEnv",
        )
    if ENV_V1_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_V1_ID, entry_point="ballplate.env_v1:BallPlateEnvV1")


_register()
