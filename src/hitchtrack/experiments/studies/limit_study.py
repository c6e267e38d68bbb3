"""Study ``limit``: how close each controller comes to the physical limit of implement tracking.

``hitchtrack compare --study limit`` runs, for the four mounts at 1 m/s:

* ``paper`` conditions (the paper's simulations: wet soil, sideslip observer): the validation
  path and the 17 evaluation paths;
* ``rtk`` conditions: damp grass, observer, RTK-like GNSS noise (0.02 m, 0.0035 rad), on the
  validation path;
* ``speeds``: the preview controller alone on the 17 evaluation paths × 4 mounts × the eight
  speeds of the ``speed`` study, to count the runs that do not complete,

with the preview controller, the predictive law (the ``"simulation"`` set), the lag-aware MPC
(``MPC_PRESETS["expe3-actuator"]``), backstepping and Stanley, and beside them the limit:
:func:`hitchtrack.experiments.analyses.bound.tracking_bound` (the offline optimal control over the
whole path, replayed open-loop), when CasADi is installed. The table gives the worst
transition peak and the RMSE of every run; :func:`limit_targets` checks the preview
controller's accuracy targets on the measured numbers. The ``field`` scenario (both tools)
is the ``field`` study, which runs the preview controller too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack.controllers.parameter_sets import parameter_set_params
from hitchtrack.experiments.running.runs import RunSpec
from hitchtrack.experiments.running.sweep import run_distinct_specs
from hitchtrack.params import MOUNTS
from hitchtrack.paths import Path, evaluation_paths, validation_path

__all__ = ["LIMIT_CONTROLLERS", "RTK_NOISE", "LimitRow", "LimitStudy", "format_limit_table",
           "limit_targets", "run_limit_study"]

#: The controllers of the study, in table order.
LIMIT_CONTROLLERS = ("preview", "predictive", "mpc", "backstepping", "stanley")
#: RTK-like GNSS noise: position std [m], heading std [rad] (dual antenna, 0.2°).
RTK_NOISE = (0.02, 0.0035)
#: Conditions: terrain, sideslip source, GNSS noise (position [m], heading [rad]) or None.
CONDITIONS: dict[str, tuple[str, str, tuple[float, float] | None]] = {
    "paper": ("wet-soil", "observer", None),
    "rtk": ("damp-grass", "observer", RTK_NOISE),
}
#: Speeds of the completion count [m/s] (those of the ``speed`` study).
SPEEDS = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0)


@dataclass(frozen=True)
class LimitRow:
    """One run (or one bound) of the study.

    Attributes
    ----------
    condition : str
        ``"paper"``, ``"rtk"`` or ``"speeds"``.
    path : str
        Path name.
    controller : str
        Registry name, or ``"limit"`` for the bound.
    mount : str
        ``"FL"``, ``"FR"``, ``"RL"``, ``"RR"``.
    speed : float
        [m/s].
    status : str
        How the run ended (the bound: the solver's status).
    worst_transition, rmse, max : float
        Largest transition peak, RMSE and max of |implement error| [m] (NaN if not run).
    """

    condition: str
    path: str
    controller: str
    mount: str
    speed: float
    status: str
    worst_transition: float
    rmse: float
    max: float

    def to_json(self) -> dict[str, Any]:
        """The row as JSON (NaN as null)."""
        def plain(value: float) -> float | None:
            return None if math.isnan(value) else float(value)

        return {"condition": self.condition, "path": self.path,
                "controller": self.controller, "mount": self.mount, "speed": self.speed,
                "status": self.status, "worst_transition": plain(self.worst_transition),
                "rmse": plain(self.rmse), "max": plain(self.max)}


@dataclass(frozen=True)
class LimitStudy:
    """The rows of the study and the notes of what was left out."""

    rows: tuple[LimitRow, ...]
    notes: tuple[str, ...] = field(default_factory=tuple)

    def select(self, **criteria: Any) -> list[LimitRow]:
        """The rows whose attributes equal ``criteria``."""
        return [row for row in self.rows
                if all(getattr(row, key) == value for key, value in criteria.items())]

    def to_json(self) -> dict[str, Any]:
        """``{"study": "limit", "rows": [...], "targets": [...], "notes": [...]}``."""
        return {"study": "limit", "rows": [row.to_json() for row in self.rows],
                "targets": [target.to_json() for target in limit_targets(self)],
                "notes": list(self.notes)}


def _params(controller: str, implement: Any, speed: float) -> Any:
    if controller == "mpc":
        from hitchtrack.controllers.mpc import MPC_PRESETS

        return MPC_PRESETS["expe3-actuator"]
    return parameter_set_params(controller, implement, "simulation")


def run_limit_study(
    *,
    evaluation: bool = True,
    quick: bool = False,
    controllers: Sequence[str] = LIMIT_CONTROLLERS,
    bound: bool = True,
    workers: int = 1,
    progress: bool = False,
    bound_function: Callable[..., Any] | None = None,
    checkpoint: str | None = None,
) -> LimitStudy:
    """Run the ``limit`` study (module docstring).

    Parameters
    ----------
    evaluation : bool
        Include the 17 evaluation paths (the validation path only otherwise).
    quick : bool
        Three evaluation paths, two speeds for the completion count, no MPC on the
        evaluation paths (for CI and a first look).
    controllers : sequence of str
        Subset of :data:`LIMIT_CONTROLLERS`.
    bound : bool
        Compute the limit (needs CasADi; left out with a note otherwise).
    workers : int
        Processes for the scalar runs (MPC, Stanley).
    progress : bool
        Progress bars.
    bound_function : callable, optional
        ``(path, implement, speed) -> result`` with ``replay_summary`` and ``solver.status``
        (for tests); the
        default is :func:`hitchtrack.experiments.analyses.bound.tracking_bound`.
    checkpoint : str, optional
        JSON-lines file of finished runs (an interrupted study resumes from it).

    Returns
    -------
    LimitStudy
    """
    unknown = set(controllers) - set(LIMIT_CONTROLLERS)
    if unknown:
        raise ValueError(f"unknown controllers {sorted(unknown)}; choose from "
                         f"{LIMIT_CONTROLLERS}")
    notes: list[str] = []
    paths: dict[str, Path] = {"validation": validation_path()}
    if evaluation:
        chosen = evaluation_paths()
        if quick:
            chosen = dict(list(chosen.items())[:3])
        paths.update(chosen)
    if "mpc" in controllers:
        try:
            import casadi  # noqa: F401
        except ImportError:
            controllers = [name for name in controllers if name != "mpc"]
            notes.append("MPC left out: CasADi is not installed (pip install hitchtrack[mpc])")
    specs: list[RunSpec] = []
    labels: list[tuple[str, str, str, str, float]] = []
    for condition, (terrain_name, observer, noise) in CONDITIONS.items():
        for path_name, path in paths.items():
            if condition == "rtk" and path_name != "validation":
                continue
            for controller in controllers:
                if controller == "mpc" and quick and path_name != "validation":
                    continue
                for mount_name, implement in MOUNTS.items():
                    specs.append(RunSpec(path, path_name, controller, implement, speed=1.0,
                                         sideslip=observer, terrain=terrain_name,
                                         gnss_noise=noise,
                                         params=_params(controller, implement, 1.0)))
                    labels.append((condition, path_name, controller, mount_name, 1.0))
    if "preview" in controllers and evaluation:
        for path_name, path in paths.items():
            if path_name == "validation":
                continue
            for speed in (SPEEDS[1::5] if quick else SPEEDS):
                for mount_name, implement in MOUNTS.items():
                    specs.append(RunSpec(path, path_name, "preview", implement, speed=speed,
                                         sideslip="observer", terrain="wet-soil",
                                         params=_params("preview", implement, speed)))
                    labels.append(("speeds", path_name, "preview", mount_name, speed))
    # The completion count at 1 m/s repeats the ``paper`` runs: run each spec once.
    outcomes = run_distinct_specs(specs, workers=workers, progress=progress,
                                  checkpoint=checkpoint, desc="study limit")
    rows = [LimitRow(condition, path_name, controller, mount_name, speed, outcome.status,
                     outcome.worst_transition, outcome.rmse, outcome.max)
            for (condition, path_name, controller, mount_name, speed), outcome
            in zip(labels, outcomes)]
    if bound:
        rows.extend(_bounds(paths, quick, notes, bound_function, progress))
    return LimitStudy(tuple(rows), tuple(notes))


def _bounds(paths: dict[str, Path], quick: bool, notes: list[str],
            bound_function: Callable[..., Any] | None, progress: bool) -> list[LimitRow]:
    if bound_function is None:
        try:
            import casadi  # noqa: F401

            from hitchtrack.experiments.analyses.bound import tracking_bound
        except ImportError:
            notes.append("limit left out: the bound needs CasADi (pip install hitchtrack[mpc])")
            return []
        bound_function = tracking_bound
    rows = []
    chosen = {name: path for name, path in paths.items()
              if not quick or name == "validation"}
    from tqdm import tqdm

    with tqdm(total=len(chosen) * len(MOUNTS), desc="limit (optimal control)", unit="solve",
              disable=not progress, leave=False) as bar:
        for path_name, path in chosen.items():
            for mount_name, implement in MOUNTS.items():
                result = bound_function(path, implement, 1.0)
                metrics = result.replay_summary
                peaks = [value for value in metrics.transition_max if not math.isnan(value)]
                rows.append(LimitRow("paper", path_name, "limit", mount_name, 1.0,
                                     str(result.solver.status),
                                     max(peaks) if peaks else math.nan,
                                     float(metrics.rmse), float(metrics.max)))
                bar.update(1)
    return rows


@dataclass(frozen=True)
class Target:
    """One of the preview controller's accuracy targets, checked on the measured numbers."""

    name: str
    measured: float
    bound: float
    met: bool
    detail: str

    def to_json(self) -> dict[str, Any]:
        """The target as JSON."""
        return {"name": self.name, "measured": None if math.isnan(self.measured)
                else self.measured, "bound": self.bound, "met": self.met,
                "detail": self.detail}


def limit_targets(study: LimitStudy) -> list[Target]:
    """The accuracy targets this study measures, each with the worst measured value."""
    targets = []
    for condition, limit, label in (("paper", 0.02, "validation, wet soil + observer"),
                                    ("rtk", 0.05, "validation, damp grass + observer + RTK")):
        rows = study.select(condition=condition, path="validation", controller="preview")
        if rows:
            worst = max(rows, key=lambda row: row.worst_transition)
            targets.append(Target(f"worst transition ≤ {limit} m ({label})",
                                  worst.worst_transition, limit,
                                  worst.worst_transition <= limit,
                                  f"worst mount {worst.mount}: "
                                  + ", ".join(f"{row.mount} {row.worst_transition:.3f}"
                                              for row in rows)))
    ratios = []
    for row in study.select(condition="paper", controller="preview"):
        other = study.select(condition="paper", controller="predictive", path=row.path,
                             mount=row.mount)
        if other and other[0].worst_transition > 0:
            ratios.append((row.worst_transition / other[0].worst_transition, row.path,
                           row.mount))
    if ratios:
        worst_ratio = max(ratios)
        targets.append(Target("worst transition ≤ 0.25 × the predictive law's, every path "
                              "and mount", worst_ratio[0], 0.25, worst_ratio[0] <= 0.25,
                              f"worst {worst_ratio[1]} {worst_ratio[2]}; "
                              f"{sum(r[0] <= 0.25 for r in ratios)} of {len(ratios)} within"))
    speeds = study.select(condition="speeds")
    if speeds:
        failed = [row for row in speeds if row.status != "completed"]
        targets.append(Target("completes on every evaluation path × mount × speed",
                              float(len(failed)), 0.0, not failed,
                              f"{len(speeds) - len(failed)} of {len(speeds)} completed"
                              + (": " + ", ".join(f"{row.path} {row.mount} {row.speed:g} m/s "
                                                  f"{row.status}" for row in failed[:10])
                                 if failed else "")))
    return targets


#: Width of a cell of the limit table (status, worst transition peak / RMSE) [characters].
CELL = 26


def format_limit_table(study: LimitStudy) -> str:
    """Worst transition peak [m] / RMSE [m] per controller and mount, per condition."""
    lines = []
    names = ["limit", *LIMIT_CONTROLLERS]
    for condition in CONDITIONS:
        rows = study.select(condition=condition)
        if not rows:
            continue
        lines.append(f"{condition}: worst transition peak / RMSE [m], 1 m/s "
                     f"({CONDITIONS[condition][0]}, {CONDITIONS[condition][1]}"
                     f"{', GNSS noise' if CONDITIONS[condition][2] else ''})")
        path_names = list(dict.fromkeys(row.path for row in rows))
        width = max(len("path"), *(len(name) for name in path_names)) + 2
        lines.append(f"{'path':<{width}}{'controller':<14}"
                     + "".join(f"{m:>{CELL}}" for m in MOUNTS))
        for path_name in path_names:
            for name in names:
                cells = []
                for mount_name in MOUNTS:
                    found = study.select(condition=condition, path=path_name, controller=name,
                                         mount=mount_name)
                    if not found:
                        cells.append(f"{'—':>{CELL}}")
                        continue
                    row = found[0]
                    worst, rmse = ("—" if math.isnan(value) else f"{value:.4f}"
                                   for value in (row.worst_transition, row.rmse))
                    text = f"{worst} / {rmse}"
                    if row.status not in ("completed", "Solve_Succeeded"):
                        text = f"{row.status[:9]} {text}"
                    cells.append(f"{text:>{CELL}}")
                if any(cell.strip() != "—" for cell in cells):
                    lines.append(f"{path_name:<{width}}{name:<14}" + "".join(cells))
        lines.append("")
    speeds = study.select(condition="speeds")
    if speeds:
        done = sum(row.status == "completed" for row in speeds)
        lines.append(f"speeds: preview completed {done} of {len(speeds)} runs "
                     f"({len({row.path for row in speeds})} paths × 4 mounts × "
                     f"{len({row.speed for row in speeds})} speeds); worst transition peak "
                     f"{np.nanmax([row.worst_transition for row in speeds]):.3f} m")
        lines.append("")
    lines.append("targets:")
    for target in limit_targets(study):
        lines.append(f"  [{'met' if target.met else 'MISSED'}] {target.name}: measured "
                     f"{target.measured:.3f} (bound {target.bound:g}); {target.detail}")
    for note in study.notes:
        lines.append(f"note: {note}")
    return "\n".join(lines)
