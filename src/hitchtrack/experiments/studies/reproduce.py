"""The studies of the paper, each run and returned as data, for ``hitchtrack reproduce``.

The five experiment studies of ``hitchtrack compare --study`` (``methods``, ``mounts``,
``rear-mpc``, ``ablation``, ``field``, with the paper's experimental Tables: parameter set
``"field"``, :func:`run_experiment_study`) and the three simulation-section studies (``horizon``,
``speed``, ``offsets``, under their default
:class:`~hitchtrack.experiments.studies.simulation_studies.SimulationConditions`) on the
grids of :class:`~hitchtrack.experiments.studies.simulation_studies.StudyGrid`. Each becomes a
:class:`StudyOutcome`: the result, its JSON (with the study's conditions) and how many runs it
took. The simulation studies run through
:func:`~hitchtrack.experiments.studies.simulation_studies.run_simulation_study`, the function of
``hitchtrack compare --study NAME`` (:func:`simulation_outcome` makes its result an outcome).
:func:`hitchtrack.reports.reproduce.reproduce` writes their tables, figures and JSON and the
report. hitchtrack's own studies, not the paper's, run last, each in its ``--quick`` form
on any grid but the full one: ``robustness`` (sampled robots the controllers do not know,
:mod:`hitchtrack.experiments.studies.robustness`, :func:`run_robustness`), ``side-shift``
(the robot alone against a side-shift frame under GNSS noise,
:mod:`hitchtrack.experiments.studies.side_shift_study`, :func:`run_side_shift`) and
``tradeoff`` (Pareto fronts of accuracy against effort,
:mod:`hitchtrack.experiments.studies.tradeoff`, :func:`run_tradeoff`).

Grids
-----
``simulation_studies.FULL_GRID`` is the paper's protocol (the full ``horizon`` and ``offsets``
grids are hundreds of thousands of runs); ``simulation_studies.QUICK_GRID`` is a coarse first
look (``--quick``), the same as ``hitchtrack compare --study NAME --quick``.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from hitchtrack.experiments.studies import simulation_studies as studies
from hitchtrack.experiments.studies.experiment_studies import STUDIES, StudyResult, run_study
from hitchtrack.experiments.studies.robustness import (
    QUICK_EVALUATION_PATHS,
    QUICK_ROBOTS,
    ROBOTS,
    RobustnessStudy,
    run_robustness_study,
    study_variants,
)
from hitchtrack.experiments.studies.side_shift_study import (
    SideShiftStudy,
    run_side_shift_study,
    side_shift_specs,
)
from hitchtrack.experiments.studies.simulation_studies import (
    BASELINES,
    MOUNT_NAMES,
    OFFSETS_COARSE_STEP,
    HorizonStudy,
    OffsetsStudy,
    SimulationStudyRun,
    SpeedStudy,
    StudyGrid,
    first_paths,
)
from hitchtrack.experiments.studies.tradeoff import (
    TradeoffStudy,
    run_tradeoff_study,
    study_conditions,
    study_configurations,
)
from hitchtrack.paths import evaluation_paths, training_paths

__all__ = [
    "ALTERNATIVE_KEY",
    "ALTERNATIVE_PARAMETER_SET",
    "CHECKPOINTED_STUDIES",
    "EXPERIMENT_PARAMETER_SET",
    "EXPERIMENT_STUDIES",
    "MPC_STUDIES",
    "REPRODUCED_STUDIES",
    "ROBUSTNESS_STUDY",
    "SIDE_SHIFT_STUDY",
    "SIMULATION_STUDY_NAMES",
    "TRADEOFF_STUDY",
    "StudyOutcome",
    "excluded_controllers",
    "mpc_available",
    "planned_runs",
    "run_experiment_study",
    "run_robustness",
    "run_side_shift",
    "run_tradeoff",
    "simulation_outcome",
]

#: The studies of ``hitchtrack compare --study`` from the paper's EXPERIMENTS section.
EXPERIMENT_STUDIES = ("methods", "mounts", "rear-mpc", "ablation", "field")
#: The studies of the paper's SIMULATIONS section.
SIMULATION_STUDY_NAMES = ("horizon", "speed", "offsets")
#: hitchtrack's study of robots the controllers do not know.
ROBUSTNESS_STUDY = "robustness"
#: hitchtrack's study of a side-shift frame under GNSS noise.
SIDE_SHIFT_STUDY = "side-shift"
#: hitchtrack's study of accuracy against effort over controller parameters.
TRADEOFF_STUDY = "tradeoff"
#: The studies that checkpoint their runs (and resume from them).
CHECKPOINTED_STUDIES = (*SIMULATION_STUDY_NAMES, ROBUSTNESS_STUDY, TRADEOFF_STUDY)
#: Every study, in the order they run and appear in the report.
REPRODUCED_STUDIES = (*EXPERIMENT_STUDIES, *SIMULATION_STUDY_NAMES, ROBUSTNESS_STUDY,
                      SIDE_SHIFT_STUDY, TRADEOFF_STUDY)
#: Parameter set of the experiment studies: the paper's experimental Tables.
EXPERIMENT_PARAMETER_SET = "field"
#: The studies with MPC cases (left out without CasADi).
MPC_STUDIES = ("methods", "rear-mpc")
#: The other parameter set the experiment studies also run with (the paper's simulation
#: gains), for the controllers whose gains differ: the report compares the two.
ALTERNATIVE_PARAMETER_SET = "simulation"
#: Key of an experiment study's JSON with its rows under :data:`ALTERNATIVE_PARAMETER_SET`.
ALTERNATIVE_KEY = "alternative_parameter_set"


def mpc_available() -> bool:
    """Whether CasADi (the ``mpc`` extra) can be imported."""
    return importlib.util.find_spec("casadi") is not None


#: The result of one of the three simulation studies.
SimulationStudy = HorizonStudy | SpeedStudy | OffsetsStudy


@dataclass(frozen=True)
class StudyOutcome:
    """One study of the paper, run.

    Attributes
    ----------
    name : str
        The study (one of :data:`REPRODUCED_STUDIES`).
    result : StudyResult, HorizonStudy, SpeedStudy or OffsetsStudy
        What the study returned.
    data : dict
        ``result.to_json()`` with a ``"conditions"`` block (parameter set, speeds, terrain,
        sideslip source, tool, paths).
    runs : int
        Simulation runs behind the result.
    notes : tuple of str
        E.g. the MPC cases skipped without CasADi.
    """

    name: str
    result: StudyResult | SimulationStudy | RobustnessStudy | SideShiftStudy | TradeoffStudy
    data: dict[str, Any]
    runs: int
    notes: tuple[str, ...] = field(default=())


def excluded_controllers(name: str, excluded: Sequence[str]) -> tuple[str, ...]:
    """The controllers of ``excluded`` that study ``name`` leaves out (only the MPC studies)."""
    return tuple(excluded) if name in MPC_STUDIES else ()


def _training(grid: StudyGrid) -> dict[str, Any]:
    return first_paths(training_paths(), grid.training_paths)


def run_experiment_study(name: str, *, workers: int = 1, progress: bool = False,
                         excluded: Sequence[str] = ()) -> StudyOutcome:
    """Run experiment study ``name`` with the paper's experimental Tables.

    Parameters
    ----------
    name : str
        One of :data:`EXPERIMENT_STUDIES`.
    workers : int
        Local worker processes.
    progress : bool
        A progress bar.
    excluded : sequence of str
        Controllers to leave out of the MPC studies (``("mpc",)`` without CasADi).

    Returns
    -------
    StudyOutcome
        The :class:`~hitchtrack.experiments.studies.experiment_studies.StudyResult` and its JSON.
    """
    notes = []
    left_out = excluded_controllers(name, excluded)
    if left_out:
        notes.append("CasADi is not installed (the `mpc` extra): the MPC cases were skipped.")
    study = run_study(name, parameter_set=EXPERIMENT_PARAMETER_SET, workers=workers,
                      progress=progress, exclude_controllers=left_out)
    data = study.to_json()
    rows = data["runs"]
    runs, controllers, extra = _alternative_runs(name, rows, workers=workers, progress=progress,
                                                 excluded=left_out)
    data[ALTERNATIVE_KEY] = {"parameter_set": ALTERNATIVE_PARAMETER_SET,
                             "rerun_controllers": controllers, "runs": runs}
    if controllers:
        notes.append(f"Also run with parameter set `{ALTERNATIVE_PARAMETER_SET}` for "
                     f"{', '.join(controllers)} (its gains differ): {extra} more runs, "
                     "compared in the summary.")
    data["conditions"] = {
        "parameter_set": EXPERIMENT_PARAMETER_SET,
        "speed": sorted({row["speed"] for row in rows}),
        "terrain": sorted({row["terrain"] for row in rows}),
        "observer": sorted({row["observer"] for row in rows}),
        "tool": sorted({row["tool"] for row in rows}),
        "path": "field" if name == "field" else "validation",
        "gnss_noise": None,
    }
    return StudyOutcome(name, study, data, len(rows) + extra, tuple(notes))


def _alternative_runs(name: str, rows: list[dict[str, Any]], *, workers: int, progress: bool,
                      excluded: Sequence[str]) -> tuple[list[dict[str, Any]], list[str], int]:
    """The study's rows with :data:`ALTERNATIVE_PARAMETER_SET`: (rows, controllers rerun, runs).

    Only the controllers whose parameters differ between the two sets for a case run again;
    the other rows are those of ``rows`` (the same parameters give the same run).
    """
    from hitchtrack.controllers.parameter_sets import (
        PARAMETERISED_CONTROLLERS,
        parameter_set_params,
    )

    cases = [c for c in STUDIES[name].cases(None, None) if c.controller not in excluded]
    differ = sorted({case.controller for case in cases
                     if case.params is None and case.controller in PARAMETERISED_CONTROLLERS
                     and parameter_set_params(case.controller, case.implement,
                                              ALTERNATIVE_PARAMETER_SET)
                     != parameter_set_params(case.controller, case.implement,
                                             EXPERIMENT_PARAMETER_SET)})
    if not differ:
        return [dict(row) for row in rows], [], 0
    others = sorted({case.controller for case in cases} - set(differ))
    study = run_study(name, parameter_set=ALTERNATIVE_PARAMETER_SET, workers=workers,
                      progress=progress, exclude_controllers=(*excluded, *others))
    rerun = iter(study.to_json()["runs"])
    merged = []
    for row in rows:
        if row["controller"] not in differ:
            merged.append(dict(row))
            continue
        other = next(rerun)
        if (other["controller"], other["mount"]) != (row["controller"], row["mount"]):
            raise RuntimeError(f"study {name!r}: the {ALTERNATIVE_PARAMETER_SET} runs do not "
                               f"follow the cases' order ({other['controller']} "
                               f"{other['mount']} for {row['controller']} {row['mount']})")
        merged.append(other)
    return merged, differ, len(study.records)


def _own_quick(grid: StudyGrid) -> bool:
    """Whether hitchtrack's own studies run their ``--quick`` form: on any grid but the full."""
    return grid.name != studies.FULL_GRID.name


