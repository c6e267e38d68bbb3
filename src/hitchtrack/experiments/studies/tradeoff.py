"""Study ``tradeoff``: Pareto fronts of implement accuracy against steering and shift effort.

``hitchtrack compare --study tradeoff [--quick]`` (also a study of ``hitchtrack reproduce``)
runs grids of controller parameters (:data:`FAMILIES`):

* the robot-only controllers, a fixed implement: the preview controller's feedback bandwidth
  ω and damping ζ (:data:`PREVIEW_GRID`), the predictive law's λ, k_ψ and s_h
  (:data:`PREDICTIVE_GRID`), the backstepping gains k_y and k_ψ (:data:`BACKSTEPPING_GRID`);
* the preview controller on the robot with a side-shift frame under the coordinated shift
  controller: the work-sharing parameter w (``steering_share``: 1 leaves the whole correction
  to the steering, 0 gives it to the frame), the frame's stroke and its largest shift rate
  (:data:`SIDE_SHIFT_GRID`, strokes 0.05–0.3 m, rates 0.05–0.3 m/s, time constant 0.2 s).

Every configuration runs on the conditions of :func:`study_conditions` (the validation path and the
17 evaluation paths on wet soil, no tool; the ``field`` study's path on tilled soil with the
weeder and with the spring-tine cultivator) with the four mounts, at 1 m/s, with the sideslip
observer and RTK-like GNSS noise (:data:`~hitchtrack.experiments.studies.limit_study.RTK_NOISE`),
the nominal robot known to the controller, noise and soil seed 0, on the batch engine. The
parameters a grid does not set are those of the condition's parameter set (``simulation`` on
wet soil, ``field`` on the field path, :func:`~hitchtrack.controllers.parameter_sets.
parameter_set_params`); a grid's values replace the preset's for every mount.

Per configuration (:class:`TradeoffPoint`), over its runs (conditions × mounts):

* accuracy: ``median``, the median over the runs of each run's median |e|, and
  ``worst_transition``, the largest transition peak of any run [m];
* steering smoothness: ``steering_rate_rms``, the RMS over the runs of each run's RMS of
  dδ/dt [rad/s] (and ``steering_jerk_rms`` alike [rad/s²], in the table);
* shift effort: ``shift_travel``, the mean over the runs of ∫|dq/dt| dt [m], and
  ``shift_stroke_p95``, the largest p95 of |q| [m].

A configuration with a run that diverged or timed out is listed but on no front. The fronts
(:data:`FRONTS`, :func:`pareto_front`, every objective minimised) are taken per family, and over
the three robot-only families together; each front's knee (:func:`knee_point`) is named in the
table (:func:`format_tradeoff_table`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.controllers.parameter_sets import parameter_set_params
from hitchtrack.controllers.side_shift.coordinated import CoordinatedShiftParams
from hitchtrack.experiments.running.runs import RunSpec
from hitchtrack.experiments.running.sweep import run_distinct_specs
from hitchtrack.experiments.studies.limit_study import RTK_NOISE
from hitchtrack.io.outputs import json_number, number_or_nan
from hitchtrack.models.side_shift import SideShiftParams
from hitchtrack.params import MOUNTS
from hitchtrack.paths import Path, evaluation_paths, field_path, validation_path

__all__ = [
    "BACKSTEPPING_GRID",
    "FAMILIES",
    "FLAT_EFFORT",
    "FRONTS",
    "KNEE_METHODS",
    "PREDICTIVE_GRID",
    "PREVIEW_GRID",
    "QUICK_EVALUATION_PATHS",
    "ROBOT_ONLY",
    "SIDE_SHIFT_GRID",
    "Condition",
    "Family",
    "FrontSpec",
    "ParetoFront",
    "TradeoffPoint",
    "TradeoffRun",
    "TradeoffStudy",
    "format_tradeoff_table",
    "knee_point",
    "pareto_front",
    "run_tradeoff_study",
    "study_conditions",
    "study_configurations",
    "tradeoff_specs",
]

#: Preview controller: feedback bandwidth ω [1/m] × damping ζ [-] (full study; ``--quick``).
PREVIEW_GRID: dict[str, tuple[float, ...]] = {
    "bandwidth": (0.3, 0.5, 0.7, 1.0, 1.5, 2.0), "damping": (0.6, 0.9, 1.2)}
QUICK_PREVIEW_GRID: dict[str, tuple[float, ...]] = {
    "bandwidth": (0.5, 1.0, 2.0), "damping": (0.9,)}
#: Predictive law: λ [1/m] × k_ψ [1/m] × s_h [m].
PREDICTIVE_GRID: dict[str, tuple[float, ...]] = {
    "convergence_rate": (0.1, 0.15, 0.25, 0.4), "heading_gain": (0.4, 0.6, 1.0),
    "horizon_length": (0.5, 1.5, 3.0)}
QUICK_PREDICTIVE_GRID: dict[str, tuple[float, ...]] = {
    "convergence_rate": (0.15,), "heading_gain": (0.6,), "horizon_length": (0.5, 3.0)}
#: Backstepping: k_y [1/m] × k_ψ [1/m].
BACKSTEPPING_GRID: dict[str, tuple[float, ...]] = {
    "position_gain": (0.1, 0.15, 0.25, 0.4), "heading_gain": (0.4, 0.6, 1.0, 1.5)}
QUICK_BACKSTEPPING_GRID: dict[str, tuple[float, ...]] = {
    "position_gain": (0.15, 0.4), "heading_gain": (0.6,)}
#: Preview + coordinated side-shift: work-sharing w [-] × stroke [m] × largest shift rate
#: [m/s].
SIDE_SHIFT_GRID: dict[str, tuple[float, ...]] = {
    "steering_share": (0.0, 0.25, 0.5, 0.75), "stroke": (0.05, 0.15, 0.3),
    "max_rate": (0.05, 0.15, 0.3)}
QUICK_SIDE_SHIFT_GRID: dict[str, tuple[float, ...]] = {
    "steering_share": (0.0, 0.5), "stroke": (0.15,), "max_rate": (0.05, 0.3)}
#: The frame's cylinder time constant in every side-shift configuration [s].
SHIFT_TIME_CONSTANT = 0.2
#: Evaluation paths of ``--quick`` (the first ones with a curve: E02, E03), beside the
#: validation path and the field path with the weeder.
QUICK_EVALUATION_PATHS = ("E02-left-10", "E03-right-10")
#: How a parameter is shown in labels.
SYMBOLS = {"bandwidth": "ω", "damping": "ζ", "convergence_rate": "λ", "heading_gain": "k_ψ",
           "horizon_length": "s_h", "position_gain": "k_y", "steering_share": "w",
           "stroke": "stroke", "max_rate": "rate"}
#: How a run's effort and accuracy become a configuration's: ``"rms"`` (root of the mean
#: square over the runs), ``"median"``, ``"mean"`` or ``"max"``.
AGGREGATES = {"median": "median", "worst_transition": "max", "steering_rate_rms": "rms",
              "steering_jerk_rms": "rms", "shift_travel": "mean", "shift_stroke_p95": "max"}
#: A front's effort objective spread over its configurations below this share of its largest
#: value: the effort does not depend on the grid (:attr:`ParetoFront.flat_effort`).
FLAT_EFFORT = 0.01
#: The knee rules of :func:`knee_point`.
KNEE_METHODS = ("chord", "utopia")
#: Speed [m/s], sideslip source and seed (GNSS noise, soil) of every run.
SPEED = 1.0
SIDESLIP = "observer"
SEED = 0


@dataclass(frozen=True)
class Family:
    """One controller family of the study and its parameter grids.

    Attributes
    ----------
    name : str
        Its name in rows, tables and figures.
    controller : str
        Registry name of the robot's controller.
    grid, quick_grid : dict of str to tuple of float
        Parameter name → values (full study, ``--quick``); every combination runs.
    side_shift : bool
        Whether the configurations carry a side-shift frame (coordinated shift controller).
    """

    name: str
    controller: str
    grid: dict[str, tuple[float, ...]]
    quick_grid: dict[str, tuple[float, ...]]
    side_shift: bool = False

    def __post_init__(self) -> None:
        for name, grid in (("grid", self.grid), ("quick_grid", self.quick_grid)):
            if not grid or any(not values for values in grid.values()):
                raise ValueError(f"Family {self.name!r}: {name} needs at least one value per "
                                 f"parameter, got {grid!r}")
        if set(self.grid) != set(self.quick_grid):
            raise ValueError(f"Family {self.name!r}: grid and quick_grid must set the same "
                             f"parameters, got {sorted(self.grid)} and {sorted(self.quick_grid)}")

    def configurations(self, quick: bool) -> list[tuple[tuple[str, float], ...]]:
        """Every combination of the grid, the first parameter slowest."""
        grid = self.quick_grid if quick else self.grid
        combos: list[tuple[tuple[str, float], ...]] = [()]
        for name, values in grid.items():
            combos = [(*combo, (name, float(value))) for combo in combos for value in values]
        return combos


#: The families, in table order.
FAMILIES = (
    Family("preview", "preview", PREVIEW_GRID, QUICK_PREVIEW_GRID),
    Family("predictive", "predictive", PREDICTIVE_GRID, QUICK_PREDICTIVE_GRID),
    Family("backstepping", "backstepping", BACKSTEPPING_GRID, QUICK_BACKSTEPPING_GRID),
    Family("side-shift", "preview", SIDE_SHIFT_GRID, QUICK_SIDE_SHIFT_GRID, side_shift=True),
)
#: The robot-only families (their common front is labelled ``"robot only"``).
ROBOT_ONLY = tuple(family.name for family in FAMILIES if not family.side_shift)


@dataclass(frozen=True)
class Condition:
    """Where a configuration runs: a path, its ground, its tool, the base parameter set.

    Attributes
    ----------
    name, path, terrain, tool, parameter_set : str
        Condition name (the path's, or ``field-<tool>``), path name, terrain preset, tool
        preset, parameter set of the parameters the grid does not set.
    """

    name: str
    path: str
    terrain: str
    tool: str
    parameter_set: str


def study_conditions(quick: bool) -> tuple[Condition, ...]:
    """The conditions of the full study, or of ``--quick``.

    Full: the validation path and the 17 evaluation paths (wet soil, no tool, parameter set
    ``simulation``), the field path on tilled soil with the weeder and with the cultivator
    (parameter set ``field``). ``--quick``: the validation path, :data:`QUICK_EVALUATION_PATHS`
    and the field path with the weeder.
    """
    names = list(evaluation_paths())
    chosen = [name for name in names if name in QUICK_EVALUATION_PATHS] if quick else names
    rows = [Condition("validation", "validation", "wet-soil", "none", "simulation")]
    rows += [Condition(name, name, "wet-soil", "none", "simulation") for name in chosen]
    tools = ("weeder",) if quick else ("weeder", "cultivator")
    rows += [Condition(f"field-{tool}", "field", "tilled-soil", tool, "field") for tool in tools]
    return tuple(rows)


@dataclass(frozen=True)
class FrontSpec:
    """Which front: an accuracy objective against an effort objective, over some families.

    Attributes
    ----------
    accuracy, effort : str
        Attribute names of :class:`TradeoffPoint` (both minimised).
    families : tuple of str
        The families it is taken for, each on its own; ``"robot only"`` is the three
        robot-only families together.
    """

    accuracy: str
    effort: str
    families: tuple[str, ...]

    @property
    def objectives(self) -> tuple[str, str]:
        """(accuracy, effort)."""
        return self.accuracy, self.effort


#: The fronts, in table order: accuracy (worst transition, median) against steering rate RMS
#: for every family and the robot-only families together; against shift travel and stroke
#: p95 for the side-shift family.
FRONTS = (
    FrontSpec("worst_transition", "steering_rate_rms", (*ROBOT_ONLY, "side-shift", "robot only")),
    FrontSpec("median", "steering_rate_rms", (*ROBOT_ONLY, "side-shift", "robot only")),
    FrontSpec("worst_transition", "shift_travel", ("side-shift",)),
    FrontSpec("median", "shift_travel", ("side-shift",)),
    FrontSpec("worst_transition", "shift_stroke_p95", ("side-shift",)),
)


def label_of(parameters: Sequence[tuple[str, float]]) -> str:
    """A configuration's label, e.g. ``"ω 1 ζ 0.9"``."""
    return " ".join(f"{SYMBOLS.get(name, name)} {value:g}" for name, value in parameters)


@dataclass(frozen=True)
class TradeoffRun:
    """One run: a configuration on one condition with one mount.

    Attributes
    ----------
    family, label, condition, mount, status : str
        Family, configuration label (:func:`label_of`), condition, mount, how the run ended.
    worst_transition, median : float
        Largest transition peak (NaN on a path without transitions) and median of |e| [m].
    steering_rate_rms : float
        RMS of dδ/dt [rad/s].
    steering_jerk_rms : float
        RMS of d²δ/dt² [rad/s²].
    shift_travel, shift_stroke_p95 : float
        ∫|dq/dt| dt and p95 of |q| [m] (0 without a frame).
    """

    family: str
    label: str
    condition: str
    mount: str
    status: str
    worst_transition: float
    median: float
    steering_rate_rms: float
    steering_jerk_rms: float
    shift_travel: float
    shift_stroke_p95: float

    def to_json(self) -> dict[str, Any]:
        """The run as JSON (NaN as null)."""
        return {name: json_number(value) if isinstance(value, float) else value
                for name, value in vars(self).items()}

    @classmethod
    def from_json(cls, row: Mapping[str, Any]) -> TradeoffRun:
        """Inverse of :meth:`to_json`."""
        values: dict[str, Any] = {item.name: number_or_nan(row[item.name])
                                  for item in dataclasses.fields(cls)[5:]}
        return cls(str(row["family"]), str(row["label"]), str(row["condition"]),
                   str(row["mount"]), str(row["status"]), **values)


@dataclass(frozen=True)
class TradeoffPoint:
    """One configuration and its objectives over its runs (module docstring).

    Attributes
    ----------
    family, label : str
        Family and configuration label.
    parameters : tuple of (str, float)
        The grid's values.
    runs, completed : int
        Runs simulated (those H5 or an infeasible path stop are not counted), and how many
        completed.
    median, worst_transition : float
        Median of the runs' median |e|, largest transition peak [m].
    steering_rate_rms : float
        RMS over the runs of their steering rate RMS [rad/s].
    steering_jerk_rms : float
        RMS over the runs of their jerk RMS [rad/s²].
    shift_travel : float
        Mean shift travel per run [m] (0 without a frame).
    shift_stroke_p95 : float
        Largest stroke p95 [m] (0 without a frame).
    worst_case : str
        Condition and mount of the run with the largest transition peak.
    """

    family: str
    label: str
    parameters: tuple[tuple[str, float], ...]
    runs: int
    completed: int
    median: float
    worst_transition: float
    steering_rate_rms: float
    steering_jerk_rms: float
    shift_travel: float
    shift_stroke_p95: float
    worst_case: str = ""

    @property
    def eligible(self) -> bool:
        """Whether it may be on a front: every run completed."""
        return self.runs > 0 and self.completed == self.runs

    def to_json(self) -> dict[str, Any]:
        """The configuration as JSON (NaN as null)."""
        row = {name: json_number(value) if isinstance(value, float) else value
               for name, value in vars(self).items()}
        row["parameters"] = dict(self.parameters)
        return row

    @classmethod
    def from_json(cls, row: Mapping[str, Any]) -> TradeoffPoint:
        """Inverse of :meth:`to_json`."""
        values: dict[str, Any] = {item.name: number_or_nan(row[item.name])
                                  for item in dataclasses.fields(cls)[5:-1]}
        return cls(str(row["family"]), str(row["label"]),
                   tuple((str(key), float(value)) for key, value in row["parameters"].items()),
                   int(row["runs"]), int(row["completed"]), **values,
                   worst_case=str(row.get("worst_case", "")))


def _value(point: Any, name: str) -> float:
    value = point[name] if isinstance(point, Mapping) else getattr(point, name)
    return math.nan if value is None else float(value)


def pareto_front(points: Sequence[Any], objectives: Sequence[str]) -> list[int]:
    """Indices of the points no other point dominates, every objective minimised.

    Point a dominates point b when a is no worse than b in every objective and better in at
    least one. Points with a NaN (or ``None``) objective are never on the front and dominate
    none; equal points are all on it.

    Parameters
    ----------
    points : sequence
        Objects with the objectives as attributes, or mappings with them as keys.
    objectives : sequence of str
        The objectives' names (at least one).

    Returns
    -------
    list of int
        Indices into ``points``, in increasing order.

    Examples
    --------
    >>> pareto_front([{"e": 1.0, "u": 3.0}, {"e": 2.0, "u": 1.0}, {"e": 2.0, "u": 2.0}],
    ...              ("e", "u"))
    [0, 1]
    """
    if not objectives:
        raise ValueError("pareto_front needs at least one objective")
    values = np.asarray([[_value(point, name) for name in objectives] for point in points],
                        dtype=float).reshape(len(points), len(objectives))
    finite = ~np.any(np.isnan(values), axis=1)
    front = []
    for index in np.flatnonzero(finite):
        others = values[finite]
        dominated = np.any(np.all(others <= values[index], axis=1)
                           & np.any(others < values[index], axis=1))
        if not dominated:
            front.append(int(index))
    return front


def knee_point(points: Sequence[Any], objectives: Sequence[str], *,
               method: str = "chord") -> int:
    """Index of the knee of a front: the best compromise between its objectives.

    Each objective is first scaled to [0, 1] over ``points`` (min → 0, max → 1; an objective
    equal on every point → 0). Then:

    * ``"chord"`` (two objectives): the point farthest from the chord between the front's two
      extremes (the best point in each objective), on the side of the ideal point (0, 0) —
      where giving up a little of one objective buys the most of the other;
    * ``"utopia"`` (any number): the point nearest the ideal point.

    Ties, and a front of one or two points (no point off the chord), go to the point nearest
    the ideal point, then to the first.

    Parameters
    ----------
    points : sequence
        The front (objects or mappings, as :func:`pareto_front` reads them), not empty.
    objectives : sequence of str
        The objectives' names.
    method : {"chord", "utopia"}
        The rule above.

    Returns
    -------
    int
        Index into ``points``.

    Examples
    --------
    >>> front = [{"e": 0.0, "u": 1.0}, {"e": 0.1, "u": 0.2}, {"e": 1.0, "u": 0.0}]
    >>> knee_point(front, ("e", "u"))
    1
    """
    if method not in KNEE_METHODS:
        raise ValueError(f"method must be one of {KNEE_METHODS}, got {method!r}")
    if not points:
        raise ValueError("knee_point needs at least one point")
    if method == "chord" and len(objectives) != 2:
        raise ValueError(f"the chord knee takes two objectives, got {len(objectives)}")
    values = np.asarray([[_value(point, name) for name in objectives] for point in points],
                        dtype=float)
    if np.any(np.isnan(values)):
        raise ValueError("knee_point takes points with every objective a number")
    low, high = values.min(axis=0), values.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    scaled = (values - low) / span
    nearness = -np.linalg.norm(scaled, axis=1)
    if method == "utopia":
        score = nearness
    else:
        first = scaled[int(np.lexsort((scaled[:, 1], scaled[:, 0]))[0])]
        last = scaled[int(np.lexsort((scaled[:, 0], scaled[:, 1]))[0])]
        chord = last - first
        length = float(np.hypot(*chord))
        if length == 0.0:
            score = nearness
        else:
            # Signed distance to the chord (a 2-D cross product), positive on the side of
            # the ideal point (0, 0).
            def cross(point: np.ndarray) -> np.ndarray:
                return (chord[0] * (point[..., 1] - first[1])
                        - chord[1] * (point[..., 0] - first[0])) / length

            side = float(np.sign(cross(np.zeros(2))))
            score = side * cross(scaled) if side != 0.0 else nearness
    best = float(np.max(score))
    ties = [index for index in range(len(points)) if score[index] >= best - 1e-12]
    return max(ties, key=lambda index: (nearness[index], -index))


@dataclass(frozen=True)
class ParetoFront:
    """One front of the study.

    Attributes
    ----------
    family : str
        A family, or ``"robot only"``.
    objectives : tuple of str
        (accuracy, effort), attributes of :class:`TradeoffPoint`.
    points : tuple of TradeoffPoint
        The front, by increasing accuracy objective.
    knee : TradeoffPoint
        Its knee.
    candidates : int
        Eligible configurations it was taken over.
    effort_range : tuple of float
        Smallest and largest effort objective over those configurations.
    """

    family: str
    objectives: tuple[str, str]
    points: tuple[TradeoffPoint, ...]
    knee: TradeoffPoint
    candidates: int
    effort_range: tuple[float, float]

    @property
    def flat_effort(self) -> bool:
        """Whether the effort barely depends on the grid (spread ≤ :data:`FLAT_EFFORT`).

        The front is then, in effect, the most accurate configurations.
        """
        low, high = self.effort_range
        return high - low <= FLAT_EFFORT * max(abs(high), 1e-12)

    @property
    def degenerate(self) -> bool:
        """One configuration dominates every other (a front of one point)."""
        return len(self.points) == 1 and self.candidates > 1

    def to_json(self) -> dict[str, Any]:
        """The front as JSON (labels of its points and of its knee)."""
        return {"family": self.family, "objectives": list(self.objectives),
                "points": [point.label for point in self.points], "knee": self.knee.label,
                "knee_family": self.knee.family,
                "knee_objectives": [json_number(getattr(self.knee, name))
                                    for name in self.objectives],
                "candidates": self.candidates, "degenerate": self.degenerate,
                "effort_range": [json_number(value) for value in self.effort_range]}


def _aggregate(values: Sequence[float], how: str) -> float:
    finite = np.asarray([value for value in values if not math.isnan(value)], dtype=float)
    if finite.size == 0:
        return math.nan
    if how == "rms":
        return float(np.sqrt(np.mean(finite * finite)))
    if how == "median":
        return float(np.median(finite))
    if how == "mean":
        return float(np.mean(finite))
    return float(np.max(finite))


@dataclass(frozen=True)
class TradeoffStudy:
    """What :func:`run_tradeoff_study` ran.

    Attributes
    ----------
    quick : bool
        Whether the ``--quick`` grids and conditions ran.
    conditions : tuple of Condition
        The conditions run.
    points : tuple of TradeoffPoint
        One per configuration, the families in :data:`FAMILIES` order.
    runs : tuple of TradeoffRun
        Every run.
    knee_method : str
        The rule of :func:`knee_point`.
    """

    quick: bool
    conditions: tuple[Condition, ...]
    points: tuple[TradeoffPoint, ...]
    runs: tuple[TradeoffRun, ...]
    knee_method: str = "chord"

    def __post_init__(self) -> None:
        if self.knee_method not in KNEE_METHODS:
            raise ValueError(f"knee_method must be one of {KNEE_METHODS}, got "
                             f"{self.knee_method!r}")

    @property
    def families(self) -> tuple[str, ...]:
        """The families with configurations, in table order."""
        return tuple(dict.fromkeys(point.family for point in self.points))

    def front(self, family: str, objectives: tuple[str, str]) -> ParetoFront | None:
        """The front of ``family`` (or ``"robot only"``) in ``objectives``; ``None`` if empty."""
        members = ROBOT_ONLY if family == "robot only" else (family,)
        candidates = [point for point in self.points
                      if point.family in members and point.eligible]
        indices = pareto_front(candidates, objectives)
        if not indices:
            return None
        points = sorted((candidates[index] for index in indices),
                        key=lambda point: tuple(getattr(point, name) for name in objectives))
        knee = points[knee_point(points, objectives, method=self.knee_method)]
        efforts = [getattr(point, objectives[1]) for point in candidates]
        return ParetoFront(family, objectives, tuple(points), knee, len(candidates),
                           (float(np.nanmin(efforts)), float(np.nanmax(efforts))))

    def fronts(self) -> list[ParetoFront]:
        """Every front of :data:`FRONTS` whose families ran."""
        found = []
        for spec in FRONTS:
            for family in spec.families:
                members = ROBOT_ONLY if family == "robot only" else (family,)
                if not any(name in self.families for name in members):
                    continue
                if family == "robot only" and sum(name in self.families
                                                  for name in ROBOT_ONLY) < 2:
                    continue
                front = self.front(family, spec.objectives)
                if front is not None:
                    found.append(front)
        return found

    def to_json(self) -> dict[str, Any]:
        """``{"study": "tradeoff", "conditions", "points", "fronts", "runs", ...}``."""
        return {
            "study": "tradeoff", "quick": self.quick, "knee_method": self.knee_method,
            "conditions": {"speed": SPEED, "sideslip": SIDESLIP, "gnss_noise": list(RTK_NOISE),
                           "seed": SEED, "mounts": list(MOUNTS),
                           "runs": [dataclasses.asdict(item) for item in self.conditions]},
            "points": [point.to_json() for point in self.points],
            "fronts": [front.to_json() for front in self.fronts()],
            "runs": [run.to_json() for run in self.runs],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TradeoffStudy:
        """Inverse of :meth:`to_json` (the fronts are computed again from the points)."""
        if data.get("study") != "tradeoff":
            raise ValueError(f"not a tradeoff study: {data.get('study')!r}")
        return cls(bool(data["quick"]),
                   tuple(Condition(**row) for row in data["conditions"]["runs"]),
                   tuple(TradeoffPoint.from_json(row) for row in data["points"]),
                   tuple(TradeoffRun.from_json(row) for row in data["runs"]),
                   str(data["knee_method"]))


def _spec(family: Family, parameters: tuple[tuple[str, float], ...], condition: Condition,
          path: Path, mount_name: str) -> RunSpec:
    implement = MOUNTS[mount_name]
    values = dict(parameters)
    params = parameter_set_params(family.controller, implement, condition.parameter_set)
    frame: SideShiftParams | None = None
    shift: CoordinatedShiftParams | None = None
    if family.side_shift:
        frame = SideShiftParams(stroke=values["stroke"], max_rate=values["max_rate"],
                                time_constant=SHIFT_TIME_CONSTANT)
        shift = CoordinatedShiftParams(steering_share=values["steering_share"])
    else:
        params = dataclasses.replace(params, **values)
    return RunSpec(path, condition.path, family.controller, implement, speed=SPEED,
                   params=params, sideslip=SIDESLIP, terrain=condition.terrain,
                   tool=condition.tool, gnss_noise=RTK_NOISE, seed=SEED, side_shift=frame,
                   shift_controller=None if shift is None else "coordinated",
                   shift_params=shift)


def study_configurations(quick: bool, families: Sequence[str] | None = None
                         ) -> list[tuple[Family, tuple[tuple[str, float], ...]]]:
    """Every (family, parameters) the study runs, in table order.

    Parameters
    ----------
    quick : bool
        The ``--quick`` grids.
    families : sequence of str, optional
        Names of :data:`FAMILIES` to run (all by default; ``ValueError`` for another name).
    """
    known = [family.name for family in FAMILIES]
    unknown = sorted(set(families or ()) - set(known))
    if unknown:
        raise ValueError(f"unknown families {unknown}; choose from {known}")
    return [(family, parameters) for family in FAMILIES
            if families is None or family.name in families
            for parameters in family.configurations(quick)]


def tradeoff_specs(quick: bool, families: Sequence[str] | None = None
                   ) -> list[tuple[str, str, str, str, RunSpec]]:
    """The study's runs, each with (family, label, condition, mount) (module docstring).

    Parameters
    ----------
    quick : bool
        The ``--quick`` grids and conditions.
    families : sequence of str, optional
        Names of :data:`FAMILIES` to run (all by default).
    """
    paths: dict[str, Path] = {"validation": validation_path(), "field": field_path(),
                              **evaluation_paths()}
    specs = []
    for family, parameters in study_configurations(quick, families):
        label = label_of(parameters)
        for condition in study_conditions(quick):
            for mount_name in MOUNTS:
                specs.append((family.name, label, condition.name, mount_name,
                              _spec(family, parameters, condition, paths[condition.path],
                                    mount_name)))
    return specs


def _summarise(family: str, label: str, parameters: tuple[tuple[str, float], ...],
               runs: Sequence[TradeoffRun]) -> TradeoffPoint:
    simulated = [run for run in runs if run.status not in ("h5", "infeasible")]
    done = [run for run in simulated if run.status == "completed"]
    values = {name: _aggregate([getattr(run, name) for run in done], how)
              for name, how in AGGREGATES.items()}
    peaks = [run for run in done if not math.isnan(run.worst_transition)]
    worst = max(peaks, key=lambda run: run.worst_transition) if peaks else None
    return TradeoffPoint(family, label, parameters, len(simulated), len(done), **values,
                         worst_case=f"{worst.condition} {worst.mount}" if worst else "")


def run_tradeoff_study(*, quick: bool = False, families: Sequence[str] | None = None,
                       knee_method: str = "chord", workers: int = 1, progress: bool = False,
                       checkpoint: str | None = None) -> TradeoffStudy:
    """Run the ``tradeoff`` study (module docstring).

    Parameters
    ----------
    quick : bool
        The ``--quick`` grids (``QUICK_*_GRID``: 11 configurations) on the validation path,
        :data:`QUICK_EVALUATION_PATHS` and the field path with the weeder.
    families : sequence of str, optional
        Names of :data:`FAMILIES` to run (all by default).
    knee_method : {"chord", "utopia"}
        The knee rule (:func:`knee_point`).
    workers : int
        Worker processes (each runs its share on the batch engine).
    progress : bool
        A progress bar.
    checkpoint : str, optional
        JSON-lines file of finished runs: an interrupted study resumes from it.

    Returns
    -------
    TradeoffStudy
    """
    labelled = tradeoff_specs(quick, families)
    outcomes = run_distinct_specs([item[-1] for item in labelled], workers=workers,
                                  progress=progress, checkpoint=checkpoint,
                                  desc="study tradeoff")
    runs = []
    for (family_name, label, condition, mount_name, _), outcome in zip(labelled, outcomes):
        efforts = [getattr(outcome, name) for name in ("steering_rate_rms", "steering_jerk_rms",
                                                       "shift_travel", "shift_stroke_p95")]
        runs.append(TradeoffRun(
            family_name, label, condition, mount_name, outcome.status, outcome.worst_transition,
            outcome.median, *(math.nan if value is None else float(value)
                              for value in efforts[:2]),
            *(0.0 if value is None else float(value) for value in efforts[2:])))
    grouped: dict[tuple[str, str], list[TradeoffRun]] = {}
    for run in runs:
        grouped.setdefault((run.family, run.label), []).append(run)
    points = [_summarise(family.name, label_of(parameters), parameters,
                         grouped[(family.name, label_of(parameters))])
              for family, parameters in study_configurations(quick, families)]
    return TradeoffStudy(quick, study_conditions(quick), tuple(points), tuple(runs), knee_method)


#: Column headings and widths of the table: attribute → (heading, format).
_COLUMNS = {"median": ("median", "7.4f"), "worst_transition": ("worst t.", "8.4f"),
            "steering_rate_rms": ("δ̇ RMS", "7.4f"), "steering_jerk_rms": ("δ̈ RMS", "7.4f"),
            "shift_travel": ("travel", "7.2f"), "shift_stroke_p95": ("q p95", "6.3f")}
#: Short names of the objectives in the fronts' lines.
_NAMES = {"median": "median", "worst_transition": "worst transition",
          "steering_rate_rms": "steering rate RMS", "shift_travel": "shift travel",
          "shift_stroke_p95": "stroke p95"}
_UNITS = {"median": "m", "worst_transition": "m", "steering_rate_rms": "rad/s",
          "shift_travel": "m", "shift_stroke_p95": "m"}


def format_tradeoff_table(study: TradeoffStudy) -> str:
    """Every configuration's objectives, marked on the fronts; then each front and its knee.

    A configuration's mark lists the fronts it is on (``W``: worst transition / steering rate,
    ``M``: median / steering rate, ``T``: worst transition / shift travel, ``t``: median /
    shift travel, ``S``: worst transition / stroke p95) and ``*`` for a knee.
    """
    conditions = ", ".join(condition.name for condition in study.conditions)
    lines = [f"tradeoff study ({'quick' if study.quick else 'full'}): {len(study.conditions)} "
             f"conditions × {len(MOUNTS)} mounts, {SPEED:g} m/s, {SIDESLIP}, GNSS noise "
             f"{RTK_NOISE[0]:g} m / {RTK_NOISE[1]:g} rad, seed {SEED}, nominal robot known; "
             f"knee rule {study.knee_method}",
             f"conditions: {conditions}",
             "per configuration over its runs: median of the runs' median |e|, largest "
             "transition peak [m]; RMS of the runs' steering rate [rad/s] and jerk [rad/s²] "
             "RMS; mean shift travel per run, largest stroke p95 [m]"]
    fronts = study.fronts()
    letters = {("worst_transition", "steering_rate_rms"): "W",
               ("median", "steering_rate_rms"): "M", ("worst_transition", "shift_travel"): "T",
               ("median", "shift_travel"): "t", ("worst_transition", "shift_stroke_p95"): "S"}
    marks: dict[tuple[str, str], str] = {}
    for front in fronts:
        if front.family == "robot only":
            continue
        for point in front.points:
            key = (point.family, point.label)
            letter = letters[front.objectives]
            marks[key] = marks.get(key, "") + (letter + "*" if point is front.knee else letter)
    for family in study.families:
        shift = any(point.shift_travel > 0.0 for point in study.points if point.family == family)
        names = [name for name in _COLUMNS if shift or not name.startswith("shift")]
        lines += ["", f"{family}:",
                  f"  {'configuration':<30}{'done':>8} " + " ".join(
                      f"{_COLUMNS[name][0]:>{int(_COLUMNS[name][1].split('.')[0])}}"
                      for name in names) + "  fronts"]
        for point in study.points:
            if point.family != family:
                continue
            cells = " ".join(format(getattr(point, name), _COLUMNS[name][1]) for name in names)
            lines.append(f"  {point.label:<30}{point.completed:>4}/{point.runs:<3} {cells}  "
                         f"{marks.get((point.family, point.label), '')}")
    lines += ["", "fronts (every objective minimised) and their knees:"]
    for front in fronts:
        accuracy, effort = front.objectives
        knee = front.knee
        note = (" — degenerate: this configuration dominates every other" if front.degenerate
                else "")
        if front.flat_effort and front.candidates > 1:
            low, high = front.effort_range
            note += (f" — {_NAMES[effort]} {low:.4f}–{high:.4f} over the configurations, "
                     f"within {FLAT_EFFORT:.0%}: in effect the front is the most accurate")
        where = f" ({knee.worst_case})" if accuracy == "worst_transition" else ""
        lines.append(
            f"  {front.family} — {_NAMES[accuracy]} vs {_NAMES[effort]}: {len(front.points)} of "
            f"{front.candidates} on the front; knee {knee.family} {knee.label}: "
            f"{getattr(knee, accuracy):.4f} {_UNITS[accuracy]}{where}, "
            f"{getattr(knee, effort):.4f} {_UNITS[effort]}{note}")
    failed = [point for point in study.points if not point.eligible]
    if failed:
        lines.append("on no front (a run diverged or timed out): " + "; ".join(
            f"{point.family} {point.label} ({point.completed}/{point.runs})"
            for point in failed))
    return "\n".join(lines)
