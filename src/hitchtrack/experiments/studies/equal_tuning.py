"""Every method tuned the same way: the ``"tuned"`` parameter set of the studies.

The paper's comparison says of its Table "parameters_expe3": "All parameters have been
hand-tuned to reach the best possible results on the given trajectory" — on the authors' robot.
Those values do not carry over to this simulator (``docs/studies.md``), so a fair replay of the
comparison tunes every method again, here, by one protocol:

* each controller has a grid of its main gains (:data:`TUNING_GRIDS`), fixed before any result
  was seen and covering the range where the law is stable at 1 m/s;
* every candidate drives each mount along the five training paths
  (:func:`hitchtrack.paths.library.training_paths`, none of which is the validation path) in the
  studies' conditions (:data:`TUNING_CONDITIONS`: damp grass, the sideslip observer, 1 m/s);
* the candidate with the lowest RMSE of the implement error pooled over all training samples
  wins (the paper's objective for s_h), per controller and mount;
* when the winner sits on the first or last value of a numeric axis, that axis gets one more
  value beyond it (:func:`hitchtrack.experiments.running.grid_search.extend_grid`) and the
  search runs again, so that no method is held back by its grid: at most
  :data:`CLOSED_FORM_EXTENSIONS` times for the closed-form laws
  (:data:`~hitchtrack.experiments.running.runs.BATCH_CONTROLLERS`, whose runs are cheap on the batch
  engine), at most :data:`MAX_EXTENSIONS` times for the others (the MPC's runs are slow);
* a winner still on an edge is reported with its reason (:attr:`TuningRun.edge_notes`): the
  cap on widenings was reached, or the next value is outside the range its parameter
  dataclass accepts (which bound).

The closed-form laws run on the compiled batch engine and the others on the scalar one
(``engine="auto"`` of :func:`~hitchtrack.experiments.running.grid_search.grid_search`).

``hitchtrack tune`` runs the protocol and writes the winners to a JSON file; the file shipped as
``hitchtrack/data/tuned_presets.json`` is the output of ``hitchtrack tune --write-presets``, and
:func:`~hitchtrack.controllers.parameter_sets.tuned_params` reads it (the presets document is
loaded by :mod:`hitchtrack.controllers.parameter_sets`, below this module, so that the registry
and the studies read the ``"tuned"`` set without importing the tuning protocol). The MPC is
tuned for the front mounts only: with a rear mount it diverges (the paper's finding, study
``rear-mpc``).
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from hitchtrack.controllers.parameter_sets import (
    PRESETS_RESOURCE,
    load_tuned_presets,
    params_from_json,
    params_to_json,
    tuned_params,
)
from hitchtrack.controllers.registry import CONTROLLERS
from hitchtrack.experiments.running.grid_search import (
    GridSearch,
    axis_value,
    edge_limits,
    extend_grid,
    grid_search,
)
from hitchtrack.experiments.running.runs import BATCH_CONTROLLERS
from hitchtrack.params import mount, terrain
from hitchtrack.paths.library import training_paths

# PRESETS_RESOURCE, load_tuned_presets, params_from_json, params_to_json and tuned_params live
# in hitchtrack.controllers.parameter_sets (the "tuned" parameter set reads the presets); they
# are re-exported here beside the protocol that writes the presets document.
__all__ = [
    "CLOSED_FORM_EXTENSIONS",
    "MAX_EXTENSIONS",
    "PRESETS_RESOURCE",
    "TUNED_CONTROLLERS",
    "TUNING_CONDITIONS",
    "TUNING_GRIDS",
    "TuningRun",
    "extension_cap",
    "load_tuned_presets",
    "params_from_json",
    "params_to_json",
    "tune_controllers",
    "tuned_params",
]

#: Candidate values per controller and parameter (fixed before tuning; ``docs/tuning.md``).
TUNING_GRIDS: dict[str, dict[str, tuple[Any, ...]]] = {
    "lateral-servoing": {
        "derivative_gain": (0.5, 0.7, 1.0, 1.5, 2.0, 3.0),
        "proportional_gain": (0.06, 0.13, 0.25, 0.5, 1.0, 2.0),
    },
    "backstepping": {
        "position_gain": (0.15, 0.3, 0.5, 0.8, 1.2),
        "heading_gain": (0.4, 0.6, 1.0, 1.5, 2.5),
    },
    "mpc": {
        "input_weights[0]": (0.015, 0.15, 1.5),
        "input_weights[1]": (0.1, 1.0, 10.0),
        "horizon_time": (1.0, 2.0),
    },
    "predictive": {
        "convergence_rate": (0.15, 0.3, 0.5, 0.8, 1.2),
        "heading_gain": (0.4, 0.6, 1.0, 1.5, 2.5),
        "horizon_length": (0.5, 1.0, 1.5, 2.0, 3.0, 4.0),
    },
    "pure-pursuit": {
        "lookahead_distance": (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0),
        "lookahead_time": (0.0, 0.5, 1.0),
    },
    "stanley": {
        "gain": (0.5, 1.0, 2.0, 4.0, 8.0),
        "softening": (0.5, 1.0, 2.0),
        "curvature_feedforward": (False, True),
    },
}

#: How many times a grid is widened when its winner is on an edge (the MPC, pure pursuit and
#: Stanley: scalar-engine runs, the MPC's slow).
MAX_EXTENSIONS = 2
#: The same limit for the closed-form laws (:data:`~hitchtrack.experiments.running.runs.
#: BATCH_CONTROLLERS`), whose runs are cheap on the batch engine: enough for every winner of
#: the shipped tuning to leave the edges it can leave.
CLOSED_FORM_EXTENSIONS = 8

#: Controllers tuned by default, in the studies' order.
TUNED_CONTROLLERS = tuple(TUNING_GRIDS)

#: The conditions of the tuning runs: those of the studies ``methods``, ``mounts``, ``ablation``.
TUNING_CONDITIONS: dict[str, Any] = {"terrain": "damp-grass", "sideslip": "observer",
                                     "speed": 1.0}

#: Controllers that are not tuned for rear mounts, and why.
_FRONT_ONLY = {"mpc": "the MPC diverges with a rear mount (study rear-mpc)"}


@dataclass(frozen=True)
class TuningRun:
    """The searches of one :func:`tune_controllers` call.

    Attributes
    ----------
    searches : tuple of GridSearch
        One per (mount, controller) pair that was tuned.
    conditions : dict
        Terrain, sideslip source, speed and training path names.
    skipped : dict
        ``"mount/controller"`` → why it was not tuned.
    max_extensions : int
        The limit on grid widenings the run used for the controllers outside
        :data:`~hitchtrack.experiments.running.runs.BATCH_CONTROLLERS`.
    grids : dict
        Controller → the starting grid it was searched on (before any widening).
    closed_form_extensions : int
        The limit on grid widenings for the closed-form laws.
    extensions : dict
        ``"mount/controller"`` → how many times its grid was widened.
    edge_notes : dict
        ``"mount/controller"`` → {axis: why the winner is still on that edge}, for every axis
        of :meth:`GridSearch.at_edge`: the cap on widenings, or the bound of the parameter's
        range that the next value would cross.
    """

    searches: tuple[GridSearch, ...]
    conditions: dict[str, Any]
    skipped: dict[str, str]
    max_extensions: int = MAX_EXTENSIONS
    grids: dict[str, dict[str, tuple[Any, ...]]] = dataclasses.field(default_factory=dict)
    closed_form_extensions: int = CLOSED_FORM_EXTENSIONS
    extensions: dict[str, int] = dataclasses.field(default_factory=dict)
    edge_notes: dict[str, dict[str, str]] = dataclasses.field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The presets document: conditions, objective, grids, winners and their scores."""
        presets: dict[str, dict[str, Any]] = {}
        for search in self.searches:
            label = search.implement.label()
            entry = {
                "params": params_to_json(search.best),
                "rmse": search.best_rmse,
                "candidates": len(search.candidates),
                "failed_candidates": search.failures,
                "grid": {axis: list(values) for axis, values in search.grid().items()},
                "at_grid_edge": list(search.at_edge()),
                "edge_reasons": dict(self.edge_notes.get(_key(search), {})),
                "extensions": self.extensions.get(_key(search), 0),
            }
            presets.setdefault(label, {})[search.controller] = entry
        tuned = sorted({search.controller for search in self.searches})
        return {
            "objective": "pooled RMSE of the true implement error over the training paths [m]",
            "conditions": self.conditions,
            "grids": {name: {axis: list(values) for axis, values in self.grids[name].items()}
                      for name in tuned if name in self.grids},
            "max_extensions": self.max_extensions,
            "closed_form_extensions": self.closed_form_extensions,
            "skipped": self.skipped,
            "presets": presets,
        }