def run_robustness(grid: StudyGrid, *, checkpoint: str | None = None, workers: int = 1,
                   progress: bool = False) -> StudyOutcome:
    """Run the ``robustness`` study: in full on the full grid, its ``--quick`` form otherwise.

    Parameters
    ----------
    grid : StudyGrid
        Which form (:data:`~hitchtrack.experiments.studies.simulation_studies.FULL_GRID`:
        :data:`~hitchtrack.experiments.studies.robustness.ROBOTS` robots, every path).
    checkpoint : str, optional
        JSON-lines checkpoint of its runs.
    workers : int
        Worker processes.
    progress : bool
        Progress bars.

    Returns
    -------
    StudyOutcome
    """
    study = run_robustness_study(quick=_own_quick(grid), workers=workers,
                                 progress=progress, checkpoint=checkpoint)
    return StudyOutcome(ROBUSTNESS_STUDY, study, study.to_json(),
                        len(study.runs) + len(study.sensitivity), study.notes)


def run_side_shift(grid: StudyGrid) -> StudyOutcome:
    """Run the ``side-shift`` study: in full on the full grid, its ``--quick`` form otherwise.

    Parameters
    ----------
    grid : StudyGrid
        Which form (:data:`~hitchtrack.experiments.studies.simulation_studies.FULL_GRID`: three
        seeds on the field path; otherwise one).

    Returns
    -------
    StudyOutcome
        The :class:`~hitchtrack.experiments.studies.side_shift_study.SideShiftStudy`, its JSON
        with a ``"conditions"`` block.
    """
    study = run_side_shift_study(quick=_own_quick(grid))
    data = study.to_json()
    data["conditions"] = {"runs": len(study.rows),
                          "seeds": sorted({row.seed for row in study.rows}),
                          "conditions": sorted({row.condition for row in study.rows}),
                          "tools": sorted({row.tool for row in study.rows})}
    return StudyOutcome(SIDE_SHIFT_STUDY, study, data, len(study.rows))


