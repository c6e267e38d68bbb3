"""Study ``robustness``: accuracy on robots the controller does not know.

``hitchtrack compare --study robustness`` draws N plausible robots
(:func:`hitchtrack.robots.sample_robots`, N = :data:`ROBOTS` by default) and drives each, at
1 m/s on wet soil with the sideslip observer and RTK-like GNSS noise
(:data:`~hitchtrack.experiments.studies.limit_study.RTK_NOISE`), on
the validation path and the 17 evaluation paths with the four mounts, on the batch engine, with
the controllers of :data:`VARIANTS` that are registered:

* ``preview``: the preview controller built with the nominal robot (it does not know the
  plant);
* ``preview-adaptive``: the preview controller adapting online, from the nominal robot (when
  the registry has it);
* ``preview-identified``: the preview controller built with the robot identified from one
  drive of the validation path (:func:`identified_robot`: the drive simulated with a log, the
  log through :func:`hitchtrack.experiments.analyses.identify.identify`, the model read back
  from the robot file it writes);
* ``preview-true``: the preview controller built with the plant itself (the reference of the
  identification target);
* ``predictive``, ``backstepping``, ``lateral-servoing``, ``stanley``, nominal model.

Per controller and mount it reports the p50 / p95 / max over the runs (robots × paths) of the
worst transition peak and of the median |error|, and how many runs completed
(:meth:`RobustnessStudy.summary`); one-factor sensitivity curves
(:func:`hitchtrack.robots.one_factor_robots`: one of lag, dead time, dead zone, offset,
wheelbase, cornering stiffness across its range, the others nominal) on the validation path;
and the accuracy targets (:func:`robustness_targets`).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack.controllers.registry import CONTROLLERS
from hitchtrack.experiments.running.parallel import run_tasks
from hitchtrack.experiments.running.runs import RunSpec, simulate_spec_result
from hitchtrack.experiments.running.sweep import run_distinct_specs
from hitchtrack.experiments.studies.limit_study import RTK_NOISE, Target
from hitchtrack.io.drive_log import DriveLog
from hitchtrack.io.outputs import json_number, number_or_nan
from hitchtrack.params import MOUNTS, terrain
from hitchtrack.paths import Path, evaluation_paths, validation_path
from hitchtrack.robots import (
    NOMINAL_ROBOT,
    SENSITIVITY_FACTORS,
    Robot,
    one_factor_robots,
    robot_from_mapping,
    robot_to_mapping,
    sample_robots,
)

__all__ = [
    "ADAPTIVE",
    "IDENTIFICATION_MOUNT",
    "MODELS",
    "QUICK_ROBOTS",
    "ROBOTS",
    "VARIANTS",
    "RobustnessRun",
    "RobustnessStudy",
    "SensitivityPoint",
    "SummaryRow",
    "Variant",
    "drive_log_of",
    "format_robustness_table",
    "identified_robot",
    "robustness_targets",
    "run_robustness_study",
    "study_variants",
]

#: Robots of the full study, and of ``--quick``.
ROBOTS = 100
QUICK_ROBOTS = 3
#: Evaluation paths of ``--quick`` (the first ones; the validation path is always run).
QUICK_EVALUATION_PATHS = 3
#: Values of each factor on the sensitivity curves (full study, ``--quick``).
SENSITIVITY_POINTS = 9
QUICK_SENSITIVITY_POINTS = 3
#: Conditions of every run: ground, sideslip source, speed [m/s].
TERRAIN = "wet-soil"
SIDESLIP = "observer"
SPEED = 1.0
#: The registry name of the preview controller adapting online (in the study when registered).
ADAPTIVE = "preview-adaptive"
#: Mount of the identification drive.
IDENTIFICATION_MOUNT = "FL"
#: What a variant's controller is built with: the nominal robot, the one identified from a
#: drive, or the plant itself.
MODELS = ("nominal", "identified", "true")


@dataclass(frozen=True)
class Variant:
    """One controller of the study: a registry name and the robot it is built with.

    Attributes
    ----------
    label : str
        Name in the rows, the table and the figures.
    controller : str
        Registry name.
    model : {"nominal", "identified", "true"}
        See :data:`MODELS`.
    """

    label: str
    controller: str
    model: str = "nominal"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"Variant.model must be one of {MODELS}, got {self.model!r}")


#: The controllers of the study, in table order (those not registered are left out).
VARIANTS = (
    Variant("preview", "preview"),
    Variant(ADAPTIVE, ADAPTIVE),
    Variant("preview-identified", "preview", "identified"),
    Variant("preview-true", "preview", "true"),
    Variant("predictive", "predictive"),
    Variant("backstepping", "backstepping"),
    Variant("lateral-servoing", "lateral-servoing"),
    Variant("stanley", "stanley"),
)


def study_variants(labels: Sequence[str] | None = None) -> tuple[Variant, ...]:
    """The variants of :data:`VARIANTS` whose controller is registered (of ``labels``)."""
    known = {variant.label for variant in VARIANTS}
    if labels is not None:
        unknown = sorted(set(labels) - known)
        if unknown:
            raise ValueError(f"unknown controllers {unknown}; choose from {sorted(known)}")
    return tuple(variant for variant in VARIANTS if variant.controller in CONTROLLERS
                 and (labels is None or variant.label in labels))


class _JsonRow:
    """``to_json`` of a dataclass of plain fields."""

    def to_json(self) -> dict[str, Any]:
        """The row as JSON (its float NaNs as null)."""
        return {item.name: json_number(value) if isinstance(value, float) else value
                for item in dataclasses.fields(self)  # type: ignore[arg-type]
                for value in (getattr(self, item.name),)}


@dataclass(frozen=True)
class RobustnessRun(_JsonRow):
    """One run: robot, controller, path, mount, how it ended and its two metrics.

    Attributes
    ----------
    robot : int
        Index of the robot in the study's population.
    variant : str
        Label of the controller (:class:`Variant`).
    path, mount, status : str
        Path name, mount name, how the run ended.
    worst_transition : float
        Largest transition peak of |implement error| [m] (NaN on a path without transitions).
    median : float
        Median |implement error| [m].
    """

    robot: int
    variant: str
    path: str
    mount: str
    status: str
    worst_transition: float
    median: float

    @classmethod
    def from_json(cls, row: dict[str, Any]) -> RobustnessRun:
        """Inverse of :meth:`to_json`."""
        return cls(int(row["robot"]), str(row["variant"]), str(row["path"]), str(row["mount"]),
                   str(row["status"]), number_or_nan(row["worst_transition"]),
                   number_or_nan(row["median"]))


@dataclass(frozen=True)
class SensitivityPoint(_JsonRow):
    """One run of a sensitivity curve: ``factor`` at ``value``, the others nominal.

    Attributes
    ----------
    factor : str
        One of :data:`hitchtrack.robots.SENSITIVITY_FACTORS`.
    value : float
        The factor's value (:func:`hitchtrack.robots.one_factor_robots`).
    variant, mount, status : str
        Controller label, mount, how the run ended.
    worst_transition, median : float
        As in :class:`RobustnessRun` [m].
    """

    factor: str
    value: float
    variant: str
    mount: str
    status: str
    worst_transition: float
    median: float


@dataclass(frozen=True)
class SummaryRow:
    """The distribution of one controller's runs with one mount.

    Attributes
    ----------
    variant, mount : str
        Controller label and mount.
    runs, completed : int
        Runs, and how many reached the end of the path.
    worst : tuple of float
        p50, p95 and max of the worst transition peak over the runs with transitions [m].
    median : tuple of float
        p50, p95 and max of the runs' median |error| [m].
    """

    variant: str
    mount: str
    runs: int
    completed: int
    worst: tuple[float, float, float]
    median: tuple[float, float, float]

    def to_json(self) -> dict[str, Any]:
        """The row as JSON (NaN as null)."""
        return {"variant": self.variant, "mount": self.mount, "runs": self.runs,
                "completed": self.completed,
                **{f"worst_transition_{name}": json_number(value)
                   for name, value in zip(("p50", "p95", "max"), self.worst)},
                **{f"median_{name}": json_number(value)
                   for name, value in zip(("p50", "p95", "max"), self.median)}}


def _spread(values: Sequence[float]) -> tuple[float, float, float]:
    finite = np.asarray([value for value in values if not math.isnan(value)], dtype=float)
    if finite.size == 0:
        return math.nan, math.nan, math.nan
    p50, p95 = np.percentile(finite, [50.0, 95.0])
    return float(p50), float(p95), float(np.max(finite))


@dataclass(frozen=True)
class RobustnessStudy:
    """What :func:`run_robustness_study` ran.

    Attributes
    ----------
    robots : tuple of Robot
        The population (the plants), by index.
    identified : tuple of Robot
        The robot identified from each plant's drive (empty without ``preview-identified``).
    seed : int
        Seed of the population.
    variants : tuple of str
        The controllers run, in table order.
    paths : tuple of str
        The paths run.
    runs : tuple of RobustnessRun
        Every run of the population.
    sensitivity : tuple of SensitivityPoint
        Every run of the sensitivity curves.
    notes : tuple of str
        What was left out and why.
    """

    robots: tuple[Robot, ...]
    identified: tuple[Robot, ...]
    seed: int
    variants: tuple[str, ...]
    paths: tuple[str, ...]
    runs: tuple[RobustnessRun, ...]
    sensitivity: tuple[SensitivityPoint, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    def select(self, **criteria: Any) -> list[RobustnessRun]:
        """The runs whose attributes equal ``criteria``."""
        return [run for run in self.runs
                if all(getattr(run, key) == value for key, value in criteria.items())]

    def summary(self) -> list[SummaryRow]:
        """One :class:`SummaryRow` per controller and mount, in table order."""
        rows = []
        for variant in self.variants:
            for mount_name in MOUNTS:
                runs = self.select(variant=variant, mount=mount_name)
                if not runs:
                    continue
                rows.append(SummaryRow(
                    variant, mount_name, len(runs),
                    sum(run.status == "completed" for run in runs),
                    _spread([run.worst_transition for run in runs]),
                    _spread([run.median for run in runs])))
        return rows

    def to_json(self) -> dict[str, Any]:
        """``{"study": "robustness", "conditions", "rows", "targets", "runs", ...}``."""
        return {
            "study": "robustness",
            "conditions": {"terrain": TERRAIN, "sideslip": SIDESLIP, "speed": SPEED,
                           "gnss_noise": list(RTK_NOISE), "robots": len(self.robots),
                           "seed": self.seed, "paths": list(self.paths),
                           "mounts": list(MOUNTS), "variants": list(self.variants)},
            "rows": [row.to_json() for row in self.summary()],
            "targets": [target.to_json() for target in robustness_targets(self)],
            "robots": [robot_to_mapping(robot) for robot in self.robots],
            "identified": [robot_to_mapping(robot) for robot in self.identified],
            "runs": [run.to_json() for run in self.runs],
            "sensitivity": [point.to_json() for point in self.sensitivity],
            "notes": list(self.notes),
        }


def drive_log_of(robot: Robot, *, seed: int, speeds: Sequence[float] = (SPEED,),
                 path: Path | None = None) -> DriveLog:
    """The drive log of ``robot`` driven on ``path`` by the preview controller (nominal model).

    The study's conditions (wet soil, sideslip observer, RTK-like GNSS noise), the
    :data:`IDENTIFICATION_MOUNT`, on the scalar engine; with several ``speeds``, one drive at
    each, the logs one after the other (each later one shifted in time to follow the one
    before by a control period).

    Parameters
    ----------
    robot : Robot
        The plant.
    seed : int
        Seed of the GNSS noise.
    speeds : sequence of float
        Speed of each drive [m/s].
    path : Path, optional
        The validation path by default.

    Returns
    -------
    DriveLog
    """
    path = path or validation_path()
    logs = []
    for speed in speeds:
        spec = RunSpec(path, "identification", "preview", MOUNTS[IDENTIFICATION_MOUNT],
                       speed=float(speed), sideslip=SIDESLIP, terrain=TERRAIN,
                       gnss_noise=RTK_NOISE, seed=seed, robot=robot)
        logs.append(simulate_spec_result(spec).drive_log(path))
    if len(logs) == 1:
        return logs[0]
    columns: dict[str, list[np.ndarray]] = {item.name: [] for item in dataclasses.fields(DriveLog)
                                            if item.name != "source"}
    shift = 0.0
    for log in logs:
        period = float(np.median(np.diff(log.time)))
        for name in columns:
            values = getattr(log, name)
            columns[name].append(values - values[0] + shift if name == "time" else values)
        shift = columns["time"][-1][-1] + period
    return DriveLog(**{name: np.concatenate(parts) for name, parts in columns.items()},
                    source=f"simulated drives at {', '.join(f'{s:g}' for s in speeds)} m/s")


def identified_robot(robot: Robot, *, seed: int, speeds: Sequence[float] = (SPEED,),
                     path: Path | None = None) -> dict[str, Any]:
    """The robot file ``hitchtrack identify`` writes for one drive of ``robot`` (a mapping).

    :func:`drive_log_of` then :func:`hitchtrack.experiments.analyses.identify.identify`;
    :func:`hitchtrack.robots.robot_from_mapping` of the result is the model ``--model`` would
    read.
    """
    from hitchtrack.experiments.analyses.identify import identify

    return identify(drive_log_of(robot, seed=seed, speeds=speeds, path=path)).robot_file()


def _identify_task(task: tuple[int, Robot]) -> dict[str, Any]:
    seed, robot = task
    return identified_robot(robot, seed=seed)


def _check_robot_file(row: object) -> None:
    if not isinstance(row, dict):
        raise ValueError("an identified robot must be a JSON object")
    robot_from_mapping(row)


def _spec(path: Path, path_name: str, variant: Variant, mount_name: str, robot: Robot,
          model: Robot, seed: int) -> RunSpec:
    return RunSpec(path, path_name, variant.controller, MOUNTS[mount_name], speed=SPEED,
                   sideslip=SIDESLIP, terrain=TERRAIN, gnss_noise=RTK_NOISE, seed=seed,
                   robot=robot, model=model)


def _model(variant: Variant, robot: Robot, identified: Robot | None) -> Robot:
    if variant.model == "true":
        return robot
    if variant.model == "identified":
        assert identified is not None
        return identified
    return NOMINAL_ROBOT


def run_robustness_study(
    *,
    robots: int | None = None,
    seed: int = 0,
    quick: bool = False,
    controllers: Sequence[str] | None = None,
    sensitivity: bool = True,
    workers: int = 1,
    progress: bool = False,
    checkpoint: str | None = None,
) -> RobustnessStudy:
    """Run the ``robustness`` study (module docstring).

    Parameters
    ----------
    robots : int, optional
        Size of the population (:data:`ROBOTS`; :data:`QUICK_ROBOTS` with ``quick``).
    seed : int
        Seed of the population (:func:`hitchtrack.robots.sample_robots`); robot k's runs
        use GNSS-noise seed k.
    quick : bool
        :data:`QUICK_ROBOTS` robots, :data:`QUICK_EVALUATION_PATHS` evaluation paths,
        :data:`QUICK_SENSITIVITY_POINTS` points per sensitivity curve.
    controllers : sequence of str, optional
        Labels of :data:`VARIANTS` to run (all the registered ones by default).
    sensitivity : bool
        Run the one-factor sensitivity curves.
    workers : int
        Worker processes.
    progress : bool
        Progress bars.
    checkpoint : str, optional
        JSON-lines file of finished runs; the identifications go to the same name with
        ``.identify`` before the extension. An interrupted study resumes from them.

    Returns
    -------
    RobustnessStudy
    """
    count = robots if robots is not None else (QUICK_ROBOTS if quick else ROBOTS)
    variants = study_variants(controllers)
    notes: list[str] = []
    if controllers is None and ADAPTIVE not in CONTROLLERS:
        notes.append(f"{ADAPTIVE} left out: no controller of that name is registered")
    if not variants:
        raise ValueError("no controller of the study is registered")
    population = sample_robots(count, seed, ground=terrain(TERRAIN))
    paths: dict[str, Path] = {"validation": validation_path()}
    chosen = evaluation_paths()
    if quick:
        chosen = dict(list(chosen.items())[:QUICK_EVALUATION_PATHS])
    paths.update(chosen)

    identified: list[Robot] = []
    if any(variant.model == "identified" for variant in variants):
        files = run_tasks(_identify_task, list(enumerate(population)),
                          key=lambda task: f"identify|{task[0]}|{task[1]!r}",
                          workers=workers, progress=progress, desc="robustness: identify",
                          checkpoint=_identify_checkpoint(checkpoint),
                          validate=_check_robot_file)
        identified = [robot_from_mapping(mapping) for mapping in files]

    specs: list[RunSpec] = []
    labels: list[tuple[int, str, str, str]] = []
    for index, robot in enumerate(population):
        for variant in variants:
            model = _model(variant, robot, identified[index] if identified else None)
            for path_name, path in paths.items():
                for mount_name in MOUNTS:
                    specs.append(_spec(path, path_name, variant, mount_name, robot, model,
                                       index))
                    labels.append((index, variant.label, path_name, mount_name))
    points: list[tuple[str, float, str, str]] = []
    if sensitivity:
        curve = [variant for variant in variants if variant.model != "identified"]
        if len(curve) < len(variants):
            notes.append("sensitivity curves without preview-identified (one identification "
                         "drive per point)")
        validation = paths["validation"]
        for factor in SENSITIVITY_FACTORS:
            for value, robot in one_factor_robots(
                    factor, QUICK_SENSITIVITY_POINTS if quick else SENSITIVITY_POINTS,
                    ground=terrain(TERRAIN)):
                for variant in curve:
                    for mount_name in MOUNTS:
                        specs.append(_spec(validation, "validation", variant, mount_name,
                                           robot, _model(variant, robot, None), 0))
                        points.append((factor, value, variant.label, mount_name))
    # The same run may appear twice (a sensitivity robot that is the nominal one, the true
    # model of the nominal robot): each runs once.
    outcomes = run_distinct_specs(specs, workers=workers, progress=progress,
                                  checkpoint=checkpoint, desc="study robustness")
    runs = tuple(RobustnessRun(index, label, path_name, mount_name, outcome.status,
                               outcome.worst_transition, outcome.median)
                 for (index, label, path_name, mount_name), outcome
                 in zip(labels, outcomes))
    curves = tuple(SensitivityPoint(factor, value, label, mount_name, outcome.status,
                                    outcome.worst_transition, outcome.median)
                   for (factor, value, label, mount_name), outcome
                   in zip(points, outcomes[len(labels):]))
    return RobustnessStudy(tuple(population), tuple(identified), int(seed),
                           tuple(variant.label for variant in variants), tuple(paths), runs,
                           curves, tuple(notes))


def _identify_checkpoint(checkpoint: str | None) -> str | None:
    if checkpoint is None:
        return None
    stem, extension = os.path.splitext(checkpoint)
    return f"{stem}.identify{extension or '.jsonl'}"


#: Targets of the adapting preview controller: worst transition p95 and max [m], per mount,
#: and its worst transition against the predictive law's, run by run.
ADAPTIVE_P95 = 0.03
ADAPTIVE_MAX = 0.06
ADAPTIVE_RATIO = 0.5
#: The identified model's worst transition against the true model's: within this share, or
#: within :data:`IDENTIFIED_ABSOLUTE` [m].
IDENTIFIED_RELATIVE = 0.10
IDENTIFIED_ABSOLUTE = 0.003


def _paired(study: RobustnessStudy, variant: str, other: str
            ) -> list[tuple[RobustnessRun, RobustnessRun]]:
    against = {(run.robot, run.path, run.mount): run for run in study.select(variant=other)}
    return [(run, against[(run.robot, run.path, run.mount)])
            for run in study.select(variant=variant)
            if (run.robot, run.path, run.mount) in against]


def robustness_targets(study: RobustnessStudy) -> list[Target]:
    """The accuracy targets on the measured runs (those whose controllers ran)."""
    targets = []
    summary = {(row.variant, row.mount): row for row in study.summary()}
    if ADAPTIVE in study.variants:
        for mount_name in MOUNTS:
            row = summary.get((ADAPTIVE, mount_name))
            if row is None:
                continue
            p95, peak = row.worst[1], row.worst[2]
            targets.append(Target(
                f"{ADAPTIVE} {mount_name}: worst transition p95 ≤ {ADAPTIVE_P95} m and max ≤ "
                f"{ADAPTIVE_MAX} m", peak, ADAPTIVE_MAX,
                p95 <= ADAPTIVE_P95 and peak <= ADAPTIVE_MAX,
                f"p95 {p95:.4f} m, max {peak:.4f} m over {row.runs} runs"))
        runs = study.select(variant=ADAPTIVE)
        failed = [run for run in runs if run.status != "completed"]
        targets.append(Target(f"{ADAPTIVE} completes every run", float(len(failed)), 0.0,
                              not failed, f"{len(runs) - len(failed)} of {len(runs)} completed"))
        pairs = [(run.worst_transition / other.worst_transition, run)
                 for run, other in _paired(study, ADAPTIVE, "predictive")
                 if other.worst_transition > 0.0 and not math.isnan(run.worst_transition)]
        if pairs:
            ratio, worst = max(pairs, key=lambda item: item[0])
            within = sum(value <= ADAPTIVE_RATIO for value, _ in pairs)
            targets.append(Target(
                f"{ADAPTIVE}: worst transition ≤ {ADAPTIVE_RATIO} × the predictive law's in "
                "every run", ratio, ADAPTIVE_RATIO, ratio <= ADAPTIVE_RATIO,
                f"{within} of {len(pairs)} runs within; worst: robot {worst.robot} "
                f"{worst.path} {worst.mount}"))
    pairs_id = [(run, other) for run, other in _paired(study, "preview-identified",
                                                       "preview-true")
                if not (math.isnan(run.worst_transition) or math.isnan(other.worst_transition))]
    if pairs_id:
        def excess(pair: tuple[RobustnessRun, RobustnessRun]) -> float:
            run, other = pair
            allowed = max(IDENTIFIED_RELATIVE * other.worst_transition, IDENTIFIED_ABSOLUTE)
            return abs(run.worst_transition - other.worst_transition) / allowed

        worst_pair = max(pairs_id, key=excess)
        within = sum(excess(pair) <= 1.0 for pair in pairs_id)
        run, other = worst_pair
        targets.append(Target(
            f"preview-identified: worst transition within {IDENTIFIED_RELATIVE:.0%} or "
            f"{IDENTIFIED_ABSOLUTE * 1e3:g} mm of preview-true in every run",
            excess(worst_pair), 1.0, excess(worst_pair) <= 1.0,
            f"{within} of {len(pairs_id)} runs within; worst: robot {run.robot} {run.path} "
            f"{run.mount}, {run.worst_transition:.4f} m against {other.worst_transition:.4f} m"))
    return targets


def format_target(target: Target) -> str:
    """One ``[OK]`` / ``[SLOW]`` line of a target."""
    return (f"[{'OK' if target.met else 'SLOW'}] {target.name}: measured "
            f"{target.measured:.4g} (bound {target.bound:g}); {target.detail}")


def format_robustness_table(study: RobustnessStudy) -> str:
    """The summary rows, the sensitivity curves' worst values and the targets."""
    lines = [f"robustness: {len(study.robots)} sampled robots (seed {study.seed}), "
             f"{len(study.paths)} paths × {len(MOUNTS)} mounts, {SPEED:g} m/s, {TERRAIN}, "
             f"{SIDESLIP}, GNSS noise {RTK_NOISE[0]:g} m / {RTK_NOISE[1]:g} rad",
             "worst transition peak and median |error| [m] over the runs (robots × paths); "
             "completed runs",
             f"{'controller':<20}{'mount':<6}{'runs':>6}{'done':>6}"
             f"{'worst p50':>11}{'p95':>9}{'max':>9}{'median p50':>12}{'p95':>9}{'max':>9}"]
    for row in study.summary():
        cells = "".join(f"{value:>9.4f}" if not math.isnan(value) else f"{'—':>9}"
                        for value in row.worst)
        median = "".join(f"{value:>9.4f}" if not math.isnan(value) else f"{'—':>9}"
                         for value in row.median)
        lines.append(f"{row.variant:<20}{row.mount:<6}{row.runs:>6}{row.completed:>6}  "
                     f"{cells}   {median}")
    if study.sensitivity:
        lines += ["", "sensitivity (validation path, one factor across its range, the others "
                  "nominal): largest worst transition peak over the mounts [m] at each value, "
                  "low to high"]
        for factor in SENSITIVITY_FACTORS:
            points = [point for point in study.sensitivity if point.factor == factor]
            if not points:
                continue
            values = sorted({point.value for point in points})
            lines.append(f"  {factor} ({values[0]:.4g} … {values[-1]:.4g}):")
            for variant in study.variants:
                curve = []
                for value in values:
                    worst = [point.worst_transition for point in points
                             if point.variant == variant and point.value == value]
                    curve.append(max(worst) if worst else math.nan)
                if all(math.isnan(value) for value in curve):
                    continue
                lines.append(f"    {variant:<20}" + " ".join(f"{value:.4f}" for value in curve))
    lines += ["", "targets:"]
    lines += [f"  {format_target(target)}" for target in robustness_targets(study)]
    if not any(target.name.startswith(ADAPTIVE) for target in robustness_targets(study)):
        lines.append(f"  [----] {ADAPTIVE} targets not measured: the controller did not run")
    lines += [f"note: {note}" for note in study.notes]
    return "\n".join(lines)

