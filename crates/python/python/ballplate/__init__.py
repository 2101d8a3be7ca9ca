"""ballplate: the ball-on-plate digital twin (Zarzycki & Ławryńczuk, Sensors 2021) from Python.

Everything here calls the library the ``ballplate`` command calls:

* :func:`run` — one scene run as ``ballplate run`` runs it; ``.metrics`` is the dict
  ``ballplate run --json`` prints, ``.table()`` the run CSV's columns, ``.save(rrd, csv)``
  its files.
* :func:`replay`, :func:`sweep`, :func:`calibrate`, :func:`compare` — ``ballplate replay``,
  ``sweep`` (journal and resume included), ``calibrate`` and ``compare`` (Python callables
  among its laws) with the same options; results as the commands'
  ``--json`` objects with DataFrames (:mod:`ballplate.studies`). :func:`ballplate.ray.sweep`
  runs a sweep's points as Ray tasks and gives the same table.
* :class:`Twin` — the steppable twin, one control period per ``step``.
* :class:`PresetController` — the firmware's control loop with a scene's preset.
* ``gymnasium.make("ballplate/BallPlate-v1", scene=...)``, the environment a policy is
  learned on, one tick of the firmware's loop per step (:mod:`ballplate.env_v1`), and
  ``gymnasium.make_vec("ballplate/BallPlate-v1", num_envs=N,
  vectorization_mode="vector_entry_point", ...)``, N of them stepped in Rust
  (:mod:`ballplate.vector`), once this package is imported. ``BallPlate-v0`` is retired:
  ``gymnasium.make`` of it raises, naming v1 and :class:`Twin`.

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
from .studies import Calibration, Comparison, Replay, Sweep, calibrate, compare, replay, sweep

__all__ = [
    "CSV_HEADER",
    "Calibration",
    "Comparison",
    "Replay",
    "Sweep",
    "calibrate",
    "compare",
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

#: The environment: one step is one tick of the loop with the agent's action as its law.
ENV_ID = "ballplate/BallPlate-v1"
#: The same id, by the name it had beside v0.
ENV_V1_ID = ENV_ID
#: The id of the retired raw environment, registered only to say where its uses went.
RETIRED_ID = "ballplate/BallPlate-v0"
RETIRED = (
    f"{RETIRED_ID} is retired: learn on {ENV_ID} (gymnasium.make, or make_vec for the vector "
    "env); to send servo angles and read the panel, step ballplate.Twin"
)


def _retired(*args, **kwargs):
    import gymnasium

    raise gymnasium.error.DeprecatedEnv(RETIRED)


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # the environments need gymnasium; the rest does not
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="ballplate.env_v1:BallPlateEnvV1",
            vector_entry_point="ballplate.vector:BallPlateVectorEnv",
        )
    # Kept in the registry, refusing, rather than removed: Gymnasium's own message for a
    # missing v0 names v1 but not the Twin, which is where v0's raw use went.
    if RETIRED_ID not in gymnasium.registry:
        gymnasium.register(id=RETIRED_ID, entry_point=_retired, vector_entry_point=_retired)


_register()