def run_tradeoff(grid: StudyGrid, *, checkpoint: str | None = None, workers: int = 1,
                 progress: bool = False) -> StudyOutcome:
    """Run the ``tradeoff`` study: in full on the full grid, its ``--quick`` form otherwise.

    Parameters
    ----------
    grid : StudyGrid
        Which form (:data:`~hitchtrack.experiments.studies.simulation_studies.FULL_GRID`:
        the full parameter grids on every condition).
    checkpoint : str, optional
        JSON-lines checkpoint of its runs.
    workers : int
        Worker processes.
    progress : bool
        A progress bar.

    Returns
    -------
    StudyOutcome
    """
    study = run_tradeoff_study(quick=_own_quick(grid), workers=workers, progress=progress,
                               checkpoint=checkpoint)
    return StudyOutcome(TRADEOFF_STUDY, study, study.to_json(), len(study.runs))


def simulation_outcome(run: SimulationStudyRun) -> StudyOutcome:
    """A simulation study, run by ``compare --study NAME``'s function, as a :class:`StudyOutcome`.

    The function is
    :func:`~hitchtrack.experiments.studies.simulation_studies.run_simulation_study`.

    Parameters
    ----------
    run : SimulationStudyRun
        The ``horizon``, ``speed`` or ``offsets`` study.

    Returns
    -------
    StudyOutcome
        The study, its JSON with a ``"conditions"`` block that also names the training paths,
        and its runs (the s_h search's included).
    """
    data = run.result.to_json()
    data["conditions"] = {**run.result.conditions.to_json(),
                          "training_paths": list(run.training_paths)}
    return StudyOutcome(run.name, run.result, data, run.runs)


