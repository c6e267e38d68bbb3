"""Parameter sweeps: a grid of closed-loop runs (``hitchtrack sweep``) and the one place runs go.

A :class:`SweepGrid` names the axes of a sweep — paths, implement points, speeds, prediction
horizons, seeds — and the fixed conditions (controller, terrain, sideslip source, GNSS noise);
:func:`build_specs` turns it into :class:`~hitchtrack.experiments.running.runs.RunSpec` s and
:func:`run_specs` runs them. :func:`run_specs` is the single entry point every sweep and
simulation study (:mod:`hitchtrack.experiments.studies.simulation_studies`) uses, so the execution
strategy (processes, a Dask cluster, chunks on the batch engine) is chosen in one place.

Ranges are written ``start:stop:step`` (both ends included) or as one number, and are parsed
in decimal arithmetic (:func:`parse_range`): ``0.5:3:0.01`` is exactly the 251 values 0.5,
0.51, …, 3.0.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from typing import Any

from hitchtrack.controllers.parameter_sets import with_model_lag
from hitchtrack.controllers.registry import CONTROLLERS, paper_params
from hitchtrack.experiments.running.parallel import run_tasks
from hitchtrack.experiments.running.runs import (
    EFFORT_FIELDS,
    ENGINES,
    RunOutcome,
    RunSpec,
    simulate_many,
)
from hitchtrack.observers import SIDESLIP_SOURCES
from hitchtrack.params import ImplementPoint, mount, terrain, tool
from hitchtrack.paths import Path
from hitchtrack.robots import NOMINAL_ROBOT, Robot, require_robots, robot_to_mapping

__all__ = [
    "MAX_RANGE_VALUES",
    "PATH_SETS",
    "SWEEP_COLUMNS",
    "SweepGrid",
    "SweepResult",
    "build_specs",
    "default_checkpoint",
    "implement_grid",
    "mounts_of",
    "parse_range",
    "resolve_path_items",
    "run_distinct_specs",
    "run_specs",
    "run_sweep",
    "sweep_row",
]

#: Largest number of values one range may hold (a guard against typos such as a 1e-6 step).
MAX_RANGE_VALUES = 1_000_000
#: Named path sets accepted by ``--paths`` (besides CSV files).
PATH_SETS = ("evaluation", "training", "validation", "field")
#: Columns of a sweep's JSON rows and CSV file, in order.
SWEEP_COLUMNS = ("controller", "path", "implement_forward", "implement_left", "speed",
                 "horizon_length", "seed", "terrain", "observer", "status", "median", "iqr",
                 "rmse", "max", "transition_max", *EFFORT_FIELDS)


# --------------------------------------------------------------------------- ranges


def _decimal(text: str, what: str, original: str) -> Decimal:
    try:
        value = Decimal(text.strip())
    except InvalidOperation:
        raise ValueError(f"range {original!r}: {what} {text.strip()!r} is not a number") from None
    if not value.is_finite():
        raise ValueError(f"range {original!r}: {what} must be finite, got {text.strip()!r}")
    return value


def parse_range(text: str | float | int, *, integer: bool = False) -> tuple[float, ...]:
    """Parse ``"start:stop:step"`` (both ends included) or one number into exact values.

    Parameters
    ----------
    text : str or number
        ``"0.5:3:0.01"``, ``"-3:3:0.25"``, ``"1"``; a descending range has a negative step
        (``"3:1:-1"``).
    integer : bool
        Require whole numbers (seeds) and return ``int`` values.

    Returns
    -------
    tuple of float (or int)
        The values in order, computed in decimal arithmetic: ``0.5:3:0.01`` gives 251 values
        whose ``repr`` is the decimal one (0.51, not 0.51000000000001).

    Raises
    ------
    ValueError
        For text that is not a number or three numbers separated by ``:``, a zero step, a step
        pointing away from ``stop``, a ``stop − start`` that is not a whole number of steps,
        more than :data:`MAX_RANGE_VALUES` values, or non-integers with ``integer=True``.
    """
    original = str(text)
    parts = original.split(":")
    if len(parts) == 1:
        values = [_decimal(parts[0], "value", original)]
    elif len(parts) == 3:
        start = _decimal(parts[0], "start", original)
        stop = _decimal(parts[1], "stop", original)
        step = _decimal(parts[2], "step", original)
        if step == 0:
            raise ValueError(f"range {original!r}: the step must not be zero")
        if (stop - start) * step < 0:
            raise ValueError(f"range {original!r}: a step of {step} never reaches {stop} from "
                             f"{start} (use a {'negative' if step > 0 else 'positive'} step)")
        count = (stop - start) / step
        if count != count.to_integral_value():
            raise ValueError(f"range {original!r}: stop − start = {stop - start} is not a whole "
                             f"number of steps of {step}")
        if count + 1 > MAX_RANGE_VALUES:
            raise ValueError(f"range {original!r} has {int(count) + 1} values, more than "
                             f"{MAX_RANGE_VALUES}")
        values = [start + index * step for index in range(int(count) + 1)]
    else:
        raise ValueError(f"range {original!r}: write start:stop:step (both ends included) or "
                         "one number")
    if integer:
        if any(value != value.to_integral_value() for value in values):
            raise ValueError(f"range {original!r}: expected whole numbers")
        return tuple(int(value) for value in values)
    return tuple(float(value) for value in values)


def implement_grid(forward: Iterable[float], left: Iterable[float]) -> tuple[ImplementPoint, ...]:
    """Every implement point (I_s, I_y) [m] of the two axes, I_s varying slowest."""
    lefts = tuple(left)
    return tuple(ImplementPoint(float(s), float(y)) for s in forward for y in lefts)


# --------------------------------------------------------------------------- paths


def resolve_path_items(items: Sequence[str]) -> dict[str, Path]:
    """Reference paths from set names (:data:`PATH_SETS`) and CSV files, by name.

    See :func:`hitchtrack.io.paths.resolve_paths`.

    Raises
    ------
    ValueError
        For an unknown set name, an empty list or two paths with the same name.
    """
    from hitchtrack.io.paths import resolve_paths

    if not items:
        raise ValueError("give at least one path set or CSV file")
    return dict(resolve_paths(list(items)))


# --------------------------------------------------------------------------- grid


@dataclass(frozen=True)
class SweepGrid:
    """The axes and fixed conditions of a sweep.

    Parameters
    ----------
    controller : str
        Registry name (:data:`hitchtrack.controllers.registry.CONTROLLERS`).
    paths : mapping of str to Path
        Reference paths by name.
    implements : sequence of ImplementPoint
        The implement points (I_s, I_y) [m].
    speeds : sequence of float
        Forward speeds [m/s].
    horizons : sequence of float or None
        Prediction horizons s_h [m] (predictive law only); ``None`` keeps the parameters'.
    seeds : sequence of int
        Seeds of the sensor noise and the soil.
    terrain : str
        Terrain preset (default ``"wet-soil"``, the paper's simulations).
    observer : {"none", "observer", "oracle"}
        Sideslip source of the controller (default ``"observer"``).
    tool : str
        Tool preset (default ``"none"``).
    gnss_noise : tuple of float or None
        (position std [m], heading std [rad]) of the GNSS pose; ``None``: perfect.
    params : dataclass or None
        The controller's parameters; ``None``: :func:`~hitchtrack.controllers.registry.
        paper_params` for each implement, with the model's steering lag where the controller
        models it (:func:`~hitchtrack.controllers.parameter_sets.with_model_lag`).
    robot : Robot
        The simulated robot, the plant (default: the nominal robot).
    model : Robot
        What the controller and the observer are built with (default: the nominal robot).
        Both reach every run's checkpoint key (:meth:`RunSpec.key`), so a sweep resumed with
        another robot or model runs again.

    Raises
    ------
    ValueError
        For an unknown controller, sideslip source, terrain or tool, an empty axis, or
        horizons given for a controller without a prediction horizon.
    TypeError
        For an implement that is not an ImplementPoint, a robot or model that is not a Robot.
    """

    controller: str
    paths: Mapping[str, Path]
    implements: Sequence[ImplementPoint]
    speeds: Sequence[float] = (1.0,)
    horizons: Sequence[float] | None = None
    seeds: Sequence[int] = (0,)
    terrain: str = "wet-soil"
    observer: str = "observer"
    tool: str = "none"
    gnss_noise: tuple[float, float] | None = None
    params: Any = None
    robot: Robot = NOMINAL_ROBOT
    model: Robot = NOMINAL_ROBOT

    def __post_init__(self) -> None:
        require_robots(self, "robot", "model")
        if self.controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {self.controller!r}; choose one of "
                             f"{sorted(CONTROLLERS)}")
        if self.observer not in SIDESLIP_SOURCES:
            raise ValueError(f"unknown sideslip source {self.observer!r}; choose one of "
                             f"{SIDESLIP_SOURCES}")
        terrain(self.terrain)
        tool(self.tool)
        object.__setattr__(self, "paths", dict(self.paths))
        object.__setattr__(self, "implements", tuple(self.implements))
        object.__setattr__(self, "speeds", tuple(float(v) for v in self.speeds))
        object.__setattr__(self, "seeds", tuple(int(v) for v in self.seeds))
        for axis in ("paths", "implements", "speeds", "seeds"):
            if len(getattr(self, axis)) == 0:
                raise ValueError(f"the sweep needs at least one value of {axis}")
        for implement in self.implements:
            if not isinstance(implement, ImplementPoint):
                raise TypeError(f"implements must be ImplementPoint, got {implement!r}")
        if self.horizons is not None:
            horizons = tuple(float(v) for v in self.horizons)
            if not horizons:
                raise ValueError("horizons must hold at least one value (or be None)")
            if any(not (math.isfinite(v) and v > 0.0) for v in horizons):
                raise ValueError(f"horizons must be finite lengths > 0 m, got {horizons}")
            sample = self.params if self.params is not None else paper_params(
                self.controller, self.implements[0])
            if not hasattr(sample, "horizon_length"):
                raise ValueError(f"horizons apply to the predictive law only, not to "
                                 f"{self.controller!r}")
            object.__setattr__(self, "horizons", horizons)

    @property
    def size(self) -> int:
        """Number of runs of the grid."""
        horizons = 1 if self.horizons is None else len(self.horizons)
        return (len(self.paths) * len(self.implements) * len(self.speeds) * horizons
                * len(self.seeds))


def build_specs(grid: SweepGrid) -> list[RunSpec]:
    """The runs of ``grid``: paths slowest, then implements, speeds, horizons, seeds."""
    specs = []
    for path_name, path in grid.paths.items():
        for implement in grid.implements:
            base = grid.params if grid.params is not None else with_model_lag(
                paper_params(grid.controller, implement), grid.model.actuator)
            variants = ([base] if grid.horizons is None else
                        [dataclasses.replace(base, horizon_length=h) for h in grid.horizons])
            for speed in grid.speeds:
                for params in variants:
                    for seed in grid.seeds:
                        specs.append(RunSpec(
                            path=path, path_name=path_name, controller=grid.controller,
                            implement=implement, speed=speed, params=params,
                            sideslip=grid.observer, terrain=grid.terrain, tool=grid.tool,
                            gnss_noise=grid.gnss_noise, seed=seed, robot=grid.robot,
                            model=grid.model))
    return specs


# --------------------------------------------------------------------------- running


def _outcome_rows(specs: list[RunSpec], engine: str, threads: int) -> list[dict[str, Any]]:
    """A chunk of runs as checkpointable dicts (module level, so workers can call it)."""
    return [outcome.to_dict()
            for outcome in simulate_many(specs, engine=engine, threads=threads)]


def run_specs(
    specs: Sequence[RunSpec],
    *,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
    desc: str = "runs",
    chunk_size: int | None = None,
) -> list[RunOutcome]:
    """Run every spec and return the outcomes in order: the one place sweeps and studies run.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs; their keys (:meth:`RunSpec.key`) must be unique.
    engine : {"auto", "batch", "scalar"}
        Engine of :func:`~hitchtrack.experiments.running.runs.simulate_many`.
    workers : int
        Worker processes (≥ 1).
    scheduler : str, optional
        Address of a Dask scheduler to run on instead of local processes.
    progress : bool
        Show a progress bar on stderr.
    checkpoint : path-like, optional
        JSON-lines file of finished runs: an interrupted call resumes from it, no finished run
        is lost or run twice.
    desc : str
        Label of the progress bar.
    chunk_size : int, optional
        Runs per job (one batch-kernel call, one process or Dask task); by default the
        runs are split in about four chunks per worker, at most
        :data:`hitchtrack.experiments.running.parallel.MAX_DEFAULT_CHUNK_SIZE` each.

    Returns
    -------
    list of RunOutcome
        Aligned with ``specs``.

    Raises
    ------
    ValueError
        For an unknown engine, ``workers < 1``, duplicate specs, or a scheduler when this
        installation cannot use Dask.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    from hitchtrack.experiments.running.parallel import default_workers

    threads = max(1, default_workers() // workers) if scheduler is None else 1
    # Chunks take the runs path by path (in the order the paths first appear): the batch
    # engine advances the runs of one path together (its lanes), a chunk of many paths in
    # many small blocks.
    first_seen: dict[int, int] = {}
    for spec in specs:
        first_seen.setdefault(id(spec.path), len(first_seen))
    order = sorted(range(len(specs)), key=lambda index: first_seen[id(specs[index].path)])
    rows = run_tasks(None, [specs[index] for index in order], key=RunSpec.key,
                     workers=workers, progress=progress, desc=desc, checkpoint=checkpoint,
                     scheduler=scheduler, chunk_size=chunk_size,
                     validate=RunOutcome.check_dict,
                     chunk_function=functools.partial(_outcome_rows, engine=engine,
                                                      threads=threads))
    outcomes: list[RunOutcome | None] = [None] * len(specs)
    for position, index in enumerate(order):
        outcomes[index] = RunOutcome.from_dict(rows[position])
    return [outcome for outcome in outcomes if outcome is not None]


def run_distinct_specs(specs: Sequence[RunSpec], **options: Any) -> list[RunOutcome]:
    """:func:`run_specs` for specs that may repeat: each distinct run once, in spec order.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs; equal keys (:meth:`RunSpec.key`) are the same run.
    **options
        Passed to :func:`run_specs`.

    Returns
    -------
    list of RunOutcome
        Aligned with ``specs`` (repeated specs share one outcome).
    """
    unique: dict[str, int] = {}
    distinct: list[RunSpec] = []
    for spec in specs:
        key = spec.key()
        if key not in unique:
            unique[key] = len(distinct)
            distinct.append(spec)
    ran = run_specs(distinct, **options)
    return [ran[unique[spec.key()]] for spec in specs]


def default_checkpoint(*outputs: str | os.PathLike[str] | None) -> str | None:
    """The checkpoint next to the first given output file: ``<stem>.checkpoint.jsonl``."""
    for output in outputs:
        if output:
            stem, _ = os.path.splitext(os.fspath(output))
            return stem + ".checkpoint.jsonl"
    return None


def sweep_row(spec: RunSpec, outcome: RunOutcome) -> dict[str, Any]:
    """One JSON/CSV row of :data:`SWEEP_COLUMNS` for a run."""
    return {
        "controller": spec.controller,
        "path": spec.path_name,
        "implement_forward": float(spec.implement.forward),
        "implement_left": float(spec.implement.left),
        "speed": float(spec.speed),
        "horizon_length": spec.horizon_length,
        "seed": int(spec.seed),
        "terrain": spec.terrain,
        "observer": spec.sideslip,
        "status": outcome.status,
        "median": outcome.median,
        "iqr": outcome.iqr,
        "rmse": outcome.rmse,
        "max": outcome.max,
        "transition_max": list(outcome.transition_max),
        **{name: getattr(outcome, name) for name in EFFORT_FIELDS},
    }


@dataclass(frozen=True)
class SweepResult:
    """The runs of a sweep and their outcomes, aligned.

    Attributes
    ----------
    grid : SweepGrid
        What was swept.
    specs : tuple of RunSpec
        The runs, in :func:`build_specs` order.
    outcomes : tuple of RunOutcome
        Their outcomes.
    """

    grid: SweepGrid
    specs: tuple[RunSpec, ...]
    outcomes: tuple[RunOutcome, ...]

    def rows(self) -> list[dict[str, Any]]:
        """One :func:`sweep_row` per run."""
        return [sweep_row(spec, outcome) for spec, outcome in zip(self.specs, self.outcomes)]

    def to_json(self) -> dict[str, Any]:
        """``{"robot": {...}, "model": {...}, "runs": [row, ...]}`` (robot-file keys)."""
        return {"robot": robot_to_mapping(self.grid.robot),
                "model": robot_to_mapping(self.grid.model), "runs": self.rows()}


def run_sweep(
    grid: SweepGrid,
    *,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> SweepResult:
    """Run every point of ``grid`` (see :func:`run_specs` for the arguments)."""
    specs = build_specs(grid)
    outcomes = run_specs(specs, engine=engine, workers=workers, scheduler=scheduler,
                         progress=progress, checkpoint=checkpoint, desc=f"sweep {grid.controller}")
    return SweepResult(grid=grid, specs=tuple(specs), outcomes=tuple(outcomes))


def mounts_of(names: Iterable[str]) -> tuple[ImplementPoint, ...]:
    """The paper's mounts called ``names`` (FL, FR, RL, RR)."""
    return tuple(mount(name) for name in names)
