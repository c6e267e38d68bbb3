"""Grid searches of controller parameters on training paths (the paper's tuning protocol).

The paper picks s_h "for each implement position and velocity ... through an optimization
process performed on a separate set of trajectories", minimising the RMSE of the implement
error by grid search over [0.5, 3] m with a 1 cm step, and its field comparison uses parameters
"hand-tuned to reach the best possible results" for every method. :func:`grid_search` applies
that protocol to any controller of the registry: every candidate of a parameter grid drives the
implement along :func:`hitchtrack.paths.library.training_paths` (or any paths), and the
candidate with the lowest RMSE pooled over all samples of all paths wins.
:func:`horizon_grid_search` is the paper's s_h search, a one-axis grid of the predictive law.

Every (candidate, training path) pair is one
:class:`~hitchtrack.experiments.running.runs.RunSpec`, and all of them run through
:func:`hitchtrack.experiments.running.sweep.run_specs`: with the default
``engine="auto"`` the closed-form laws (predictive, backstepping, lateral servoing) run on the
compiled batch engine and the others (MPC, pure pursuit, Stanley) on the scalar one, in
chunks, on local processes or a Dask cluster (``scheduler``), with a resumable checkpoint.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.controllers import PREDICTIVE_PRESETS, PredictiveParams
from hitchtrack.controllers.parameter_sets import paper_params
from hitchtrack.controllers.registry import CONTROLLERS
from hitchtrack.experiments.running.runs import ENGINES, RunSpec
from hitchtrack.experiments.running.sweep import run_specs
from hitchtrack.observers import SIDESLIP_SOURCES
from hitchtrack.params import TERRAINS, TOOLS, ImplementPoint
from hitchtrack.paths import Path
from hitchtrack.paths.library import training_paths
from hitchtrack.simulation import PoseSensor

__all__ = [
    "SCENARIO_OPTIONS",
    "GridSearch",
    "HorizonSearch",
    "axis_value",
    "edge_limits",
    "expand_grid",
    "extend_grid",
    "grid_search",
    "horizon_grid",
    "horizon_grid_search",
]


def horizon_grid(low: float = 0.5, high: float = 3.0, step: float = 0.01) -> np.ndarray:
    """Horizons from ``low`` to ``high`` inclusive every ``step`` [m] (paper: 0.5–3 m, 1 cm)."""
    if not (0.0 < low <= high) or step <= 0.0:
        raise ValueError(f"need 0 < low <= high and step > 0, got {low}, {high}, {step}")
    count = math.floor((high - low) / step + 1e-9) + 1
    return np.round(low + step * np.arange(count), 10)


@dataclass(frozen=True)
class HorizonSearch:
    """Outcome of a horizon grid search.

    Attributes
    ----------
    horizons : ndarray
        The candidate s_h [m].
    rmse : ndarray
        Pooled RMSE of the true implement error over all training paths, per horizon [m]
        (inf where a run diverged or timed out).
    per_path_rmse : dict of str to ndarray
        RMSE per training path and horizon [m].
    best : float
        The s_h with the lowest pooled RMSE [m].
    params : PredictiveParams
        The base parameters with ``horizon_length = best``.
    """

    horizons: np.ndarray
    rmse: np.ndarray
    per_path_rmse: dict[str, np.ndarray]
    best: float
    params: PredictiveParams

    def near_optimal(self, tolerance: float = 0.05) -> tuple[float, float]:
        """Span of horizons [m] whose RMSE is within ``tolerance`` (relative) of the best."""
        good = self.horizons[self.rmse <= (1.0 + tolerance) * np.min(self.rmse)]
        return float(np.min(good)), float(np.max(good))



def _split_axis(axis: str) -> tuple[str, int | None]:
    """``"input_weights[1]"`` → ``("input_weights", 1)``; ``"gain"`` → ``("gain", None)``."""
    if axis.endswith("]") and "[" in axis:
        name, _, index = axis[:-1].partition("[")
        if not index.isdigit():
            raise ValueError(f"grid axis {axis!r}: the index must be a non-negative integer")
        return name, int(index)
    return axis, None


def axis_value(params: Any, axis: str) -> Any:
    """The value of grid axis ``axis`` (a field, or ``"field[i]"`` for a tuple component)."""
    name, index = _split_axis(axis)
    value = getattr(params, name)
    return value if index is None else value[index]


def expand_grid(base: Any, grid: Mapping[str, Sequence[Any]]) -> list[Any]:
    """Every combination of ``grid``'s values applied to the parameter dataclass ``base``.

    Parameters
    ----------
    base : dataclass instance
        Parameters whose other fields are kept.
    grid : mapping of str to sequence
        Axis → candidate values; the first axis varies slowest. An axis is a field name, or
        ``"field[i]"`` for component ``i`` of a tuple field (e.g. ``"input_weights[0]"``; the
        other components keep ``base``'s values).

    Returns
    -------
    list
        ``dataclasses.replace(base, ...)`` for each combination, in ``itertools.product``
        order. Each candidate is range-checked by its dataclass.

    Raises
    ------
    ValueError
        For an empty grid or axis, a field that ``base`` does not have, a bad component index,
        or a value its dataclass rejects.
    """
    if not dataclasses.is_dataclass(base) or isinstance(base, type):
        raise TypeError(f"base must be a parameter dataclass instance, got {base!r}")
    if not grid:
        raise ValueError("the grid needs at least one parameter axis")
    known = {item.name for item in dataclasses.fields(base)}
    for axis, values in grid.items():
        name, index = _split_axis(axis)
        if name not in known:
            raise ValueError(f"{type(base).__name__} has no parameter {name!r}; "
                             f"choose from {sorted(known)}")
        if index is not None:
            current = getattr(base, name)
            if not isinstance(current, tuple) or index >= len(current):
                raise ValueError(f"grid axis {axis!r}: {type(base).__name__}.{name} has no "
                                 f"component {index}")
        if isinstance(values, str) or len(values) == 0:
            raise ValueError(f"grid axis {axis!r} needs a non-empty sequence of values")
    axes = list(grid)
    candidates = []
    for combination in itertools.product(*(grid[axis] for axis in axes)):
        changes: dict[str, Any] = {}
        for axis, value in zip(axes, combination):
            name, index = _split_axis(axis)
            if index is None:
                changes[name] = value
            else:
                parts = list(changes.get(name, getattr(base, name)))
                parts[index] = value
                changes[name] = tuple(parts)
        candidates.append(dataclasses.replace(base, **changes))
    return candidates


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _numeric_edge(values: Sequence[Any], winner: Any) -> tuple[str, float, float] | None:
    """``(side, outer, inner)`` when ``winner`` is the lowest or highest of numeric ``values``.

    ``side`` is ``"low"`` or ``"high"``, ``outer`` the edge value and ``inner`` its neighbour;
    ``None`` for a winner inside the grid or an axis that is not all numbers.
    """
    numbers = sorted(value for value in values if _is_number(value))
    if len(numbers) < 2 or len(numbers) != len(values):
        return None
    if winner == numbers[-1]:
        return "high", numbers[-1], numbers[-2]
    if winner == numbers[0]:
        return "low", numbers[0], numbers[1]
    return None


def _beyond_edge(values: Sequence[Any], best: Any, axis: str) -> tuple[float | None, str]:
    """The next value past the winner's edge on ``axis``, or ``None`` and why there is none.

    Tries the geometric continuation (when every value is > 0), then the arithmetic one; a
    value the parameter dataclass rejects is skipped. The reason names the rejected values and
    the dataclass's message (its range check).
    """
    edge = _numeric_edge(values, axis_value(best, axis))
    if edge is None:
        return None, "the winner is not on a numeric edge"
    side, outer, inner = edge
    steps = [outer + (outer - inner)]
    if all(value > 0 for value in values):
        steps.insert(0, outer * (outer / inner))
    rejected = []
    for step in steps:
        candidate = float(f"{step:.4g}")
        try:
            expand_grid(best, {axis: (candidate,)})
        except ValueError as error:
            rejected.append(f"{candidate:g} ({error})")
            continue
        return candidate, ""
    return None, (f"{side} edge {outer:g}: {type(best).__name__} rejects the next value "
                  + " and ".join(rejected))


def extend_grid(grid: Mapping[str, Sequence[Any]], best: Any,
                edges: Sequence[str]) -> dict[str, tuple[Any, ...]] | None:
    """``grid`` with one more value beyond the winner on each numeric axis in ``edges``.

    The new value continues the grid's spacing past its end: geometric (ratio of the two
    outermost values) when every value of the axis is > 0, arithmetic otherwise or when the
    parameter dataclass rejects the geometric value. A value the dataclass rejects either way
    (out of its range) is not added (:func:`edge_limits` says which bound stopped it).

    Returns
    -------
    dict or None
        The extended grid, or ``None`` when no axis could be extended.
    """
    extended = {axis: tuple(values) for axis, values in grid.items()}
    changed = False
    for axis in edges:
        candidate, _ = _beyond_edge(extended[axis], best, axis)
        if candidate is not None:
            extended[axis] = (*extended[axis], candidate)
            changed = True
    return extended if changed else None


def edge_limits(grid: Mapping[str, Sequence[Any]], best: Any,
                edges: Sequence[str]) -> dict[str, str]:
    """Why each axis of ``edges`` cannot be widened further: its parameter's range.

    Parameters
    ----------
    grid : mapping of str to sequence
        The values tried per axis.
    best : dataclass instance
        The winner.
    edges : sequence of str
        Axes on which the winner is at an edge (:meth:`GridSearch.at_edge`).

    Returns
    -------
    dict of str to str
        Axis → the bound its dataclass enforces (e.g. ``"low edge 0.001: MPCParams rejects
        the next value ..."``), for the axes :func:`extend_grid` cannot extend; axes it can
        extend are left out.
    """
    limits = {}
    for axis in edges:
        candidate, reason = _beyond_edge(tuple(grid[axis]), best, axis)
        if candidate is None:
            limits[axis] = reason
    return limits


@dataclass(frozen=True)
class GridSearch:
    """Outcome of :func:`grid_search`.

    Attributes
    ----------
    controller : str
        Registry name of the tuned controller.
    implement : ImplementPoint
        The mount it was tuned for.
    axes : tuple of str
        The parameter names that varied.
    candidates : tuple
        The parameter dataclasses tried, in grid order.
    rmse : ndarray
        Pooled RMSE of the true implement error over all training paths, per candidate [m]
        (inf where any run diverged or timed out).
    per_path_rmse : dict of str to ndarray
        RMSE per training path and candidate [m] (inf for a failed run).
    """

    controller: str
    implement: ImplementPoint
    axes: tuple[str, ...]
    candidates: tuple[Any, ...]
    rmse: np.ndarray
    per_path_rmse: dict[str, np.ndarray]

    @property
    def best_index(self) -> int:
        """Index of the candidate with the lowest pooled RMSE (the first one on ties)."""
        if not np.any(np.isfinite(self.rmse)):
            raise ValueError(f"every candidate of {self.controller} failed on a training path")
        return int(np.argmin(self.rmse))

    @property
    def best(self) -> Any:
        """The winning parameters."""
        return self.candidates[self.best_index]

    @property
    def best_rmse(self) -> float:
        """Pooled RMSE of the winner [m]."""
        return float(self.rmse[self.best_index])

    @property
    def failures(self) -> int:
        """Number of candidates with at least one failed (diverged, timed out) run."""
        return int(np.sum(~np.isfinite(self.rmse)))

    def values(self, axis: str) -> np.ndarray:
        """The value of parameter ``axis`` of every candidate, aligned with :attr:`rmse`."""
        if axis not in self.axes:
            raise ValueError(f"{axis!r} is not an axis of this search; axes: {self.axes}")
        return np.asarray([axis_value(candidate, axis) for candidate in self.candidates])

    def grid(self) -> dict[str, tuple[Any, ...]]:
        """The values tried along each axis, in first-seen order."""
        return {axis: tuple(dict.fromkeys(axis_value(candidate, axis)
                                          for candidate in self.candidates))
                for axis in self.axes}

    def at_edge(self) -> tuple[str, ...]:
        """Numeric axes along which the winner is the smallest or largest value tried.

        A winner at an edge means the optimum may lie outside the grid (see
        :func:`extend_grid`). Boolean and categorical axes have no edge.
        """
        best = self.best
        edges = []
        for axis, tried in self.grid().items():
            numbers = [value for value in tried if _is_number(value)]
            if len(numbers) < 2 or len(numbers) != len(tried):
                continue
            if axis_value(best, axis) in (min(numbers), max(numbers)):
                edges.append(axis)
        return tuple(edges)


#: Keys of ``scenario_options`` that :func:`grid_search` understands (the scenario fields a
#: :class:`~hitchtrack.experiments.running.runs.RunSpec` describes).
SCENARIO_OPTIONS = ("terrain", "tool", "sensor", "gnss_noise", "seed")


def _preset_name(value: Any, presets: Mapping[str, Any], kind: str) -> str:
    """The preset name of ``value`` (a name, or a preset object equal to the named preset)."""
    if isinstance(value, str):
        if value not in presets:
            raise ValueError(f"unknown {kind} {value!r}; choose one of {sorted(presets)}")
        return value
    name = getattr(value, "name", None)
    if isinstance(name, str) and presets.get(name) == value:
        return name
    raise ValueError(f"the {kind} of a grid search must be one of the presets "
                     f"{sorted(presets)} (by name or object), got {value!r}")


def _spec_fields(scenario_options: Mapping[str, Any] | None) -> dict[str, Any]:
    """``scenario_options`` as :class:`~hitchtrack.experiments.running.runs.RunSpec` fields.

    Raises
    ------
    ValueError
        For an option that is not in :data:`SCENARIO_OPTIONS`, a terrain or tool that is not a
        preset, or both ``sensor`` and ``gnss_noise``.
    """
    options = dict(scenario_options or {})
    unknown = sorted(set(options) - set(SCENARIO_OPTIONS))
    if unknown:
        raise ValueError(f"grid_search does not support the scenario options {unknown}; "
                         f"it supports {list(SCENARIO_OPTIONS)}")
    fields: dict[str, Any] = {}
    if "terrain" in options:
        fields["terrain"] = _preset_name(options["terrain"], TERRAINS, "terrain")
    if "tool" in options:
        fields["tool"] = _preset_name(options["tool"], TOOLS, "tool")
    if "sensor" in options and "gnss_noise" in options:
        raise ValueError("give the pose noise as 'sensor' or as 'gnss_noise', not both")
    if "sensor" in options:
        sensor = options["sensor"]
        if not isinstance(sensor, PoseSensor):
            raise TypeError(f"scenario option 'sensor' must be a PoseSensor, got {sensor!r}")
        fields["gnss_noise"] = (None if sensor.is_perfect else
                                (sensor.position_noise, sensor.heading_noise))
    elif options.get("gnss_noise") is not None:
        position, heading = options["gnss_noise"]
        fields["gnss_noise"] = (float(position), float(heading))
    if "seed" in options:
        fields["seed"] = int(options["seed"])
    return fields


def grid_search(
    controller: str,
    implement: ImplementPoint,
    grid: Mapping[str, Sequence[Any]],
    *,
    base_params: Any = None,
    paths: Mapping[str, Path] | None = None,
    speed: float = 1.0,
    sideslip: str = "none",
    scenario_options: Mapping[str, Any] | None = None,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> GridSearch:
    """Find the parameters of ``controller`` with the lowest pooled RMSE on training paths.

    Parameters
    ----------
    controller : str
        Registry name (:data:`hitchtrack.controllers.registry.CONTROLLERS`).
    implement : ImplementPoint
        The mount to tune for.
    grid : mapping of str to sequence
        Parameter name → candidate values (see :func:`expand_grid`).
    base_params : dataclass, optional
        Values of the parameters not in ``grid``; the controller's simulation parameters
        (:func:`~hitchtrack.controllers.parameter_sets.paper_params`) by default.
    paths : mapping of str to Path, optional
        Training paths; :func:`hitchtrack.paths.library.training_paths` by default.
    speed : float
        Forward speed [m/s].
    sideslip : {"none", "observer", "oracle"}
        Sideslip source of every run.
    scenario_options : mapping, optional
        Scenario conditions of every run (:data:`SCENARIO_OPTIONS`): ``terrain`` and ``tool``
        (preset names, or the preset objects of :data:`hitchtrack.params.TERRAINS` /
        :data:`~hitchtrack.params.TOOLS`), ``sensor`` (a
        :class:`~hitchtrack.simulation.PoseSensor`) or ``gnss_noise`` ((position std [m],
        heading std [rad])), and ``seed``. Unset ones take the
        :class:`~hitchtrack.experiments.running.runs.RunSpec` defaults (wet soil, no tool, perfect
        pose, seed 0).
    engine : {"auto", "batch", "scalar"}
        Simulation engine (:func:`~hitchtrack.experiments.running.runs.simulate_many`): with
        ``"auto"`` the closed-form controllers run on the compiled batch engine and the others
        on the scalar one.
    workers : int
        Worker processes.
    scheduler : str, optional
        Address of a Dask scheduler to run on instead of local processes.
    progress : bool
        Show a progress bar.
    checkpoint : path-like, optional
        JSON-lines file that makes an interrupted search resumable.

    Returns
    -------
    GridSearch
        Every candidate with its scores.

    Raises
    ------
    ValueError
        For an unknown controller, sideslip source or engine, a bad grid, an unsupported
        scenario option, or no training path.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; choose one of {sorted(CONTROLLERS)}")
    if sideslip not in SIDESLIP_SOURCES:
        raise ValueError(f"unknown sideslip source {sideslip!r}; choose one of "
                         f"{SIDESLIP_SOURCES}")
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f"speed must be a finite speed > 0 m/s, got {speed}")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    base = base_params if base_params is not None else paper_params(controller, implement)
    candidates = expand_grid(base, grid)
    training = dict(paths) if paths is not None else training_paths()
    if not training:
        raise ValueError("need at least one training path")
    fields = _spec_fields(scenario_options)
    specs = [RunSpec(path=path, path_name=name, controller=controller, implement=implement,
                     speed=float(speed), params=candidate, sideslip=sideslip, **fields)
             for candidate in candidates for name, path in training.items()]
    # A value listed twice on an axis gives the same run twice: simulate it once.
    unique = list({spec.key(): spec for spec in specs}.values())
    finished = run_specs(unique, engine=engine, workers=workers, scheduler=scheduler,
                         progress=progress, checkpoint=checkpoint,
                         desc=f"tune {controller} {implement.label()}")
    by_key = {spec.key(): outcome for spec, outcome in zip(unique, finished)}
    outcomes = [by_key[spec.key()] for spec in specs]
    names = list(training)
    per_path = {name: np.empty(len(candidates)) for name in names}
    pooled = np.empty(len(candidates))
    for i in range(len(candidates)):
        total = 0.0
        count = 0
        failed = False
        for j, name in enumerate(names):
            outcome = outcomes[i * len(names) + j]
            samples = max(1, outcome.samples)
            per_path[name][i] = (math.sqrt(outcome.sum_squares / samples)
                                 if outcome.completed else math.inf)
            failed = failed or not outcome.completed
            total += outcome.sum_squares
            count += outcome.samples
        pooled[i] = math.inf if failed or count == 0 else math.sqrt(total / count)
    return GridSearch(controller=controller, implement=implement, axes=tuple(grid),
                      candidates=tuple(candidates), rmse=pooled, per_path_rmse=per_path)