def planned_runs(name: str, grid: StudyGrid, *, excluded: Sequence[str] = (),
                 horizon_reused: bool = False) -> str:
    """What study ``name`` will run, in words (e.g. ``"8 runs"``), for the progress lines.

    Parameters
    ----------
    name : str
        One of :data:`REPRODUCED_STUDIES`.
    grid : StudyGrid
        The grids of the simulation studies.
    excluded : sequence of str
        Controllers left out of the MPC studies.
    horizon_reused : bool
        Whether ``speed`` reuses a finished ``horizon`` study's s_h*.

    Returns
    -------
    str
        The planned runs.
    """
    if name in EXPERIMENT_STUDIES:
        left_out = excluded_controllers(name, excluded)
        cases = [c for c in STUDIES[name].cases(None, None) if c.controller not in left_out]
        return f"{len(cases)} runs"
    if name == SIDE_SHIFT_STUDY:
        return f"{len(side_shift_specs(_own_quick(grid)))} runs"
    if name == ROBUSTNESS_STUDY:
        quick = _own_quick(grid)
        paths = 1 + (QUICK_EVALUATION_PATHS if quick else len(evaluation_paths()))
        robots = QUICK_ROBOTS if quick else ROBOTS
        return (f"{robots * len(study_variants()) * paths * len(MOUNT_NAMES)} runs ({robots} "
                f"robots × {len(study_variants())} controllers × {paths} paths × "
                f"{len(MOUNT_NAMES)} mounts) + the sensitivity curves")
    if name == TRADEOFF_STUDY:
        quick = _own_quick(grid)
        configurations = len(study_configurations(quick))
        conditions = len(study_conditions(quick))
        return (f"{configurations * conditions * len(MOUNT_NAMES)} runs ({configurations} "
                f"configurations × {conditions} conditions × {len(MOUNT_NAMES)} mounts)")
    training = len(_training(grid))
    evaluation = grid.evaluation_paths or 17
    search = len(MOUNT_NAMES) * len(grid.speeds) * len(grid.horizons) * training
    wide = " + the wider s_h for optima on an edge" if grid.wide_horizons else ""
    controllers = 1 + len(BASELINES)
    if name == "horizon":
        return f"{search} runs{wide}"
    if name == "speed":
        own = controllers * len(MOUNT_NAMES) * len(grid.speeds) * evaluation
        return (f"{own} runs (s_h* from horizon)" if horizon_reused
                else f"{own + search} runs{wide}")
    points = len(grid.offsets) ** 2
    own = controllers * points * evaluation
    return (f"{own} runs + the coarse-to-fine s_h search of {points} points "
            f"(about {len(_coarse_to_fine_scored(grid.horizons))} of {len(grid.horizons)} "
            f"horizons each, {training} training paths)")


def _coarse_to_fine_scored(horizons: Sequence[float]) -> list[float]:
    """The horizons the offsets study's default coarse-to-fine search scores, at most."""
    first = horizons[0]
    coarse = [h for h in horizons if abs((h - first) / OFFSETS_COARSE_STEP
                                         - round((h - first) / OFFSETS_COARSE_STEP)) < 1e-6]
    fine = (2 * round(OFFSETS_COARSE_STEP / (horizons[1] - horizons[0]))
            if len(horizons) > 1 else 0)
    return coarse + [math.nan] * max(0, min(fine, len(horizons) - len(coarse)))
