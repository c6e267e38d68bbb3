"""Grid searches of controller parameters on training paths (the paper's tuning protocol).

The paper picks s_h "for each implement position and velocity ... through an optimization
process performed on a separate set of trajectories", minimising the RMSE of the implement
error by grid search over [0.5, 3] m with a 1 cm step, and its field comparison uses parameters
"hand-tuned to reach the best possible results" for every method. :func:`grid_search` applies
that protocol to any controller of the registry: every candidate of a parameter grid drives the
implement along :func:`hitchtrack.paths.library.training_paths` (or any paths), and the
candidate with the lowest RMSE pooled over all samples of all paths wins.
:func:`horizon_grid_search` is the paper's s_h search, a one-axis grid of the predictive law.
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
from hitchtrack.experiments.parallel import run_tasks
from hitchtrack.experiments.parameter_sets import paper_params
from hitchtrack.experiments.registry import CONTROLLERS, make_controller
from hitchtrack.observers import SIDESLIP_SOURCES, make_sideslip
from hitchtrack.params import ImplementPoint
from hitchtrack.paths import Path
from hitchtrack.paths.library import training_paths
from hitchtrack.simulation import Scenario, simulate

__all__ = [
    "GridSearch",
    "HorizonSearch",
    "axis_value",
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


def extend_grid(grid: Mapping[str, Sequence[Any]], best: Any,
                edges: Sequence[str]) -> dict[str, tuple[Any, ...]] | None:
    """``grid`` with one more value beyond the winner on each numeric axis in ``edges``.

    The new value continues the grid's spacing past its end: geometric (ratio of the two
    outermost values) when every value of the axis is > 0, arithmetic otherwise or when the
    parameter dataclass rejects the geometric value. A value the dataclass rejects either way
    (out of its range) is not added.

    Returns
    -------
    dict or None
        The extended grid, or ``None`` when no axis could be extended.
    """
    extended = {axis: tuple(values) for axis, values in grid.items()}
    changed = False
    for axis in edges:
        values = sorted(value for value in extended[axis] if _is_number(value))
        if len(values) < 2 or len(values) != len(extended[axis]):
            continue
        winner = axis_value(best, axis)
        if winner == values[-1]:
            outer, inner = values[-1], values[-2]
        elif winner == values[0]:
            outer, inner = values[0], values[1]
        else:
            continue
        steps = [outer + (outer - inner)]
        if all(value > 0 for value in values):
            steps.insert(0, outer * (outer / inner))
        for step in steps:
            candidate = float(f"{step:.4g}")
            try:
                expand_grid(best, {axis: (candidate,)})
            except ValueError:
                continue
            extended[axis] = (*extended[axis], candidate)
            changed = True
            break
    return extended if changed else None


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


@dataclass(frozen=True)
class _Task:
    controller: str
    path_name: str
    path: Path
    implement: ImplementPoint
    params: Any
    speed: float
    sideslip: str
    scenario_options: tuple[tuple[str, Any], ...]

    def key(self) -> str:
        return (f"{self.controller}|{self.path_name}|{self.implement.forward:g},"
                f"{self.implement.left:g}|{self.speed:g}|{self.sideslip}|{self.params!r}|"
                f"{self.scenario_options!r}")


def _run(task: _Task) -> dict[str, float]:
    scenario = Scenario(path=task.path, implement=task.implement, speed=task.speed,
                        **dict(task.scenario_options))
    controller = make_controller(task.controller, task.implement, vehicle=scenario.vehicle,
                                 params=task.params, path=task.path)
    result = simulate(scenario, controller,
                      sideslip=make_sideslip(task.sideslip, vehicle=scenario.vehicle))
    s = result.trace.implement_s
    inside = (s >= 0.0) & (s <= task.path.length)
    errors = result.trace.implement_error[inside]
    return {
        "sum_squares": float(np.sum(errors**2)),
        "samples": int(errors.size),
        "completed": result.completed,
    }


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
    workers: int = 1,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> GridSearch:
    """Find the parameters of ``controller`` with the lowest pooled RMSE on training paths.

    Parameters
    ----------
    controller : str
        Registry name (:data:`hitchtrack.experiments.registry.CONTROLLERS`).
    implement : ImplementPoint
        The mount to tune for.
    grid : mapping of str to sequence
        Parameter name → candidate values (see :func:`expand_grid`).
    base_params : dataclass, optional
        Values of the parameters not in ``grid``; the controller's simulation parameters
        (:func:`~hitchtrack.experiments.parameter_sets.paper_params`) by default.
    paths : mapping of str to Path, optional
        Training paths; :func:`hitchtrack.paths.library.training_paths` by default.
    speed : float
        Forward speed [m/s].
    sideslip : {"none", "observer", "oracle"}
        Sideslip source of every run.
    scenario_options : mapping, optional
        Extra :class:`~hitchtrack.simulation.Scenario` fields (``terrain``, ``tool``, …).
    workers : int
        Worker processes.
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
        For an unknown controller or sideslip source, a bad grid, or no training path.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; choose one of {sorted(CONTROLLERS)}")
    if sideslip not in SIDESLIP_SOURCES:
        raise ValueError(f"unknown sideslip source {sideslip!r}; choose one of "
                         f"{SIDESLIP_SOURCES}")
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f"speed must be a finite speed > 0 m/s, got {speed}")
    base = base_params if base_params is not None else paper_params(controller, implement)
    candidates = expand_grid(base, grid)
    training = dict(paths) if paths is not None else training_paths()
    if not training:
        raise ValueError("need at least one training path")
    options = tuple(sorted((scenario_options or {}).items()))
    tasks = [_Task(controller, name, path, implement, candidate, float(speed), sideslip, options)
             for candidate in candidates for name, path in training.items()]
    outcomes = run_tasks(_run, tasks, key=_Task.key, workers=workers, progress=progress,
                         desc=f"tune {controller} {implement.label()}", checkpoint=checkpoint)
    names = list(training)
    per_path = {name: np.empty(len(candidates)) for name in names}
    pooled = np.empty(len(candidates))
    for i in range(len(candidates)):
        total = 0.0
        count = 0
        failed = False
        for j, name in enumerate(names):
            outcome = outcomes[i * len(names) + j]
            samples = max(1, outcome["samples"])
            per_path[name][i] = (math.sqrt(outcome["sum_squares"] / samples)
                                 if outcome["completed"] else math.inf)
            failed = failed or not outcome["completed"]
            total += outcome["sum_squares"]
            count += outcome["samples"]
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
    workers: int = 1,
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
    paths, speed, scenario_options, workers, progress, checkpoint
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
                         scenario_options=scenario_options, workers=workers, progress=progress,
                         checkpoint=checkpoint)
    best = float(grid[search.best_index]) if np.any(np.isfinite(search.rmse)) else float(grid[0])
    return HorizonSearch(horizons=grid, rmse=search.rmse, per_path_rmse=search.per_path_rmse,
                         best=best, params=dataclasses.replace(base, horizon_length=best))
