"""The paper's SIMULATIONS section: ``hitchtrack compare --study horizon|speed|offsets``.

* ``horizon`` (paper Fig. "square_error_vs_sh"): the pooled RMSE of the implement error over the
  training paths as a function of the prediction horizon s_h, per mount and speed; its optimum
  s_h* and the width of the region within 5 % of it (:func:`run_horizon_study`).
* ``speed`` (Fig. "erreur_en_fonction_vitesse"): the evaluation paths × FL, FR, RL, RR × eight
  speeds, each run with its s_h*; median and IQR against speed, front and rear mounts grouped
  (:func:`run_speed_study`).
* ``offsets`` (Fig. "error_colormap_ts_ty"): the evaluation paths × a grid of implement points
  at 1 m/s, each with its own s_h* (:func:`run_offsets_study`).

The conditions are the paper's simulator (:class:`SimulationConditions`): wet soil, the
sideslip observer, the predictive gains λ = 0.15, k_ψ = 0.6 of
``PREDICTIVE_PRESETS["simulation"]`` with s_h varied. ``speed`` and ``offsets`` also run
backstepping and lateral servoing (their simulation parameters,
:func:`~hitchtrack.controllers.registry.paper_params`) through the same grid. Every run goes
through :func:`hitchtrack.experiments.running.sweep.run_specs`. ``hitchtrack compare --study
NAME`` and ``hitchtrack reproduce`` both run a study with :func:`run_simulation_study`.

Aggregates over paths (``docs/choices.md``): *median* is the median over runs of each run's
median |e|, *iqr* the median over runs of each run's IQR of |e|, *median_q1* / *median_q3* the
quartiles over runs of the per-run medians (the band of the speed figure). Runs that did not
complete (diverged, timeout, H5, infeasible) are counted by status and never dropped silently:
a group with any of them has NaN ``median``/``iqr`` and the statistics over its completed runs
in ``median_completed``/``iqr_completed``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack.controllers import PREDICTIVE_PRESETS, PredictiveParams
from hitchtrack.controllers.parameter_sets import with_model_lag
from hitchtrack.controllers.registry import paper_params
from hitchtrack.experiments.running.runs import RunOutcome, RunSpec
from hitchtrack.experiments.running.sweep import parse_range, run_specs, sweep_row
from hitchtrack.observers import SIDESLIP_SOURCES
from hitchtrack.params import ImplementPoint, mount, terrain, tool
from hitchtrack.paths import Path
from hitchtrack.robots import (
    NOMINAL_ROBOT,
    Robot,
    require_robots,
    robot_from_mapping,
    robot_to_mapping,
)

__all__ = [
    "BASELINES",
    "FULL_GRID",
    "MOUNT_NAMES",
    "NEAR_OPTIMAL",
    "OFFSETS_COARSE_STEP",
    "PAPER_HORIZONS",
    "PAPER_OFFSETS",
    "PAPER_SPEEDS",
    "QUICK_GRID",
    "SIMULATION_STUDIES",
    "STATUS_PRECEDENCE",
    "WIDE_HORIZONS",
    "HorizonSearch",
    "HorizonStudy",
    "OffsetsStudy",
    "SimulationConditions",
    "SimulationStudyRun",
    "SpeedStudy",
    "StudyGrid",
    "aggregate_outcomes",
    "first_paths",
    "horizon_cache_name",
    "pooled_rmse",
    "read_horizon_study",
    "run_horizon_study",
    "run_offsets_study",
    "run_simulation_study",
    "run_speed_study",
    "search_horizons",
    "study_grid",
]

#: The three studies by CLI name, with one line for ``--help`` and the tables.
SIMULATION_STUDIES: dict[str, str] = {
    "horizon": "RMSE on the training paths vs prediction horizon s_h per mount and speed "
               "(paper Fig. square_error_vs_sh)",
    "speed": "median and IQR on the evaluation paths vs speed, s_h* per speed "
             "(paper Fig. erreur_en_fonction_vitesse)",
    "offsets": "median and IQR on the evaluation paths vs implement position at 1 m/s "
               "(paper Fig. error_colormap_ts_ty)",
}
#: The paper's four mounts.
MOUNT_NAMES = ("FL", "FR", "RL", "RR")
#: The paper's speeds: 0.25 to 2.0 m/s every 0.25 m/s.
PAPER_SPEEDS = parse_range("0.25:2:0.25")
#: The paper's s_h grid: 0.5 to 3.0 m every 1 cm.
PAPER_HORIZONS = parse_range("0.5:3:0.01")
#: The wider, coarser s_h interval searched in addition when the optimum is on an edge of
#: the paper's interval (reported beside the protocol's optimum, never replacing it).
WIDE_HORIZONS = parse_range("0.1:6:0.1")
#: Coarse step of the offsets study's per-point s_h search [m] (``docs/choices.md``).
OFFSETS_COARSE_STEP = 0.1
#: The paper's implement offsets on each axis: −3 to 3 m every 0.25 m.
PAPER_OFFSETS = parse_range("-3:3:0.25")
#: Methods run beside the predictive law in ``speed`` and ``offsets``.
BASELINES = ("backstepping", "lateral-servoing")
#: "Close to optimal": within this fraction of the optimal RMSE.
NEAR_OPTIMAL = 0.05
#: Which status names a cell of the offsets map when its runs did not all complete.
STATUS_PRECEDENCE = ("h5", "infeasible", "diverged", "timeout")


@dataclass(frozen=True)
class StudyGrid:
    """The grids of the simulation studies (``compare --study``, ``reproduce``).

    Attributes
    ----------
    name : str
        ``"full"`` (the paper's protocol), ``"quick"`` or another label.
    horizons : tuple of float
        s_h search grid [m].
    wide_horizons : tuple of float
        Wider s_h searched for optima on an edge in ``horizon`` and ``speed`` [m] (empty:
        never; ``offsets`` never searches it unless asked).
    speeds : tuple of float
        Speeds of ``horizon`` and ``speed`` [m/s].
    offsets : tuple of float
        I_s and I_y axis of ``offsets`` [m].
    offsets_speed : float
        Speed of ``offsets`` [m/s].
    training_paths : int or None
        How many of the training paths the s_h search uses (``None``: all).
    evaluation_paths : int or None
        How many of the evaluation paths ``speed`` and ``offsets`` use (``None``: all).
    """

    name: str
    horizons: tuple[float, ...]
    wide_horizons: tuple[float, ...]
    speeds: tuple[float, ...]
    offsets: tuple[float, ...]
    offsets_speed: float = 1.0
    training_paths: int | None = None
    evaluation_paths: int | None = None

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict (what a finished study must match to be kept)."""
        return {"name": self.name, "horizons": list(self.horizons),
                "wide_horizons": list(self.wide_horizons), "speeds": list(self.speeds),
                "offsets": list(self.offsets), "offsets_speed": self.offsets_speed,
                "training_paths": self.training_paths,
                "evaluation_paths": self.evaluation_paths}

    def describe(self) -> str:
        """One line for the report."""
        def span(values: Sequence[float], unit: str) -> str:
            if len(values) < 2:
                return f"{', '.join(f'{v:g}' for v in values)} {unit}"
            return f"{values[0]:g}–{values[-1]:g} {unit} ({len(values)} values)"

        paths = lambda count, total: f"{count or total} of {total}"  # noqa: E731
        return (f"s_h {span(self.horizons, 'm')}; speeds {span(self.speeds, 'm/s')}; offsets "
                f"{span(self.offsets, 'm')} on each axis at {self.offsets_speed:g} m/s; "
                f"training paths {paths(self.training_paths, 5)}, evaluation paths "
                f"{paths(self.evaluation_paths, 17)}; wider s_h on an edge: "
                + (span(self.wide_horizons, "m") if self.wide_horizons else "none")
                + f"; offsets' per-position s_h search coarse to fine "
                f"({OFFSETS_COARSE_STEP:g} m, then the grid around the coarse optimum)")


#: The paper's protocol (s_h 0.5–3 m every 1 cm, eight speeds, 25 × 25 offsets, all paths).
FULL_GRID = StudyGrid("full", tuple(PAPER_HORIZONS), tuple(WIDE_HORIZONS), tuple(PAPER_SPEEDS),
                      tuple(PAPER_OFFSETS))
#: A coarse first look (``--quick`` of ``compare --study`` and ``reproduce``): s_h every
#: 10 cm, three speeds, a 5 × 5 offsets grid, 3 training and 4 evaluation paths.
QUICK_GRID = StudyGrid("quick", tuple(parse_range("0.5:3:0.1")), (), (0.5, 1.0, 1.5),
                       (-2.0, -1.0, 0.0, 1.0, 2.0), training_paths=3, evaluation_paths=4)


def study_grid(*, quick: bool = False, horizons: Sequence[float] | None = None,
               horizon_step: float | None = None, speeds: Sequence[float] | None = None,
               offsets: Sequence[float] | None = None,
               offsets_speed: float | None = None) -> StudyGrid:
    """:data:`QUICK_GRID` or :data:`FULL_GRID` with the given parts replaced.

    Parameters
    ----------
    quick : bool
        Start from :data:`QUICK_GRID` instead of :data:`FULL_GRID`.
    horizons : sequence of float, optional
        The s_h search grid [m].
    horizon_step : float, optional
        Instead of ``horizons``: the paper's s_h interval (0.5–3 m) every ``horizon_step`` [m].
    speeds, offsets : sequence of float, optional
        Speeds [m/s] and the offsets axis [m].
    offsets_speed : float, optional
        Speed of ``offsets`` [m/s].

    Raises
    ------
    ValueError
        If both ``horizons`` and ``horizon_step`` are given, or a grid is empty.
    """
    if horizons is not None and horizon_step is not None:
        raise ValueError("give the s_h grid or its step, not both")
    if horizon_step is not None:
        horizons = parse_range(f"{PAPER_HORIZONS[0]!r}:{PAPER_HORIZONS[-1]!r}:{horizon_step!r}")
    changes: dict[str, Any] = {key: tuple(float(v) for v in value) for key, value in (
        ("horizons", horizons), ("speeds", speeds), ("offsets", offsets)) if value is not None}
    empty = [key for key, value in changes.items() if not value]
    if empty:
        raise ValueError(f"the {empty[0]} grid is empty")
    if offsets_speed is not None:
        changes["offsets_speed"] = float(offsets_speed)
    return dataclasses.replace(QUICK_GRID if quick else FULL_GRID, **changes)

def first_paths(paths: Mapping[str, Path], count: int | None) -> dict[str, Path]:
    """The first ``count`` of ``paths`` (all with ``None``)."""
    return dict(paths) if count is None else dict(list(paths.items())[:count])


@dataclass(frozen=True)
class SimulationConditions:
    """The fixed conditions of the simulation studies (defaults: the paper's simulator).

    Parameters
    ----------
    terrain : str
        Terrain preset (default ``"wet-soil"``, C = 7 500 N/rad).
    observer : {"none", "observer", "oracle"}
        Sideslip source (default ``"observer"``).
    tool : str
        Tool preset (default ``"none"``).
    params : PredictiveParams
        The predictive law's parameters; its s_h is replaced by each study's s_h (default
        ``PREDICTIVE_PRESETS["simulation"]``: λ = 0.15, k_ψ = 0.6, n_h = 10).
    gnss_noise : tuple of float or None
        (position std [m], heading std [rad]); ``None``: perfect pose.
    seed : int
        Seed of the sensor noise and the soil.
    robot : Robot
        The simulated robot, the plant (default: the nominal robot).
    model : Robot
        What the controllers and the observer are built with (default: the nominal robot).
        Both are in :meth:`to_json` when they are not nominal, so an s_h search is reused only
        for the same robots.
    """

    terrain: str = "wet-soil"
    observer: str = "observer"
    tool: str = "none"
    params: PredictiveParams = field(default_factory=lambda: PREDICTIVE_PRESETS["simulation"])
    gnss_noise: tuple[float, float] | None = None
    seed: int = 0
    robot: Robot = NOMINAL_ROBOT
    model: Robot = NOMINAL_ROBOT

    def __post_init__(self) -> None:
        require_robots(self, "robot", "model")
        terrain(self.terrain)
        tool(self.tool)
        if self.observer not in SIDESLIP_SOURCES:
            raise ValueError(f"unknown sideslip source {self.observer!r}; choose one of "
                             f"{SIDESLIP_SOURCES}")
        if not isinstance(self.params, PredictiveParams):
            raise TypeError(f"params must be PredictiveParams, got {self.params!r}")
        if self.gnss_noise is not None:
            object.__setattr__(self, "gnss_noise",
                               (float(self.gnss_noise[0]), float(self.gnss_noise[1])))

    def spec(self, path_name: str, path: Path, controller: str, implement: ImplementPoint,
             speed: float, horizon: float | None = None) -> RunSpec:
        """One run under these conditions (``horizon`` sets s_h of the predictive law)."""
        if controller == "predictive":
            params: Any = self.params
            if horizon is not None:
                params = dataclasses.replace(params, horizon_length=float(horizon))
        else:
            params = paper_params(controller, implement)
        return RunSpec(path=path, path_name=path_name, controller=controller,
                       implement=implement, speed=float(speed),
                       params=with_model_lag(params, self.model.actuator),
                       sideslip=self.observer, terrain=self.terrain, tool=self.tool,
                       gnss_noise=self.gnss_noise, seed=self.seed, robot=self.robot,
                       model=self.model)

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict (inverse: :meth:`from_json`).

        ``robot`` and ``model`` (robot-file keys) only when they are not the nominal robot.
        """
        data = {"terrain": self.terrain, "observer": self.observer, "tool": self.tool,
                "params": dataclasses.asdict(self.params),
                "gnss_noise": None if self.gnss_noise is None else list(self.gnss_noise),
                "seed": self.seed}
        data.update({name: robot_to_mapping(getattr(self, name)) for name in ("robot", "model")
                     if getattr(self, name) != NOMINAL_ROBOT})
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SimulationConditions:
        """Inverse of :meth:`to_json`."""
        noise = data.get("gnss_noise")
        return cls(terrain=data["terrain"], observer=data["observer"], tool=data["tool"],
                   params=PredictiveParams(**data["params"]),
                   gnss_noise=None if noise is None else (noise[0], noise[1]),
                   seed=int(data["seed"]),
                   **{name: robot_from_mapping(data[name]) for name in ("robot", "model")
                      if name in data})

    def comparable(self) -> dict[str, Any]:
        """Everything but s_h (what must match for a horizon search to be reused)."""
        data = self.to_json()
        data["params"] = {k: v for k, v in data["params"].items() if k != "horizon_length"}
        return data


# --------------------------------------------------------------------------- statistics


def pooled_rmse(outcomes: Iterable[RunOutcome]) -> float:
    """sqrt(Σ sum_squares / Σ samples) over runs [m]; ``inf`` if any run did not complete."""
    squares = 0.0
    samples = 0
    for outcome in outcomes:
        if not outcome.completed or outcome.samples == 0:
            return math.inf
        squares += outcome.sum_squares
        samples += outcome.samples
    return math.sqrt(squares / samples) if samples else math.inf


def aggregate_outcomes(outcomes: Sequence[RunOutcome]) -> dict[str, Any]:
    """Statistics of a group of runs (over paths), as described in the module docstring.

    Returns
    -------
    dict
        ``runs``, ``statuses`` (count per status), ``status`` (``"completed"`` or the first
        status of :data:`STATUS_PRECEDENCE` present), ``median``, ``iqr``, ``median_q1``,
        ``median_q3``, ``rmse`` (pooled), ``max`` [m], and ``median_completed``,
        ``iqr_completed`` over the completed runs only.
    """
    statuses = Counter(outcome.status for outcome in outcomes)
    done = [outcome for outcome in outcomes if outcome.completed]
    nan = math.nan
    medians = np.array([outcome.median for outcome in done], dtype=float)
    iqrs = np.array([outcome.iqr for outcome in done], dtype=float)
    median_done = float(np.median(medians)) if medians.size else nan
    iqr_done = float(np.median(iqrs)) if iqrs.size else nan
    all_done = len(done) == len(outcomes) and len(outcomes) > 0
    status = "completed" if all_done else next(
        (name for name in STATUS_PRECEDENCE if statuses.get(name)), "completed")
    return {
        "runs": len(outcomes),
        "statuses": dict(sorted(statuses.items())),
        "status": status,
        "median": median_done if all_done else nan,
        "iqr": iqr_done if all_done else nan,
        "median_q1": float(np.percentile(medians, 25)) if all_done else nan,
        "median_q3": float(np.percentile(medians, 75)) if all_done else nan,
        "rmse": pooled_rmse(outcomes),
        "max": float(max(outcome.max for outcome in done)) if all_done else nan,
        "median_completed": median_done,
        "iqr_completed": iqr_done,
    }


def _point_key(implement: ImplementPoint, speed: float) -> tuple[float, float, float]:
    return (round(float(implement.forward), 9), round(float(implement.left), 9),
            round(float(speed), 9))


def _implement(value: str | ImplementPoint) -> ImplementPoint:
    return mount(value) if isinstance(value, str) else value


def _number(value: Any) -> float:
    return math.inf if value is None else float(value)


# --------------------------------------------------------------------------- horizon search


@dataclass(frozen=True)
class HorizonSearch:
    """The grid search of s_h for one implement point and speed.

    Attributes
    ----------
    implement : ImplementPoint
        The implement point.
    speed : float
        [m/s].
    horizons : tuple of float
        The protocol's s_h grid [m].
    rmse : tuple of float
        Pooled RMSE over the training paths at each s_h [m]; ``inf`` where a run failed.
    wide_horizons, wide_rmse : tuple of float
        The extra values searched because the optimum sat on an edge (else empty).
    """

    implement: ImplementPoint
    speed: float
    horizons: tuple[float, ...]
    rmse: tuple[float, ...]
    wide_horizons: tuple[float, ...] = ()
    wide_rmse: tuple[float, ...] = ()

    @staticmethod
    def _best(horizons: Sequence[float], rmse: Sequence[float]) -> int | None:
        values = np.asarray(rmse, dtype=float)
        values = np.where(np.isnan(values), np.inf, values)  # not scored (coarse-to-fine)
        if values.size == 0 or not np.any(np.isfinite(values)):
            return None
        return int(np.argmin(values))

    @property
    def optimal_horizon(self) -> float | None:
        """s_h* [m] on the protocol grid; ``None`` when every s_h failed."""
        best = self._best(self.horizons, self.rmse)
        return None if best is None else self.horizons[best]

    @property
    def optimal_rmse(self) -> float:
        """Pooled RMSE at s_h* [m] (``inf`` when every s_h failed)."""
        best = self._best(self.horizons, self.rmse)
        return math.inf if best is None else self.rmse[best]

    @property
    def near_optimal(self) -> tuple[float, float] | None:
        """The contiguous s_h interval around s_h* within :data:`NEAR_OPTIMAL` of its RMSE."""
        best = self._best(self.horizons, self.rmse)
        if best is None:
            return None
        limit = self.rmse[best] * (1.0 + NEAR_OPTIMAL)
        low = high = best
        while low > 0 and self.rmse[low - 1] <= limit:
            low -= 1
        while high < len(self.rmse) - 1 and self.rmse[high + 1] <= limit:
            high += 1
        return self.horizons[low], self.horizons[high]

    @property
    def near_optimal_width(self) -> float:
        """Width of :attr:`near_optimal` [m] (NaN when every s_h failed)."""
        span = self.near_optimal
        return math.nan if span is None else round(span[1] - span[0], 9)

    @property
    def at_edge(self) -> str | None:
        """``"lower"`` or ``"upper"`` when s_h* is the first or last grid value, else ``None``."""
        best = self._best(self.horizons, self.rmse)
        if best is None or len(self.horizons) < 2:
            return None
        if best == 0:
            return "lower"
        if best == len(self.horizons) - 1:
            return "upper"
        return None

    @property
    def wide_optimal_horizon(self) -> float | None:
        """The optimum over the protocol grid and the wider one together [m]."""
        horizons = (*self.horizons, *self.wide_horizons)
        best = self._best(horizons, (*self.rmse, *self.wide_rmse))
        return None if best is None else horizons[best]

    def rmse_by_horizon(self) -> dict[float, float]:
        """s_h [m] → pooled RMSE [m] on the protocol grid."""
        return dict(zip(self.horizons, self.rmse))

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict (``inf`` is written as ``null``)."""
        span = self.near_optimal
        return {
            "mount": self.implement.name or None,
            "implement_forward": float(self.implement.forward),
            "implement_left": float(self.implement.left),
            "speed": self.speed,
            "rmse_by_horizon": {repr(h): r for h, r in zip(self.horizons, self.rmse)},
            "optimal_horizon": self.optimal_horizon,
            "optimal_rmse": self.optimal_rmse,
            "near_optimal": None if span is None else list(span),
            "near_optimal_width": self.near_optimal_width,
            "at_edge": self.at_edge,
            "wide_rmse_by_horizon": {repr(h): r for h, r in
                                     zip(self.wide_horizons, self.wide_rmse)},
            "wide_optimal_horizon": self.wide_optimal_horizon,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> HorizonSearch:
        """Inverse of :meth:`to_json` (``null`` RMSEs come back as ``inf``)."""
        grid = data["rmse_by_horizon"]
        wide = data.get("wide_rmse_by_horizon") or {}
        return cls(
            implement=ImplementPoint(float(data["implement_forward"]),
                                     float(data["implement_left"]), data.get("mount") or ""),
            speed=float(data["speed"]),
            horizons=tuple(float(h) for h in grid), rmse=tuple(_number(v) for v in grid.values()),
            wide_horizons=tuple(float(h) for h in wide),
            wide_rmse=tuple(_number(v) for v in wide.values()))


@dataclass(frozen=True)
class HorizonStudy:
    """Grid searches of s_h (the ``horizon`` study, or the search behind ``speed``/``offsets``).

    Attributes
    ----------
    conditions : SimulationConditions
        Conditions of every run.
    path_names : tuple of str
        The training paths searched on.
    horizons : tuple of float
        The protocol's s_h grid [m].
    searches : tuple of HorizonSearch
        One per (implement, speed).
    runs : tuple of dict
        One sweep row (plus ``"study"``) per run made by this call (reused searches bring
        none).
    """

    conditions: SimulationConditions
    path_names: tuple[str, ...]
    horizons: tuple[float, ...]
    searches: tuple[HorizonSearch, ...]
    runs: tuple[dict[str, Any], ...] = ()

    def search(self, implement: str | ImplementPoint, speed: float) -> HorizonSearch | None:
        """The search of ``implement`` (mount name or point) at ``speed``, if there is one."""
        wanted = _point_key(_implement(implement), speed)
        for search in self.searches:
            if _point_key(search.implement, search.speed) == wanted:
                return search
        return None

    def optimal_horizon(self, implement: str | ImplementPoint, speed: float) -> float | None:
        """s_h* [m] of ``implement`` at ``speed``; ``None`` when every s_h failed.

        Raises
        ------
        KeyError
            When this study did not search that implement and speed.
        """
        found = self.search(implement, speed)
        if found is None:
            point = _implement(implement)
            raise KeyError(f"no s_h search for implement {point.label()} at {speed:g} m/s")
        return found.optimal_horizon

    def reusable_for(self, conditions: SimulationConditions, path_names: Sequence[str],
                     horizons: Sequence[float]) -> bool:
        """Whether these searches were made under ``conditions`` on these paths and grid."""
        return (self.conditions.comparable() == conditions.comparable()
                and tuple(self.path_names) == tuple(path_names)
                and tuple(self.horizons) == tuple(float(h) for h in horizons))

    def merged(self, other: HorizonStudy | None) -> HorizonStudy:
        """These searches plus those of ``other`` (when reusable) this study does not have.

        Runs are not carried over (the result is meant for a cache).
        """
        searches = list(self.searches)
        if other is not None and other.reusable_for(self.conditions, self.path_names,
                                                    self.horizons):
            have = {_point_key(s.implement, s.speed) for s in searches}
            searches += [s for s in other.searches
                         if _point_key(s.implement, s.speed) not in have]
        return dataclasses.replace(self, searches=tuple(searches), runs=())

    def to_json(self, *, include_runs: bool = True) -> dict[str, Any]:
        """``{"study": "horizon", "conditions", "paths", "horizons", "searches", "runs"}``."""
        data = {"study": "horizon", "conditions": self.conditions.to_json(),
                "paths": list(self.path_names), "horizons": list(self.horizons),
                "searches": [search.to_json() for search in self.searches]}
        if include_runs:
            data["runs"] = list(self.runs)
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> HorizonStudy:
        """Inverse of :meth:`to_json` (runs are kept when present)."""
        if data.get("study") != "horizon" or "searches" not in data:
            raise ValueError("not the JSON of a horizon study (expected 'study': 'horizon' "
                             "and 'searches')")
        return cls(conditions=SimulationConditions.from_json(data["conditions"]),
                   path_names=tuple(data["paths"]),
                   horizons=tuple(float(h) for h in data["horizons"]),
                   searches=tuple(HorizonSearch.from_json(s) for s in data["searches"]),
                   runs=tuple(data.get("runs", ())))


def read_horizon_study(file: str | os.PathLike[str]) -> HorizonStudy:
    """Read a horizon study written with :meth:`HorizonStudy.to_json` (``--json`` or cache)."""
    import json

    with open(file, encoding="utf-8") as stream:
        return HorizonStudy.from_json(json.load(stream))


def horizon_cache_name(conditions: SimulationConditions, path_names: Sequence[str],
                       horizons: Sequence[float]) -> str:
    """File name of the s_h search cache for these conditions, training paths and grid.

    ``study_horizon_cache_<hash>.json``: searches made under other conditions never share a
    cache file, so a quick look never overwrites the full protocol's searches.
    """
    import hashlib
    import json

    text = json.dumps([conditions.comparable(), list(path_names),
                       [repr(float(h)) for h in horizons]], sort_keys=True)
    return f"study_horizon_cache_{hashlib.sha1(text.encode('utf-8')).hexdigest()[:12]}.json"


def _study_row(study: str, spec: RunSpec, outcome: RunOutcome) -> dict[str, Any]:
    return {"study": study, **sweep_row(spec, outcome)}


@dataclass(frozen=True)
class _Execution:
    engine: str = "auto"
    workers: int = 1
    scheduler: str | None = None
    progress: bool = False
    checkpoint: str | os.PathLike[str] | None = None

    def run(self, specs: Sequence[RunSpec], desc: str) -> list[RunOutcome]:
        if not specs:
            return []
        return run_specs(specs, engine=self.engine, workers=self.workers,
                         scheduler=self.scheduler, progress=self.progress,
                         checkpoint=self.checkpoint, desc=desc)


def _default_training_paths() -> dict[str, Path]:
    from hitchtrack.paths.library import training_paths

    return training_paths()


def _default_evaluation_paths() -> dict[str, Path]:
    try:
        from hitchtrack.paths import evaluation_paths  # type: ignore[attr-defined]
    except ImportError:
        raise ValueError("the paper's 17 evaluation paths are not available in this version "
                         "of hitchtrack; pass paths=... (CLI: --paths)") from None
    return dict(evaluation_paths())


def _coarse_to_fine(grid: tuple[float, ...], coarse_step: float,
                    points: Sequence[tuple[ImplementPoint, float]], paths: Mapping[str, Path],
                    conditions: SimulationConditions, execution: _Execution, study: str,
                    rows: list[dict[str, Any]]) -> list[tuple[float, ...]]:
    """Pooled RMSE on ``grid`` for every point, by a coarse-to-fine search.

    A coarse subset is scored, then the coarse optimum's neighbourhood; NaN where not
    scored (see :func:`search_horizons`).
    """
    if not (math.isfinite(coarse_step) and coarse_step > 0.0):
        raise ValueError(f"coarse_step must be a length > 0 m, got {coarse_step!r}")
    values = np.asarray(grid, dtype=float)
    coarse = [index for index, value in enumerate(values)
              if abs(((value - values[0]) / coarse_step) - round((value - values[0])
                                                                / coarse_step)) < 1e-6]
    scores = [np.full(values.size, math.nan) for _ in points]

    def score(wanted: list[list[int]], desc: str) -> None:
        flat = [conditions.spec(name, path, "predictive", implement, speed, float(values[i]))
                for (implement, speed), indices in zip(points, wanted) for i in indices
                for name, path in paths.items()]
        outcomes = execution.run(flat, desc)
        rows.extend(_study_row(study, spec, outcome) for spec, outcome in zip(flat, outcomes))
        position = 0
        for point_scores, indices in zip(scores, wanted):
            for i in indices:
                point_scores[i] = pooled_rmse(outcomes[position:position + len(paths)])
                position += len(paths)

    score([coarse] * len(points), f"{study}: coarse s_h grid")
    fine: list[list[int]] = []
    for point_scores in scores:
        finite = np.where(np.isnan(point_scores), math.inf, point_scores)
        if not np.any(np.isfinite(finite)):
            fine.append([])
            continue
        centre = values[int(np.argmin(finite))]
        fine.append([index for index, value in enumerate(values)
                     if abs(value - centre) <= coarse_step + 1e-9
                     and np.isnan(point_scores[index])])
    score(fine, f"{study}: fine s_h grid")
    return [tuple(float(v) for v in point_scores) for point_scores in scores]


def search_horizons(
    implements: Sequence[str | ImplementPoint],
    speeds: Sequence[float],
    *,
    paths: Mapping[str, Path] | None = None,
    horizons: Sequence[float] = PAPER_HORIZONS,
    wide_horizons: Sequence[float] = WIDE_HORIZONS,
    conditions: SimulationConditions | None = None,
    reuse: HorizonStudy | None = None,
    study: str = "horizon",
    coarse_step: float | None = None,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> HorizonStudy:
    """Grid-search s_h for every implement and speed, minimising the pooled training RMSE.

    Parameters
    ----------
    implements : sequence of str or ImplementPoint
        Mount names or implement points.
    speeds : sequence of float
        [m/s].
    paths : mapping of str to Path, optional
        Training paths (default :func:`hitchtrack.paths.library.training_paths`).
    horizons : sequence of float
        The protocol's s_h grid [m] (default 0.5–3.0 m every 1 cm).
    wide_horizons : sequence of float
        Searched in addition for the points whose optimum is on an edge of ``horizons``
        (default 0.1–6.0 m every 0.1 m; empty: never).
    conditions : SimulationConditions, optional
        Default: the paper's simulator.
    reuse : HorizonStudy, optional
        Earlier searches: those made under the same conditions, paths and grid are taken as
        they are, the others run.
    study : str
        ``"study"`` field of the run rows.
    coarse_step : float, optional
        Coarse-to-fine search [m]: first every ``coarse_step`` of ``horizons`` (their first
        value included), then every value of ``horizons`` within ± ``coarse_step`` of the
        coarse optimum. The search then scores fewer horizons (about 47 instead of 251 for
        the paper's grid with 0.1 m) and finds the grid's optimum whenever the RMSE curve has
        a single minimum at the coarse spacing; the RMSE of the values not searched is NaN.
        ``None`` (default) scores every value, the paper's protocol.
    engine, workers, scheduler, progress, checkpoint
        See :func:`hitchtrack.experiments.running.sweep.run_specs`.

    Returns
    -------
    HorizonStudy
        One search per (implement, speed), in the order given.
    """
    conditions = conditions or SimulationConditions()
    paths = dict(paths) if paths is not None else _default_training_paths()
    if not paths:
        raise ValueError("the s_h search needs at least one training path")
    grid = tuple(float(h) for h in horizons)
    if not grid:
        raise ValueError("the s_h grid is empty")
    points = [(_implement(item), float(speed)) for item in implements for speed in speeds]
    if not points:
        raise ValueError("give at least one implement and one speed")
    names = tuple(paths)
    reusable = reuse if reuse is not None and reuse.reusable_for(conditions, names, grid) else None
    execution = _Execution(engine, workers, scheduler, progress, checkpoint)

    known: dict[tuple[float, float, float], HorizonSearch] = {}
    todo = []
    for implement, speed in points:
        key = _point_key(implement, speed)
        if key in known:
            continue
        previous = reusable.search(implement, speed) if reusable is not None else None
        if previous is not None:
            known[key] = previous
        else:
            todo.append((implement, speed))
            known[key] = HorizonSearch(implement, speed, grid, ())

    def grid_specs(values: Sequence[float]) -> list[list[list[RunSpec]]]:
        return [[[conditions.spec(name, path, "predictive", implement, speed, horizon)
                  for name, path in paths.items()] for horizon in values]
                for implement, speed in todo_now]

    def evaluate(values: Sequence[float], desc: str) -> list[list[float]]:
        nested = grid_specs(values)
        flat = [spec for per_point in nested for per_h in per_point for spec in per_h]
        outcomes = execution.run(flat, desc)
        rows.extend(_study_row(study, s, o) for s, o in zip(flat, outcomes))
        result, index = [], 0
        for per_point in nested:
            rmse = []
            for per_h in per_point:
                rmse.append(pooled_rmse(outcomes[index:index + len(per_h)]))
                index += len(per_h)
            result.append(rmse)
        return result

    rows: list[dict[str, Any]] = []
    todo_now = todo
    if coarse_step is None:
        for (implement, speed), rmse in zip(todo, evaluate(grid, f"{study}: s_h grid")):
            known[_point_key(implement, speed)] = HorizonSearch(implement, speed, grid,
                                                                tuple(rmse))
    elif todo:
        searched = _coarse_to_fine(grid, float(coarse_step), todo, paths, conditions,
                                   execution, study, rows)
        for point, point_rmse in zip(todo, searched):
            known[_point_key(*point)] = HorizonSearch(point[0], point[1], grid, point_rmse)
    extra = tuple(h for h in (float(v) for v in wide_horizons) if h not in grid)
    edge = [point for point in todo if known[_point_key(*point)].at_edge is not None]
    if extra and edge:
        todo_now = edge
        for (implement, speed), rmse in zip(edge, evaluate(extra, f"{study}: wider s_h")):
            key = _point_key(implement, speed)
            known[key] = dataclasses.replace(known[key], wide_horizons=extra,
                                             wide_rmse=tuple(rmse))
    ordered = list(dict.fromkeys(_point_key(i, s) for i, s in points))
    return HorizonStudy(conditions=conditions, path_names=names, horizons=grid,
                        searches=tuple(known[key] for key in ordered), runs=tuple(rows))


def run_horizon_study(
    *,
    mounts: Sequence[str | ImplementPoint] = MOUNT_NAMES,
    speeds: Sequence[float] = PAPER_SPEEDS,
    paths: Mapping[str, Path] | None = None,
    horizons: Sequence[float] = PAPER_HORIZONS,
    wide_horizons: Sequence[float] = WIDE_HORIZONS,
    conditions: SimulationConditions | None = None,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> HorizonStudy:
    """The ``horizon`` study: :func:`search_horizons` for the mounts and speeds.

    Defaults are the paper's protocol: FL, FR, RL, RR × 0.25–2.0 m/s × s_h 0.5–3.0 m every
    1 cm on the training paths (4 × 8 × 251 × 5 = 40 160 runs), plus the wider interval for
    optima on an edge.
    """
    return search_horizons(mounts, speeds, paths=paths, horizons=horizons,
                           wide_horizons=wide_horizons, conditions=conditions,
                           study="horizon", engine=engine, workers=workers,
                           scheduler=scheduler, progress=progress, checkpoint=checkpoint)


# --------------------------------------------------------------------------- speed


def _horizon_of(search: HorizonStudy | None, implement: ImplementPoint, speed: float,
                fixed: float | None, conditions: SimulationConditions) -> float:
    if fixed is not None:
        return float(fixed)
    found = search.optimal_horizon(implement, speed) if search is not None else None
    # Every s_h failed on the training paths (e.g. H5 on all of them): the preset's s_h.
    return float(found) if found is not None else float(conditions.params.horizon_length)


@dataclass(frozen=True)
class SpeedStudy:
    """The ``speed`` study.

    Attributes
    ----------
    conditions : SimulationConditions
        Conditions of every run.
    path_names : tuple of str
        The evaluation paths.
    implements : tuple of ImplementPoint
        The mounts.
    speeds : tuple of float
        [m/s].
    controllers : tuple of str
        ``"predictive"`` then the baselines.
    horizons : HorizonStudy
        The s_h* of every mount and speed.
    specs, outcomes : tuple
        Every run and its outcome, aligned.
    """

    conditions: SimulationConditions
    path_names: tuple[str, ...]
    implements: tuple[ImplementPoint, ...]
    speeds: tuple[float, ...]
    controllers: tuple[str, ...]
    horizons: HorizonStudy
    specs: tuple[RunSpec, ...]
    outcomes: tuple[RunOutcome, ...]

    def aggregates(self) -> list[dict[str, Any]]:
        """Statistics per controller, group and speed.

        Groups: ``"front"`` (I_s ≥ 0) and ``"rear"``. Each row holds :func:`aggregate_outcomes`
        over the paths and the group's mounts and, for the predictive law, the s_h* of each
        mount as ``optimal_horizon``: ``{mount: s_h*}``.
        """
        groups: dict[tuple[str, str, float], list[int]] = {}
        for index, spec in enumerate(self.specs):
            group = "front" if spec.implement.is_front else "rear"
            groups.setdefault((spec.controller, group, spec.speed), []).append(index)
        rows = []
        for (controller, group, speed), members in groups.items():
            row = {"controller": controller, "group": group, "speed": speed,
                   **aggregate_outcomes([self.outcomes[i] for i in members])}
            if controller == "predictive":
                row["optimal_horizon"] = {
                    implement.label(): self.horizons.optimal_horizon(implement, speed)
                    for implement in self.implements
                    if (implement.is_front == (group == "front"))}
            rows.append(row)
        return rows

    def to_json(self) -> dict[str, Any]:
        """The study as JSON.

        Keys: ``study`` ("speed"), ``conditions``, ``paths``, ``optimal_horizons`` (the s_h
        searches), ``aggregates`` and ``runs`` (sweep rows plus ``study``).
        """
        return {
            "study": "speed", "conditions": self.conditions.to_json(),
            "paths": list(self.path_names),
            "optimal_horizons": [search.to_json() for search in self.horizons.searches],
            "aggregates": self.aggregates(),
            "runs": [_study_row("speed", s, o) for s, o in zip(self.specs, self.outcomes)],
        }


def _controllers(baselines: Sequence[str]) -> tuple[str, ...]:
    chosen = ("predictive", *(name for name in baselines if name != "predictive"))
    for name in chosen:
        paper_params(name, ImplementPoint(0.0, 0.0))  # unknown names fail here
    return chosen


def run_speed_study(
    *,
    mounts: Sequence[str | ImplementPoint] = MOUNT_NAMES,
    speeds: Sequence[float] = PAPER_SPEEDS,
    paths: Mapping[str, Path] | None = None,
    training_paths: Mapping[str, Path] | None = None,
    horizons: Sequence[float] = PAPER_HORIZONS,
    wide_horizons: Sequence[float] = WIDE_HORIZONS,
    horizon_study: HorizonStudy | None = None,
    baselines: Sequence[str] = BASELINES,
    conditions: SimulationConditions | None = None,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> SpeedStudy:
    """The ``speed`` study: evaluation paths × mounts × speeds, each with its s_h*.

    Parameters
    ----------
    mounts, speeds
        The grid (default FL, FR, RL, RR × 0.25–2.0 m/s: 544 predictive runs on 17 paths).
    paths : mapping of str to Path, optional
        Evaluation paths (default :func:`hitchtrack.paths.evaluation_paths`).
    training_paths : mapping of str to Path, optional
        Paths of the s_h search (default the training set).
    horizons, wide_horizons
        Grids of the s_h search (see :func:`search_horizons`).
    horizon_study : HorizonStudy, optional
        A finished ``horizon`` study: its searches are reused when their conditions, training
        paths and grid match; the missing ones run.
    baselines : sequence of str
        Controllers run through the same grid with their simulation parameters.
    conditions : SimulationConditions, optional
        Default: the paper's simulator.
    engine, workers, scheduler, progress, checkpoint
        See :func:`hitchtrack.experiments.running.sweep.run_specs`.
    """
    conditions = conditions or SimulationConditions()
    evaluation = dict(paths) if paths is not None else _default_evaluation_paths()
    implements = tuple(_implement(item) for item in mounts)
    speeds = tuple(float(v) for v in speeds)
    controllers = _controllers(baselines)
    found = search_horizons(implements, speeds, paths=training_paths, horizons=horizons,
                            wide_horizons=wide_horizons, conditions=conditions,
                            reuse=horizon_study, study="speed", engine=engine, workers=workers,
                            scheduler=scheduler, progress=progress, checkpoint=checkpoint)
    specs = [conditions.spec(name, path, controller, implement, speed,
                             _horizon_of(found, implement, speed, None, conditions))
             for controller in controllers for implement in implements for speed in speeds
             for name, path in evaluation.items()]
    outcomes = _Execution(engine, workers, scheduler, progress, checkpoint).run(
        specs, "speed: evaluation")
    return SpeedStudy(conditions=conditions, path_names=tuple(evaluation),
                      implements=implements, speeds=speeds, controllers=controllers,
                      horizons=found, specs=tuple(specs), outcomes=tuple(outcomes))


# --------------------------------------------------------------------------- offsets


@dataclass(frozen=True)
class OffsetsStudy:
    """The ``offsets`` study.

    Attributes
    ----------
    conditions : SimulationConditions
        Conditions of every run.
    path_names : tuple of str
        The evaluation paths.
    forward, left : tuple of float
        The I_s and I_y axes [m].
    speed : float
        [m/s].
    controllers : tuple of str
        ``"predictive"`` then the baselines.
    fixed_horizon : float or None
        The s_h [m] of every predictive run when fixed, else ``None`` (s_h* per position).
    horizons : HorizonStudy or None
        The s_h search per position (``None`` with a fixed s_h).
    specs, outcomes : tuple
        Every run and its outcome, aligned.
    """

    conditions: SimulationConditions
    path_names: tuple[str, ...]
    forward: tuple[float, ...]
    left: tuple[float, ...]
    speed: float
    controllers: tuple[str, ...]
    fixed_horizon: float | None
    horizons: HorizonStudy | None
    specs: tuple[RunSpec, ...]
    outcomes: tuple[RunOutcome, ...]

    def cells(self) -> list[dict[str, Any]]:
        """Statistics per controller and implement point.

        Each cell holds :func:`aggregate_outcomes` over the paths, with ``implement_forward``,
        ``implement_left`` and (predictive law) ``horizon_length``.
        """
        groups: dict[tuple[str, float, float], list[int]] = {}
        for index, spec in enumerate(self.specs):
            key = (spec.controller, spec.implement.forward, spec.implement.left)
            groups.setdefault(key, []).append(index)
        cells = []
        for (controller, forward, left), members in groups.items():
            cell = {"controller": controller, "implement_forward": forward,
                    "implement_left": left,
                    **aggregate_outcomes([self.outcomes[i] for i in members])}
            if controller == "predictive":
                cell["horizon_length"] = self.specs[members[0]].horizon_length
            cells.append(cell)
        return cells

    def grid(self, controller: str, statistic: str) -> tuple[np.ndarray, np.ndarray]:
        """One statistic of every cell of ``controller`` as a map, and the cells' statuses.

        Both arrays are [len(left), len(forward)]: row i is I_y = left[i], column j is
        I_s = forward[j].
        """
        values = np.full((len(self.left), len(self.forward)), np.nan)
        status = np.full(values.shape, "", dtype=object)
        columns = {round(v, 9): j for j, v in enumerate(self.forward)}
        rows = {round(v, 9): i for i, v in enumerate(self.left)}
        for cell in self.cells():
            if cell["controller"] != controller:
                continue
            i = rows[round(cell["implement_left"], 9)]
            j = columns[round(cell["implement_forward"], 9)]
            values[i, j] = cell[statistic]
            status[i, j] = cell["status"]
        return values, status

    def to_json(self) -> dict[str, Any]:
        """The study as JSON.

        Keys: ``study`` ("offsets"), ``conditions``, ``paths``, ``speed``, ``forward``,
        ``left``, ``fixed_horizon``, ``optimal_horizons`` (the s_h searches), ``cells`` and
        ``runs`` (sweep rows plus ``study``).
        """
        return {
            "study": "offsets", "conditions": self.conditions.to_json(),
            "paths": list(self.path_names), "speed": self.speed,
            "forward": list(self.forward), "left": list(self.left),
            "fixed_horizon": self.fixed_horizon,
            "optimal_horizons": ([] if self.horizons is None else
                                 [search.to_json() for search in self.horizons.searches]),
            "cells": self.cells(),
            "runs": [_study_row("offsets", s, o) for s, o in zip(self.specs, self.outcomes)],
        }


def run_offsets_study(
    *,
    forward: Sequence[float] = PAPER_OFFSETS,
    left: Sequence[float] = PAPER_OFFSETS,
    speed: float = 1.0,
    paths: Mapping[str, Path] | None = None,
    training_paths: Mapping[str, Path] | None = None,
    horizon: float | None = None,
    horizons: Sequence[float] = PAPER_HORIZONS,
    wide_horizons: Sequence[float] = (),
    horizon_study: HorizonStudy | None = None,
    baselines: Sequence[str] = BASELINES,
    conditions: SimulationConditions | None = None,
    coarse_step: float | None = OFFSETS_COARSE_STEP,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
    on_horizons: Callable[[HorizonStudy], None] | None = None,
) -> OffsetsStudy:
    """The ``offsets`` study: evaluation paths × a grid of implement points at one speed.

    Parameters
    ----------
    forward, left : sequence of float
        The I_s and I_y axes [m] (default −3 to 3 m every 0.25 m: 625 points, 10 625 runs of
        the predictive law on 17 paths).
    speed : float
        [m/s] (default 1.0).
    paths, training_paths : mapping of str to Path, optional
        Evaluation paths (default the 17) and paths of the s_h search (default the training
        set).
    horizon : float, optional
        A fixed s_h [m] for every point instead of the per-point grid search.
    horizons : sequence of float
        The s_h search grid (default the paper's; a coarser one for a first look).
    wide_horizons : sequence of float
        Extra s_h searched for optima on an edge (default none: the protocol's optimum is
        used either way).
    horizon_study : HorizonStudy, optional
        Earlier searches to reuse (see :func:`search_horizons`).
    baselines : sequence of str
        Controllers run through the same grid.
    conditions : SimulationConditions, optional
        Default: the paper's simulator.
    coarse_step : float or None
        Coarse-to-fine s_h search per point (see :func:`search_horizons`); default
        :data:`OFFSETS_COARSE_STEP` (0.1 m: 47 horizons per point instead of 251, so that the
        625 searches take minutes, not the better part of an hour). ``None`` scores the whole
        grid, the paper's protocol.
    engine, workers, scheduler, progress, checkpoint
        See :func:`hitchtrack.experiments.running.sweep.run_specs`.
    on_horizons : callable, optional
        Called with the finished s_h search before the evaluation runs (e.g. to cache it).
    """
    conditions = conditions or SimulationConditions()
    evaluation = dict(paths) if paths is not None else _default_evaluation_paths()
    forward = tuple(float(v) for v in forward)
    left = tuple(float(v) for v in left)
    if not forward or not left:
        raise ValueError("the offsets grid needs at least one I_s and one I_y")
    if horizon is not None and not (math.isfinite(horizon) and horizon > 0.0):
        raise ValueError(f"horizon must be a length > 0 m, got {horizon!r}")
    implements = [ImplementPoint(s, y) for s in forward for y in left]
    controllers = _controllers(baselines)
    found = None
    if horizon is None:
        found = search_horizons(implements, (speed,), paths=training_paths, horizons=horizons,
                                wide_horizons=wide_horizons, conditions=conditions,
                                reuse=horizon_study, study="offsets",
                                coarse_step=coarse_step, engine=engine,
                                workers=workers, scheduler=scheduler, progress=progress,
                                checkpoint=checkpoint)
        if on_horizons is not None:
            on_horizons(found)
    specs = [conditions.spec(name, path, controller, implement, speed,
                             _horizon_of(found, implement, speed, horizon, conditions))
             for controller in controllers for implement in implements
             for name, path in evaluation.items()]
    outcomes = _Execution(engine, workers, scheduler, progress, checkpoint).run(
        specs, "offsets: evaluation")
    return OffsetsStudy(conditions=conditions, path_names=tuple(evaluation), forward=forward,
                        left=left, speed=float(speed), controllers=controllers,
                        fixed_horizon=None if horizon is None else float(horizon),
                        horizons=found, specs=tuple(specs), outcomes=tuple(outcomes))


@dataclass(frozen=True)
class SimulationStudyRun:
    """What :func:`run_simulation_study` ran.

    Attributes
    ----------
    name : str
        ``"horizon"``, ``"speed"`` or ``"offsets"``.
    result : HorizonStudy, SpeedStudy or OffsetsStudy
        The study.
    runs : int
        Simulation runs behind it (the s_h search's included).
    checkpoint : str
        The checkpoint file of its runs.
    cache : str or None
        The s_h search cache file (``study_horizon_cache_<hash>.json`` in the output folder;
        ``None`` when the call kept no cache).
    training_paths : tuple of str
        The paths of the s_h search.
    """

    name: str
    result: HorizonStudy | SpeedStudy | OffsetsStudy
    runs: int
    checkpoint: str
    cache: str | None
    training_paths: tuple[str, ...]


def run_simulation_study(
    name: str,
    out: str | os.PathLike[str],
    *,
    grid: StudyGrid = FULL_GRID,
    conditions: SimulationConditions | None = None,
    mounts: Sequence[str | ImplementPoint] = MOUNT_NAMES,
    training_paths: Mapping[str, Path] | None = None,
    paths: Mapping[str, Path] | None = None,
    wide_horizons: Sequence[float] | None = None,
    horizon: float | None = None,
    coarse_step: float | None = None,
    full_horizon_search: bool = False,
    horizons_from: str | os.PathLike[str] | HorizonStudy | None = None,
    cache: bool = True,
    baselines: Sequence[str] = BASELINES,
    engine: str = "auto",
    workers: int = 1,
    scheduler: str | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool = False,
) -> SimulationStudyRun:
    """Run one simulation study into ``out``, for ``compare --study NAME`` and ``reproduce``.

    Both commands run their simulation studies through this function (``reproduce`` from
    :func:`hitchtrack.reports.reproduce.reproduce`). The s_h searches are cached in ``out``
    (:func:`horizon_cache_name`) and reused by the next study with the same conditions,
    training paths and s_h grid (unless ``cache`` is off).

    Parameters
    ----------
    name : {"horizon", "speed", "offsets"}
        The study.
    out : path-like
        Output folder of the checkpoint and the s_h cache (made if missing).
    grid : StudyGrid
        Horizons, speeds, offsets, offsets' speed and how many paths of each set to use.
    conditions : SimulationConditions, optional
        Terrain, sideslip source, noise, seed (default: the paper's simulator).
    mounts : sequence of str or ImplementPoint
        Implements of ``horizon`` and ``speed``.
    training_paths, paths : mapping of str to Path, optional
        Paths of the s_h search (default the training set) and evaluation paths of ``speed``
        and ``offsets`` (default the evaluation set); the first ``grid.training_paths`` /
        ``grid.evaluation_paths`` of them are used.
    wide_horizons : sequence of float, optional
        The wider s_h search (default ``grid.wide_horizons``; none for ``offsets``).
    horizon : float, optional
        ``offsets``: one fixed s_h [m] instead of the per-point search.
    coarse_step : float, optional
        ``offsets``: coarse step of the coarse-to-fine s_h search [m] (default
        :data:`OFFSETS_COARSE_STEP`).
    full_horizon_search : bool
        ``offsets``: score every s_h of the grid at every point.
    horizons_from : path-like or HorizonStudy, optional
        A finished horizon study (its JSON or cache file, or the study) whose searches are
        reused (default: the cache in ``out`` when it exists). Only searches made under the
        same conditions, training paths and s_h grid are reused; the others run.
    cache : bool
        Read and write the s_h cache in ``out``. ``False`` (``reproduce``, whose studies reuse
        s_h through ``horizons_from`` and hold all their runs): no cache file, and a study
        reuses only ``horizons_from``.
    baselines : sequence of str
        Controllers run beside the predictive law in ``speed`` and ``offsets``.
    engine, workers, scheduler, progress
        As :func:`hitchtrack.experiments.running.sweep.run_specs`.
    checkpoint : path-like, optional
        JSON-lines checkpoint (default ``OUT/study_NAME_checkpoint.jsonl``).

    Returns
    -------
    SimulationStudyRun
        The study, its run count (the s_h search's included), its files and training paths.

    Raises
    ------
    ValueError
        For an unknown study name, ``workers`` < 1 or bad grids.
    """
    from hitchtrack.io.outputs import write_json_atomic

    if name not in SIMULATION_STUDIES:
        raise ValueError(f"unknown simulation study {name!r}; choose one of "
                         f"{list(SIMULATION_STUDIES)}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    folder = os.fspath(out)
    os.makedirs(folder, exist_ok=True)
    conditions = conditions or SimulationConditions()
    training = first_paths(training_paths if training_paths is not None
                           else _default_training_paths(), grid.training_paths)
    wide = tuple(wide_horizons if wide_horizons is not None else
                 (() if name == "offsets" else grid.wide_horizons))
    chosen_checkpoint = os.fspath(checkpoint) if checkpoint else os.path.join(
        folder, f"study_{name}_checkpoint.jsonl")
    cache_file = (os.path.join(folder, horizon_cache_name(conditions, tuple(training),
                                                          grid.horizons)) if cache else None)
    reuse = None
    if isinstance(horizons_from, HorizonStudy):
        reuse = horizons_from
    elif horizons_from:
        reuse = read_horizon_study(horizons_from)
    elif cache_file is not None and os.path.exists(cache_file):
        reuse = read_horizon_study(cache_file)

    def keep(found: HorizonStudy) -> None:
        if cache_file is not None:
            write_json_atomic(found.merged(reuse).to_json(include_runs=False), cache_file)

    common: dict[str, Any] = {
        "horizons": grid.horizons, "wide_horizons": wide, "conditions": conditions,
        "engine": engine, "workers": workers, "scheduler": scheduler,
        "checkpoint": chosen_checkpoint, "progress": progress}
    result: HorizonStudy | SpeedStudy | OffsetsStudy
    if name == "horizon":
        result = search_horizons(mounts, grid.speeds, paths=training, reuse=reuse, **common)
        keep(result)
        return SimulationStudyRun(name, result, len(result.runs), chosen_checkpoint, cache_file,
                                  tuple(training))
    evaluation = first_paths(paths if paths is not None else _default_evaluation_paths(),
                             grid.evaluation_paths)
    if name == "speed":
        speed_study = run_speed_study(mounts=mounts, speeds=grid.speeds, paths=evaluation,
                                      training_paths=training, horizon_study=reuse,
                                      baselines=baselines, **common)
        keep(speed_study.horizons)
        result = speed_study
    else:
        result = run_offsets_study(
            forward=grid.offsets, left=grid.offsets, speed=grid.offsets_speed, paths=evaluation,
            training_paths=training, horizon=horizon, horizon_study=reuse, baselines=baselines,
            on_horizons=keep, coarse_step=None if full_horizon_search else
            (coarse_step or OFFSETS_COARSE_STEP), **common)
    runs = len(result.specs) + (len(result.horizons.runs) if result.horizons else 0)
    return SimulationStudyRun(name, result, runs, chosen_checkpoint, cache_file,
                              tuple(training))