def horizon_grid_search(
    implement: ImplementPoint,
    *,
    horizons: Sequence[float] | np.ndarray | None = None,
    paths: Mapping[str, Path] | None = None,
    speed: float = 1.0,
    base_params: PredictiveParams | None = None,
    scenario_options: Mapping[str, Any] | None = None,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> HorizonSearch:
    """Find the s_h that minimises the pooled RMSE of the implement error on training paths.

    The paper's s_h search: :func:`grid_search` of the predictive law along ``horizon_length``
    only, without a sideslip estimate.

    Parameters
    ----------
    implement : ImplementPoint
        The mount to tune for.
    horizons : sequence of float, optional
        Candidate s_h [m]; :func:`horizon_grid` () (0.5–3 m every 1 cm) by default.
    base_params : PredictiveParams, optional
        λ, k_ψ, n_h to keep; ``PREDICTIVE_PRESETS["simulation"]`` by default.
    paths, speed, scenario_options, engine, workers, scheduler, progress, checkpoint
        As in :func:`grid_search`.

    Returns
    -------
    HorizonSearch
        Scores and the best horizon.
    """
    grid = horizon_grid() if horizons is None else np.asarray(horizons, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or np.any(~np.isfinite(grid)) or np.any(grid <= 0):
        raise ValueError("horizons must be a non-empty 1-D sequence of finite lengths > 0 m")
    base = base_params if base_params is not None else PREDICTIVE_PRESETS["simulation"]
    search = grid_search("predictive", implement, {"horizon_length": [float(h) for h in grid]},
                         base_params=base, paths=paths, speed=speed,
                         scenario_options=scenario_options, engine=engine, workers=workers,
                         scheduler=scheduler, progress=progress, checkpoint=checkpoint)
    best = float(grid[search.best_index]) if np.any(np.isfinite(search.rmse)) else float(grid[0])
    return HorizonSearch(horizons=grid, rmse=search.rmse, per_path_rmse=search.per_path_rmse,
                         best=best, params=dataclasses.replace(base, horizon_length=best))
