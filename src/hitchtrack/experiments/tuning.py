"""Grid search of the prediction horizon s_h (the paper's SIMULATIONS section).

The paper picks s_h "for each implement position and velocity ... through an optimization
process performed on a separate set of trajectories", minimising the RMSE of the implement
error by grid search over [0.5, 3] m with a 1 cm step. :func:`horizon_grid_search` does the
same on :func:`hitchtrack.paths.library.training_paths` (or any paths), pooling all samples of
all training paths into one RMSE.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.controllers import PREDICTIVE_PRESETS, Predictive, PredictiveParams
from hitchtrack.experiments.parallel import run_tasks
from hitchtrack.params import ImplementPoint
from hitchtrack.paths import Path
from hitchtrack.paths.library import training_paths
from hitchtrack.simulation import Scenario, simulate

__all__ = ["HorizonSearch", "horizon_grid", "horizon_grid_search"]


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


@dataclass(frozen=True)
class _Task:
    path_name: str
    path: Path
    implement: ImplementPoint
    params: PredictiveParams
    speed: float
    scenario_options: tuple[tuple[str, Any], ...]

    def key(self) -> str:
        return (f"{self.path_name}|{self.implement.forward:g},{self.implement.left:g}|"
                f"{self.speed:g}|{self.params.horizon_length:.6f}|"
                f"{self.params.convergence_rate:g},{self.params.heading_gain:g},"
                f"{self.params.horizon_points}|{self.scenario_options!r}")


def _run(task: _Task) -> dict[str, float]:
    scenario = Scenario(path=task.path, implement=task.implement, speed=task.speed,
                        **dict(task.scenario_options))
    controller = Predictive(task.params, implement=task.implement, vehicle=scenario.vehicle)
    result = simulate(scenario, controller)
    s = result.trace.implement_s
    inside = (s >= 0.0) & (s <= task.path.length)
    errors = result.trace.implement_error[inside]
    return {
        "sum_squares": float(np.sum(errors**2)),
        "samples": int(errors.size),
        "completed": result.completed,
    }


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

    Parameters
    ----------
    implement : ImplementPoint
        The mount to tune for.
    horizons : sequence of float, optional
        Candidate s_h [m]; :func:`horizon_grid` () (0.5–3 m every 1 cm) by default.
    paths : mapping of str to Path, optional
        Training paths; :func:`hitchtrack.paths.library.training_paths` by default.
    speed : float
        Forward speed [m/s].
    base_params : PredictiveParams, optional
        λ, k_ψ, n_h to keep; ``PREDICTIVE_PRESETS["simulation"]`` by default.
    scenario_options : mapping, optional
        Extra :class:`~hitchtrack.simulation.Scenario` fields.
    workers : int
        Worker processes.
    progress : bool
        Show a progress bar.
    checkpoint : path-like, optional
        JSON-lines file that makes an interrupted search resumable.

    Returns
    -------
    HorizonSearch
        Scores and the best horizon.
    """
    grid = horizon_grid() if horizons is None else np.asarray(horizons, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or np.any(~np.isfinite(grid)) or np.any(grid <= 0):
        raise ValueError("horizons must be a non-empty 1-D sequence of finite lengths > 0 m")
    training = dict(paths) if paths is not None else training_paths()
    if not training:
        raise ValueError("need at least one training path")
    base = base_params if base_params is not None else PREDICTIVE_PRESETS["simulation"]
    options = tuple(sorted((scenario_options or {}).items()))
    tasks = [
        _Task(name, path, implement, dataclasses.replace(base, horizon_length=float(h)), speed,
              options)
        for h in grid for name, path in training.items()
    ]
    outcomes = run_tasks(_run, tasks, key=_Task.key, workers=workers, progress=progress,
                         desc=f"s_h grid {implement.label()}", checkpoint=checkpoint)
    names = list(training)
    per_path = {name: np.empty(grid.size) for name in names}
    pooled = np.empty(grid.size)
    for i in range(grid.size):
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
    best = float(grid[int(np.argmin(pooled))])
    return HorizonSearch(horizons=grid, rmse=pooled, per_path_rmse=per_path, best=best,
                         params=dataclasses.replace(base, horizon_length=best))