def _key(search: GridSearch) -> str:
    return f"{search.implement.label()}/{search.controller}"


def extension_cap(controller: str, max_extensions: int = MAX_EXTENSIONS,
                  closed_form_extensions: int = CLOSED_FORM_EXTENSIONS) -> int:
    """How many times :func:`tune_controllers` may widen ``controller``'s grid."""
    return closed_form_extensions if controller in BATCH_CONTROLLERS else max_extensions


def _edge_notes(search: GridSearch, edges: Sequence[str], widened: int,
                cap: int) -> dict[str, str]:
    """Axis → ``"bound: …"`` (the dataclass rejects the next value) or ``"cap: …"``."""
    grid = search.grid()
    bounds = edge_limits(grid, search.best, edges)
    notes = {}
    for axis in edges:
        if axis in bounds:
            notes[axis] = f"bound: {bounds[axis]}"
            continue
        value = axis_value(search.best, axis)
        side = "high" if value == max(grid[axis]) else "low"
        notes[axis] = (f"cap: {side} edge {value:g} after {widened} widening"
                       f"{'' if widened == 1 else 's'} (limit {cap})")
    return notes


def tune_controllers(
    *,
    mounts: Sequence[str] = ("FL", "FR", "RL", "RR"),
    controllers: Sequence[str] = TUNED_CONTROLLERS,
    grids: Mapping[str, Mapping[str, Sequence[Any]]] | None = None,
    terrain_name: str = TUNING_CONDITIONS["terrain"],
    sideslip: str = TUNING_CONDITIONS["sideslip"],
    speed: float = TUNING_CONDITIONS["speed"],
    paths: Mapping[str, Any] | None = None,
    max_extensions: int = MAX_EXTENSIONS,
    closed_form_extensions: int = CLOSED_FORM_EXTENSIONS,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> TuningRun:
    """Tune every controller for every mount by :func:`~.grid_search.grid_search`.

    Parameters
    ----------
    mounts : sequence of str
        Mount names (:data:`hitchtrack.params.MOUNTS`).
    controllers : sequence of str
        Registry names; each needs a grid in ``grids``.
    grids : mapping, optional
        Controller → parameter grid; :data:`TUNING_GRIDS` by default.
    terrain_name : str
        Terrain preset of the runs.
    sideslip : str
        Sideslip source of the runs.
    speed : float
        [m/s].
    paths : mapping of str to Path, optional
        Training paths (:func:`hitchtrack.paths.library.training_paths` by default).
    max_extensions : int
        Widen a grid whose winner is on an edge at most this many times (0: never), for the
        controllers outside :data:`~hitchtrack.experiments.running.runs.BATCH_CONTROLLERS`.
    closed_form_extensions : int
        The same limit for the closed-form laws.
    engine : {"auto", "batch", "scalar"}
        Simulation engine of the runs (see :func:`~.grid_search.grid_search`).
    workers : int
        Worker processes.
    scheduler : str, optional
        Address of a Dask scheduler to run on instead of local processes.
    progress : bool
        Show progress bars.
    checkpoint : path-like, optional
        JSON-lines file shared by all searches: an interrupted tuning resumes where it stopped.

    Returns
    -------
    TuningRun
        The searches, the conditions and what was skipped.

    Raises
    ------
    ValueError
        For an unknown mount, controller, terrain or sideslip source, or a controller without
        a grid.
    """
    chosen_grids = dict(TUNING_GRIDS if grids is None else grids)
    implements = [mount(name) for name in mounts]
    for name in controllers:
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}")
        if name not in chosen_grids:
            raise ValueError(f"no tuning grid for controller {name!r}")
    for label, limit in (("max_extensions", max_extensions),
                         ("closed_form_extensions", closed_form_extensions)):
        if isinstance(limit, bool) or not isinstance(limit, int) or limit < 0:
            raise ValueError(f"{label} must be an integer >= 0, got {limit!r}")
    ground = terrain(terrain_name)
    training = dict(paths) if paths is not None else training_paths()
    searches = []
    skipped = {}
    extensions: dict[str, int] = {}
    edge_notes: dict[str, dict[str, str]] = {}
    with tempfile.TemporaryDirectory(prefix="hitchtrack-tune-") as scratch:
        # Widened grids rerun only their new candidates: finished runs live in the checkpoint.
        store = checkpoint if checkpoint is not None else os.path.join(scratch, "runs.jsonl")
        for implement in implements:
            for name in controllers:
                if name in _FRONT_ONLY and not implement.is_front:
                    skipped[f"{implement.label()}/{name}"] = _FRONT_ONLY[name]
                    continue
                grid: Mapping[str, Sequence[Any]] = dict(chosen_grids[name])
                cap = extension_cap(name, max_extensions, closed_form_extensions)
                widened = 0
                while True:
                    search = grid_search(
                        name, implement, grid, paths=training, speed=speed, sideslip=sideslip,
                        scenario_options={"terrain": ground.name}, engine=engine,
                        workers=workers, scheduler=scheduler, progress=progress,
                        checkpoint=store)
                    wider = (extend_grid(grid, search.best, search.at_edge())
                             if widened < cap else None)
                    if wider is None:
                        break
                    grid = wider
                    widened += 1
                searches.append(search)
                key = _key(search)
                extensions[key] = widened
                edges = search.at_edge()
                if edges:
                    edge_notes[key] = _edge_notes(search, edges, widened, cap)
    conditions = {"terrain": ground.name, "sideslip": sideslip, "speed": speed,
                  "paths": list(training)}
    starting_grids = {name: {axis: tuple(values) for axis, values in chosen_grids[name].items()}
                      for name in controllers}
    return TuningRun(searches=tuple(searches), conditions=conditions, skipped=skipped,
                     max_extensions=max_extensions, grids=starting_grids,
                     closed_form_extensions=closed_form_extensions, extensions=extensions,
                     edge_notes=edge_notes)
