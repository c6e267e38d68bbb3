"""The paper's studies, replayed in simulation: ``hitchtrack compare --study NAME``.

Each study is a list of :class:`Case` (controller, implement, parameters, sideslip source,
terrain, tool, path) run in parallel processes and summarised into rows that extend the
``compare`` JSON schema with ``study``, ``observer``, ``terrain``, ``tool``,
``segment_median``, ``section_max`` and, for the MPC, ``solve_ms_median``, ``solve_ms_max``,
``solver_failures``.

Like the paper's experiments ("damp grass after a light rainfall"), ``methods``, ``mounts``,
``rear-mpc`` and ``ablation`` run on the slippery ``"damp-grass"`` terrain with the sideslip
observer unless stated; ``field`` runs on ``"tilled-soil"`` with the weeder and the
spring-tine cultivator in the soil. Parameters are the paper's experimental Tables
(:func:`hitchtrack.controllers.parameter_sets.field_params`) unless ``parameter_set`` is
``"simulation"`` (the paper's simulation gains) or ``"tuned"`` (every method tuned by the same
grid search, :mod:`hitchtrack.experiments.studies.equal_tuning`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack.controllers.parameter_sets import (
    PARAMETER_SETS,
    parameter_set_params,
    with_model_lag,
)
from hitchtrack.controllers.registry import CONTROLLER_LABELS
from hitchtrack.experiments.running.parallel import run_tasks
from hitchtrack.experiments.studies.compare import Comparison, RunRecord, simulate_case
from hitchtrack.params import ImplementPoint, mount, terrain, tool
from hitchtrack.paths import Path, field_path, validation_path
from hitchtrack.paths.library import FIELD_SECTIONS
from hitchtrack.robots import NOMINAL_ROBOT, Robot, require_robots
from hitchtrack.simulation import PoseSensor, SimResult, robot_options

__all__ = [
    "STUDIES",
    "Case",
    "StudyResult",
    "StudySpec",
    "run_study",
    "sample_section_maxima",
    "section_maxima",
]

#: Reference paths of the studies, by name.
PATHS: dict[str, Callable[[], Path]] = {"validation": validation_path, "field": field_path}
#: Named sections made of several segments, per path.
SECTIONS: dict[str, dict[str, tuple[str, ...]]] = {"validation": {}, "field": FIELD_SECTIONS}


@dataclass(frozen=True)
class Case:
    """One run of a study.

    Attributes
    ----------
    controller : str
        Registry name.
    implement : ImplementPoint
        The controlled point.
    observer : str
        Sideslip source: ``"none"``, ``"observer"`` or ``"oracle"``.
    terrain : str
        Terrain preset name (:data:`hitchtrack.params.TERRAINS`).
    tool : str
        Tool preset name (:data:`hitchtrack.params.TOOLS`).
    path : str
        ``"validation"`` or ``"field"``.
    params : Any
        Controller parameters (``None``: the study's parameter set).
    speed : float
        [m/s].
    column : str
        Column label in the study's table.
    group : str
        Group label (a block of the table, a column of the figure).
    """

    controller: str
    implement: ImplementPoint
    observer: str
    terrain: str
    tool: str
    path: str
    params: Any = None
    speed: float = 1.0
    column: str = ""
    group: str = ""


@dataclass(frozen=True)
class StudyResult(Comparison):
    """A :class:`~hitchtrack.experiments.studies.compare.Comparison` with its name and cases.

    ``parameter_set`` is the set the controllers' parameters came from (cases with explicit
    parameters keep theirs).
    """

    name: str = ""
    description: str = ""
    cases: tuple[Case, ...] = ()
    parameter_set: str = "field"

    def to_json(self) -> dict[str, Any]:
        """``{"study": name, "parameter_set": ..., "runs": [row, ...]}``."""
        return {"study": self.name, "parameter_set": self.parameter_set,
                "runs": [record.to_json_row() for record in self.records]}


def section_maxima(result: SimResult, path: Path, sections: dict[str, tuple[str, ...]]
                   ) -> dict[str, float]:
    """Max |true implement error| [m] while the implement is inside each named section.

    A section spans from the start of its first segment to the end of its last one; NaN when
    the run never got there.
    """
    return sample_section_maxima(result.trace.implement_s, result.trace.implement_error, path,
                                 sections)


def sample_section_maxima(s: np.ndarray, errors: np.ndarray, path: Path,
                          sections: dict[str, tuple[str, ...]]) -> dict[str, float]:
    """:func:`section_maxima` of samples: abscissae ``s`` [m] and signed errors [m]."""
    spans = {span.name: span for span in path.segments}
    magnitude = np.abs(errors)
    maxima = {}
    for name, members in sections.items():
        start = min(spans[member].start for member in members)
        end = max(spans[member].end for member in members)
        inside = (s >= start) & (s <= end)
        maxima[name] = float(np.max(magnitude[inside])) if np.any(inside) else float("nan")
    return maxima


def _milliseconds(values: Sequence[float] | np.ndarray) -> tuple[float, float]:
    if len(values) == 0:
        return float("nan"), float("nan")
    array = np.asarray(values, dtype=float) * 1e3
    return float(np.median(array)), float(np.max(array))


@dataclass(frozen=True)
class _Sensing:
    """GNSS noise (position std [m], heading std [rad]), seed, plant and model of every run.

    ``robot`` and ``model`` ``None``: the scenario's own robot, the controller built with it.
    """

    gnss_noise: tuple[float, float] | None = None
    seed: int = 0
    robot: Robot | None = None
    model: Robot | None = None


def _run(task: tuple[str, Case, str, _Sensing]) -> tuple[RunRecord, SimResult]:
    study, case, parameter_set, sensing = task
    path = PATHS[case.path]()
    chosen_terrain = terrain(case.terrain)
    chosen_tool = tool(case.tool)
    params = case.params
    if params is None:
        params = parameter_set_params(case.controller, case.implement, parameter_set)
    options: dict[str, Any] = {"terrain": chosen_terrain, "tool": chosen_tool,
                               "seed": sensing.seed}
    if sensing.gnss_noise is not None:
        options["sensor"] = PoseSensor(*sensing.gnss_noise)
    if sensing.robot is not None or sensing.model is not None:
        model = sensing.model or NOMINAL_ROBOT
        options.update(robot_options(sensing.robot, model, ground=chosen_terrain))
        if case.params is None:
            params = with_model_lag(params, model.actuator)
    record, result, controller = simulate_case(
        path, case.controller, case.implement, speed=case.speed, params=params,
        sideslip=case.observer, scenario_options=options)
    step_median, step_max = _milliseconds(result.control.step_seconds)
    extra: dict[str, Any] = {
        "study": study,
        "observer": case.observer,
        "terrain": chosen_terrain.name,
        "tool": chosen_tool.name,
        "segment_median": record.summary.segment_median,
        "parameter_set": parameter_set if case.params is None else "explicit",
        "gnss_noise": list(sensing.gnss_noise) if sensing.gnss_noise is not None else None,
        "seed": sensing.seed,
        "step_ms_median": step_median,
        "step_ms_max": step_max,
        "end_time": float(result.trace.time[-1]),
        "end_abscissa": float(result.trace.implement_s[-1]),
    }
    sections = SECTIONS[case.path]
    if sections:
        extra["section_max"] = section_maxima(result, path, sections)
    if hasattr(controller, "solver_failures"):
        solve_median, solve_max = _milliseconds(getattr(controller, "solve_seconds", []))
        extra.update(solve_ms_median=solve_median, solve_ms_max=solve_max,
                     solver_failures=int(controller.solver_failures))
    return dataclasses.replace(record, extra=extra), result


@dataclass(frozen=True)
class StudySpec:
    """A named study: its cases and how its table is laid out.

    Attributes
    ----------
    name : str
        CLI name.
    description : str
        One line for the table title.
    cases : callable
        ``(observer, terrain) -> list[Case]``; ``None`` arguments mean the study's defaults.
    rows : tuple of (str, callable)
        Table rows: label and ``record -> value`` (float or str).
    """

    name: str
    description: str
    cases: Callable[[str | None, str | None], list[Case]]
    rows: tuple[tuple[str, Callable[[RunRecord], Any]], ...] = field(default=())


def _summary(attribute: str) -> Callable[[RunRecord], Any]:
    return lambda record: getattr(record.summary, attribute)


def _transition(index: int) -> Callable[[RunRecord], Any]:
    return lambda record: record.summary.transition_max[index]


def _segment(name: str) -> Callable[[RunRecord], Any]:
    return lambda record: record.summary.segment_median.get(name, float("nan"))


def _section(name: str) -> Callable[[RunRecord], Any]:
    return lambda record: record.extra.get("section_max", {}).get(name, float("nan"))


def _extra(name: str) -> Callable[[RunRecord], Any]:
    return lambda record: record.extra.get(name, float("nan"))


_TRANSITIONS = tuple((f"{ordinal} t.p. max", _transition(i)) for i, ordinal in
                     enumerate(("1st", "2nd", "3rd", "4th", "5th")))
_OVERALL = (("Median", _summary("median")), ("IQR", _summary("iqr")), ("Max", _summary("max")))

#: Methods of the paper's Table "quantitative_comparison_expe3" plus the classic baselines.
METHODS = ("lateral-servoing", "backstepping", "mpc", "predictive", "pure-pursuit", "stanley")


def _methods(observer: str | None, ground: str | None) -> list[Case]:
    # The lag-aware MPC variant ("expe3-actuator") is not one of the paper's methods: it knows
    # the simulated actuator exactly. Study rear-mpc runs it with FL next to the rear mounts.
    return [Case(name, mount("FL"), observer or "observer", ground or "damp-grass", "none",
                 "validation", column=CONTROLLER_LABELS[name], group="FL")
            for name in METHODS]


def _mounts(observer: str | None, ground: str | None) -> list[Case]:
    return [Case("predictive", mount(name), observer or "observer", ground or "damp-grass",
                 "none", "validation", column=name, group="predictive")
            for name in ("FL", "FR", "RL", "RR")]


def _rear_mpc(observer: str | None, ground: str | None) -> list[Case]:
    from hitchtrack.controllers.mpc import MPC_PRESETS

    cases = [Case("mpc", mount(name), observer or "observer", ground or "damp-grass", "none",
                  "validation", params=MPC_PRESETS[preset], column=f"{label} {name}",
                  group=label)
             for preset, label in (("expe3", "MPC"), ("expe3-actuator", "MPC+actuator"))
             for name in ("FL", "RL", "RR")]
    cases += [Case("predictive", mount(name), observer or "observer", ground or "damp-grass",
                   "none", "validation", column=f"Predictive {name}", group="Predictive")
              for name in ("RL", "RR")]
    return cases


def _ablation(observer: str | None, ground: str | None) -> list[Case]:
    with_observer = observer or "observer"
    return [
        Case("predictive", mount("FL"), with_observer, ground or "damp-grass", "none",
             "validation", column=f"with S.O. ({with_observer})", group="FL"),
        Case("predictive", mount("FL"), "none", ground or "damp-grass", "none", "validation",
             column="without S.O.", group="FL"),
    ]


def _field(observer: str | None, ground: str | None) -> list[Case]:
    return [Case(name, mount("RR"), observer or "observer", ground or "tilled-soil", implement,
                 "field", column=CONTROLLER_LABELS[name], group=implement)
            for implement in ("weeder", "cultivator")
            for name in ("lateral-servoing", "backstepping", "predictive", "preview")]


#: The studies by CLI name.
STUDIES: dict[str, StudySpec] = {
    "methods": StudySpec(
        "methods", "FL mount, validation path: the paper's methods and classic baselines",
        _methods,
        (*_OVERALL, *_TRANSITIONS, ("MPC solve median [ms]", _extra("solve_ms_median")),
         ("MPC solve max [ms]", _extra("solve_ms_max")),
         ("step median [ms]", _extra("step_ms_median")))),
    "mounts": StudySpec(
        "mounts", "predictive law for the four mounts (Table parameters_expe2)", _mounts,
        (*_OVERALL, *_TRANSITIONS)),
    "rear-mpc": StudySpec(
        "rear-mpc", "the MPC with rear mounts (and the predictive law for reference)",
        _rear_mpc,
        (("status", lambda record: record.status),
         ("stopped at t [s]", _extra("end_time")),
         ("implement reached s [m]", _extra("end_abscissa")), *_OVERALL,
         ("solver failures", _extra("solver_failures")),
         ("MPC solve median [ms]", _extra("solve_ms_median")),
         ("MPC solve max [ms]", _extra("solve_ms_max")))),
    "ablation": StudySpec(
        "ablation", "predictive law (FL) with and without the sideslip observer", _ablation,
        (("Median during C1", _segment("C1")), ("Median during C2", _segment("C2")),
         ("Median during C3", _segment("C3")), ("Median (whole path)", _summary("median")))),
    "field": StudySpec(
        "field", "agricultural scenario, RR mount, weeder and spring-tine cultivator", _field,
        (("Median", _summary("median")), ("IQR", _summary("iqr")),
         ("Max during D1", _section("D1")), ("Max during D2", _section("D2")))),
}


def run_study(
    name: str,
    *,
    observer: str | None = None,
    terrain_name: str | None = None,
    parameter_set: str = "field",
    gnss_noise: tuple[float, float] | None = None,
    seed: int = 0,
    workers: int = 1,
    progress: bool = False,
    exclude_controllers: Sequence[str] = (),
    robot: Robot | None = None,
    model: Robot | None = None,
) -> StudyResult:
    """Run the study called ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    observer : str, optional
        Override the sideslip source of the cases that use one (``"observer"`` by default;
        ``"oracle"``, ``"none"``).
    terrain_name : str, optional
        Override the study's terrain preset.
    parameter_set : {"field", "simulation", "tuned"}
        The paper's experimental Tables (default), the paper's simulation gains with the
        grid-searched s_h, or every method tuned by one protocol
        (:mod:`hitchtrack.experiments.studies.equal_tuning`).
    gnss_noise : tuple of (float, float), optional
        Position std [m] and heading std [rad] of the GNSS pose given to the controllers
        (:class:`~hitchtrack.simulation.PoseSensor`); perfect sensing by default.
    seed : int
        Seed of the noise (and of the soil forces of the tools).
    workers : int
        Worker processes.
    progress : bool
        Show a progress bar.
    exclude_controllers : sequence of str
        Registry names whose cases are left out (e.g. ``("mpc",)`` without CasADi).
    robot : Robot, optional
        The simulated robot, the plant, of every run (its tyres where it has its own, else the
        study's ground's); by default the scenario's own (the nominal robot).
    model : Robot, optional
        What the controllers and the observer are built with (their lag through the
        parameter set's parameters, :func:`~hitchtrack.controllers.parameter_sets.
        with_model_lag`; cases with explicit parameters keep theirs); the nominal robot when
        only ``robot`` is given.

    Returns
    -------
    StudyResult
        Records, traces and the cases, in the study's order.
    """
    try:
        spec = STUDIES[name]
    except KeyError:
        raise ValueError(f"unknown study {name!r}; choose one of {sorted(STUDIES)}") from None
    if parameter_set not in PARAMETER_SETS:
        raise ValueError(f"parameter_set must be one of {PARAMETER_SETS}, got {parameter_set!r}")
    sensing = _Sensing(gnss_noise=None if gnss_noise is None else
                       (float(gnss_noise[0]), float(gnss_noise[1])), seed=int(seed),
                       robot=robot, model=model)
    if robot is not None or model is not None:
        require_robots(sensing, *(name for name in ("robot", "model")
                                  if getattr(sensing, name) is not None))
    if sensing.gnss_noise is not None:
        PoseSensor(*sensing.gnss_noise)  # range check before starting the workers
    cases = [case for case in spec.cases(observer, terrain_name)
             if case.controller not in set(exclude_controllers)]
    if not cases:
        raise ValueError(f"study {name!r} has no case left without {list(exclude_controllers)}")
    outcomes = run_tasks(_run, [(name, case, parameter_set, sensing) for case in cases],
                         key=lambda task: f"{task[1]}", workers=workers, progress=progress,
                         desc=f"study {name}")
    records = []
    for (record, _), case in zip(outcomes, cases):
        records.append(dataclasses.replace(record, extra={**record.extra, "column": case.column,
                                                          "group": case.group}))
    return StudyResult(
        path=PATHS[cases[0].path](),
        records=tuple(records),
        results=tuple(result for _, result in outcomes),
        name=name,
        description=spec.description,
        cases=tuple(cases),
        parameter_set=parameter_set,
    )
