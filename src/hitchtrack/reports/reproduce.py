"""Every study of the paper in one call, with a report next to the paper's numbers.

:func:`reproduce` (``hitchtrack reproduce --out DIR``) runs the five experiment studies of
``hitchtrack compare --study`` and the three simulation-section studies
(:mod:`hitchtrack.experiments.studies.reproduce`, which returns them as data) and writes into
``DIR``, per study, ``NAME_table.txt``, ``NAME.png`` and ``NAME.json``, then ``report.md``
(:func:`build_report`): hitchtrack's numbers next to the paper's
(:data:`hitchtrack.experiments.studies.paper.PAPER_NUMBERS`) and the paper's claims checked on the
results (:data:`hitchtrack.experiments.studies.paper.CLAIMS`).

Resuming
--------
Each study's JSON is written last, atomically, with a ``"reproduce"`` block (grid, runs, wall
time, conditions). A study whose JSON has that block for the same grid, and whose table (and
figure) exist, is finished and is not run again: a re-run of a finished ``DIR`` only rebuilds
the report from the JSON files. The simulation studies checkpoint every run in
``DIR/NAME_checkpoint.jsonl``, so an interrupted one resumes with the runs it is missing. The
experiment studies (2–8 runs, seconds each) are not checkpointed: an interrupted one runs
again whole.

The report says which grid
(:class:`~hitchtrack.experiments.studies.simulation_studies.StudyGrid`)
the simulation studies ran on.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypedDict

import hitchtrack.experiments.studies.paper as paper
from hitchtrack.experiments.studies.experiment_studies import StudyResult
from hitchtrack.experiments.studies.reproduce import (
    ALTERNATIVE_KEY,
    ALTERNATIVE_PARAMETER_SET,
    CHECKPOINTED_STUDIES,
    EXPERIMENT_PARAMETER_SET,
    EXPERIMENT_STUDIES,
    REPRODUCED_STUDIES,
    ROBUSTNESS_STUDY,
    SIDE_SHIFT_STUDY,
    SIMULATION_STUDY_NAMES,
    TRADEOFF_STUDY,
    StudyOutcome,
    excluded_controllers,
    mpc_available,
    planned_runs,
    run_experiment_study,
    run_robustness,
    run_side_shift,
    run_tradeoff,
    simulation_outcome,
)
from hitchtrack.experiments.studies.robustness import (
    RobustnessStudy,
    format_robustness_table,
)
from hitchtrack.experiments.studies.side_shift_study import (
    SideShiftStudy,
    format_side_shift_table,
)
from hitchtrack.experiments.studies.simulation_studies import (
    FULL_GRID,
    QUICK_GRID,
    HorizonStudy,
    SpeedStudy,
    StudyGrid,
    run_simulation_study,
)
from hitchtrack.experiments.studies.tradeoff import TradeoffStudy, format_tradeoff_table
from hitchtrack.io.outputs import write_json_atomic, write_text_atomic
from hitchtrack.reports import sweeps as tables
from hitchtrack.reports.results import format_study_table

__all__ = [
    "REPORT_NAME",
    "REPRODUCED_STUDIES",
    "Reproduction",
    "StudyRun",
    "build_report",
    "load_finished",
    "reproduce",
    "write_study_outputs",
]

#: The report's file name in the output folder.
REPORT_NAME = "report.md"


@dataclass(frozen=True)
class StudyRun:
    """What :func:`reproduce` did for one study.

    Attributes
    ----------
    name : str
        The study.
    runs : int
        Simulation runs behind its results.
    seconds : float
        Wall time of the call that finished it [s].
    kept : bool
        ``True`` when it had finished earlier and was not run again.
    files : tuple of str
        Files written (or kept), relative to the output folder.
    notes : tuple of str
        E.g. the MPC columns skipped without CasADi.
    """

    name: str
    runs: int
    seconds: float
    kept: bool
    files: tuple[str, ...]
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Reproduction:
    """The result of :func:`reproduce`.

    Attributes
    ----------
    out : str
        The output folder.
    grid : StudyGrid
        The grids used.
    studies : tuple of StudyRun
        One per study run or kept, in order.
    report : str
        Path of ``report.md``.
    seconds : float
        Wall time of the call [s].
    """

    out: str
    grid: StudyGrid
    studies: tuple[StudyRun, ...]
    report: str
    seconds: float = 0.0
    data: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    @property
    def runs(self) -> int:
        """Simulation runs this call ran (the studies kept from earlier calls not counted)."""
        return sum(study.runs for study in self.studies if not study.kept)

    def summary(self) -> str:
        """One line: studies, runs, wall time [s], grid and report (what the CLI prints)."""
        kept = [study for study in self.studies if study.kept]
        earlier = (f"; {len(kept)} kept from an earlier call, with "
                   f"{sum(study.runs for study in kept)} runs" if kept else "")
        count = len(self.studies)
        return (f"{count} stud{'y' if count == 1 else 'ies'}, {self.runs} runs in "
                f"{self.seconds:.1f} s of wall time ({self.grid.name} grid{earlier}); "
                f"wrote {self.report}")


def _files(name: str, figures: bool) -> tuple[str, ...]:
    return (f"{name}_table.txt", *((f"{name}.png",) if figures else ()), f"{name}.json")


def load_finished(out: str | os.PathLike[str], name: str, grid: StudyGrid, *,
                  figures: bool = True, excluded: Sequence[str] = ()) -> dict[str, Any] | None:
    """The JSON of study ``name`` in ``out`` if it finished with this grid, else ``None``.

    Finished means: ``NAME.json`` holds a ``"reproduce"`` block with the same grid (and, for
    the experiment studies, the same controllers left out), and its table (and, with
    ``figures``, its figure) exist.
    """
    folder = os.fspath(out)
    if not all(os.path.exists(os.path.join(folder, f)) for f in _files(name, figures)):
        return None
    try:
        with open(os.path.join(folder, f"{name}.json"), encoding="utf-8") as stream:
            data = json.load(stream)
    except (OSError, ValueError):
        return None
    meta = data.get("reproduce") if isinstance(data, dict) else None
    if not isinstance(meta, dict) or meta.get("grid") != grid.to_json():
        return None
    if name in EXPERIMENT_STUDIES and (list(meta.get("excluded_controllers", [])) != list(
            excluded) or not isinstance(data.get(ALTERNATIVE_KEY), dict)):
        return None
    return data


def _checkpoint_lines(file: str) -> int:
    if not os.path.exists(file):
        return 0
    with open(file, encoding="utf-8") as stream:
        return sum(1 for line in stream if line.strip())


def write_study_outputs(outcome: StudyOutcome, out: str, *, figures: bool = True) -> None:
    """Write the table ``NAME_table.txt`` and, with ``figures``, the figure ``NAME.png``.

    Parameters
    ----------
    outcome : StudyOutcome
        A study of :mod:`hitchtrack.experiments.studies.reproduce` (an experiment study,
        a simulation study, ``robustness``, ``side-shift`` or ``tradeoff``).
    out : str
        The output folder.
    figures : bool
        Write the figure (needs matplotlib).
    """
    result = outcome.result
    if isinstance(result, SideShiftStudy):
        table = format_side_shift_table(result)
    elif isinstance(result, RobustnessStudy):
        table = format_robustness_table(result)
    elif isinstance(result, TradeoffStudy):
        table = format_tradeoff_table(result)
    elif isinstance(result, StudyResult):
        table = format_study_table(result)
    elif isinstance(result, HorizonStudy):
        table = tables.format_horizon_table(result)
    elif isinstance(result, SpeedStudy):
        table = tables.format_speed_table(result)
    else:
        table = tables.format_offsets_table(result)
    write_text_atomic(table + "\n", os.path.join(out, f"{outcome.name}_table.txt"))
    if not figures:
        return
    from hitchtrack import plots
    from hitchtrack.plots import sweeps as sweep_figures

    if isinstance(result, SideShiftStudy):
        figure = plots.plot_side_shift_study(result, title=table.splitlines()[0])
    elif isinstance(result, RobustnessStudy):
        figure = plots.plot_robustness_study(result, title=table.splitlines()[0])
    elif isinstance(result, TradeoffStudy):
        figure = plots.plot_tradeoff_study(result, title=table.splitlines()[0])
    elif isinstance(result, StudyResult):
        figure = plots.plot_comparison(result, title=table.splitlines()[0])
    elif isinstance(result, HorizonStudy):
        figure = sweep_figures.plot_horizon_study(result)
    elif isinstance(result, SpeedStudy):
        figure = sweep_figures.plot_speed_study(result)
    else:
        figure = sweep_figures.plot_offsets_study(result)
    figure.save(os.path.join(out, f"{outcome.name}.png"))


def reproduce(
    out: str | os.PathLike[str],
    *,
    quick: bool = False,
    only: Sequence[str] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    engine: str = "auto",
    progress: bool = False,
    figures: bool = True,
    log: Callable[[str], None] | None = None,
    grid: StudyGrid | None = None,
) -> Reproduction:
    """Run every study of the paper (or those of ``only``) into ``out`` and write the report.

    Parameters
    ----------
    out : path-like
        Output folder (created). Finished studies found there are kept (module docstring).
    quick : bool
        Use :data:`QUICK_GRID` instead of :data:`FULL_GRID` for the simulation studies.
    only : sequence of str, optional
        Names of :data:`REPRODUCED_STUDIES` to run; the report covers every finished study
        in ``out``.
    workers : int
        Local worker processes.
    scheduler : str, optional
        Address of a Dask scheduler for the simulation studies' runs (the experiment
        studies, a few runs each, run in local processes).
    engine : {"auto", "batch", "scalar"}
        Simulation engine of the simulation studies.
    progress : bool
        Per-study progress bars.
    figures : bool
        Write ``NAME.png`` (needs matplotlib).
    log : callable, optional
        Called with one line when each study starts and finishes.
    grid : StudyGrid, optional
        Other grids (overrides ``quick``; e.g. an even smaller one in tests).

    Returns
    -------
    Reproduction
        What was run or kept, and where the report is.
    """
    started = time.perf_counter()
    chosen = grid or (QUICK_GRID if quick else FULL_GRID)
    names = list(REPRODUCED_STUDIES if not only else dict.fromkeys(only))
    unknown = [name for name in names if name not in REPRODUCED_STUDIES]
    if unknown:
        raise ValueError(f"unknown study {unknown[0]!r}; choose from {list(REPRODUCED_STUDIES)}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    folder = os.fspath(out)
    os.makedirs(folder, exist_ok=True)
    excluded = () if mpc_available() else ("mpc",)
    say = log or (lambda line: None)

    done: list[StudyRun] = []
    horizon_study: HorizonStudy | None = None
    ordered = [name for name in REPRODUCED_STUDIES if name in names]
    for number, name in enumerate(ordered, start=1):
        tag = f"[{number}/{len(ordered)}] {name}"
        finished = load_finished(folder, name, chosen, figures=figures,
                                 excluded=excluded_controllers(name, excluded))
        if finished is not None:
            meta = finished["reproduce"]
            done.append(StudyRun(name, int(meta["runs"]), float(meta["seconds"]), True,
                                 _files(name, figures), tuple(meta.get("notes", ()))))
            say(f"{tag}: finished earlier ({meta['runs']} runs, {meta['seconds']:.1f} s), kept")
            if name == "horizon":
                horizon_study = HorizonStudy.from_json(finished)
            continue
        if name in ("speed", "offsets") and horizon_study is None:
            previous = load_finished(folder, "horizon", chosen, figures=False)
            horizon_study = HorizonStudy.from_json(previous) if previous else None
        reused = name == "speed" and horizon_study is not None
        checkpoint = os.path.join(folder, f"{name}_checkpoint.jsonl")
        before = _checkpoint_lines(checkpoint) if name in CHECKPOINTED_STUDIES else 0
        resumed = f", {before} already in its checkpoint" if before else ""
        planned = planned_runs(name, chosen, excluded=excluded, horizon_reused=reused)
        say(f"{tag}: starting, {planned}{resumed}")
        clock = time.perf_counter()
        if name in EXPERIMENT_STUDIES:
            outcome = run_experiment_study(name, workers=workers, progress=progress,
                                           excluded=excluded)
        elif name == ROBUSTNESS_STUDY:
            outcome = run_robustness(chosen, checkpoint=checkpoint, workers=workers,
                                     progress=progress)
        elif name == SIDE_SHIFT_STUDY:
            outcome = run_side_shift(chosen)
        elif name == TRADEOFF_STUDY:
            outcome = run_tradeoff(chosen, checkpoint=checkpoint, workers=workers,
                                   progress=progress)
        else:
            # compare's function, with the horizon study's s_h (in memory or its JSON) and no
            # s_h cache: every study's JSON holds all its runs, resumed or not.
            outcome = simulation_outcome(run_simulation_study(
                name, folder, grid=chosen, checkpoint=checkpoint, horizons_from=horizon_study,
                cache=False, engine=engine, workers=workers, scheduler=scheduler,
                progress=progress))
            if isinstance(outcome.result, HorizonStudy):  # the ``horizon`` study itself
                horizon_study = outcome.result
        write_study_outputs(outcome, folder, figures=figures)
        seconds = time.perf_counter() - clock
        data, runs, notes = outcome.data, outcome.runs, list(outcome.notes)
        data["reproduce"] = {
            "grid": chosen.to_json(), "runs": runs, "seconds": seconds,
            "from_checkpoint": before, "notes": notes,
            "excluded_controllers": list(excluded_controllers(name, excluded)),
        }
        write_json_atomic(data, os.path.join(folder, f"{name}.json"))
        done.append(StudyRun(name, runs, seconds, False, _files(name, figures), tuple(notes)))
        say(f"{tag}: done, {runs} runs in {seconds:.1f} s")
    data = {}
    for name in REPRODUCED_STUDIES:
        found = load_finished(folder, name, chosen, figures=figures,
                              excluded=excluded_controllers(name, excluded))
        if found is not None:
            data[name] = found
    report = os.path.join(folder, REPORT_NAME)
    write_text_atomic(build_report(data, grid=chosen, figures=figures), report)
    return Reproduction(out=folder, grid=chosen, studies=tuple(done), report=report,
                        seconds=time.perf_counter() - started, data=data)


# --------------------------------------------------------------------------- the report


_DESCRIPTIONS = {
    "methods": "FL mount on the validation path: the paper's four methods (and two classic "
               "baselines); paper: Table \"quantitative_comparison_expe3\"",
    "mounts": "the predictive law with FL, FR, RL, RR on the validation path; paper: Fig. "
              "\"control_law_validation\" and its text",
    "rear-mpc": "the MPC with rear mounts (and the predictive law for reference); paper: "
                "the text of the comparison section",
    "ablation": "the predictive law (FL) with and without the sliding observer; paper: "
                "Table \"observer_ablation\"",
    "field": "the agricultural scenario, RR mount, weeder and spring-tine cultivator; paper: "
             "Table \"quantitative_comparison_agri_scenario\"",
    "horizon": "RMSE on the training paths vs the prediction horizon s_h; paper: Fig. "
               "\"square_error_vs_sh\" and its text",
    "speed": "median and IQR on the evaluation paths vs speed, s_h* per speed; paper: Fig. "
             "\"erreur_en_fonction_vitesse\" and its text",
    "offsets": "median and IQR on the evaluation paths vs implement position; paper: Fig. "
               "\"error_colormap_ts_ty\" and its text",
    "robustness": "hitchtrack's own study, not the paper's: the preview controller (nominal, "
                  "adapting, identified and true models) and the other laws on sampled robots "
                  "the controllers do not know; `hitchtrack compare --study robustness`",
    "side-shift": "hitchtrack's own study, not the paper's: the preview controller with the "
                  "implement fixed, on a side-shift frame under tool-steer and under the "
                  "coordinated controller, RTK-like GNSS noise; `hitchtrack compare --study "
                  "side-shift`",
    "tradeoff": "hitchtrack's own study, not the paper's: Pareto fronts of implement accuracy "
                "against steering and shift effort over grids of the preview, predictive and "
                "backstepping parameters and of the coordinated side-shift, with their knee "
                "points; `hitchtrack compare --study tradeoff`",
}

_MARK = {True: "✔", False: "✘", None: "–"}


def _num(value: float | None) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.3f}"


def _compared(name: str, data: Mapping[str, Any]
              ) -> list[tuple[paper.PaperNumber, float | None, bool]]:
    rows = list(data.get("runs") or [])
    compared = []
    for number in paper.PAPER_NUMBERS:
        if number.study != name:
            continue
        row = paper.find_row(rows, number.select)
        completed = row is not None and row.get("status", "completed") == "completed"
        value = paper.metric_value(row, number.metric) if completed else None
        compared.append((number, value, paper.agrees(value, number.value)))
    return compared


def _conditions_text(name: str, data: Mapping[str, Any]) -> str:
    conditions = data.get("conditions") or {}
    if name == SIDE_SHIFT_STUDY:
        return (f"the field path (tools {', '.join(conditions.get('tools', []))}) and the "
                f"validation path, four mounts, seeds "
                f"{', '.join(str(seed) for seed in conditions.get('seeds', []))}, 1 m/s, "
                "dynamic plant, sideslip observer, GNSS noise 0.02 m / 0.0035 rad "
                "(`docs/side_shift.md`)")
    if name == ROBUSTNESS_STUDY:
        noise = conditions.get("gnss_noise") or []
        return (f"{conditions.get('robots')} sampled robots (seed {conditions.get('seed')}), "
                f"{len(conditions.get('paths', []))} paths × "
                f"{len(conditions.get('mounts', []))} mounts, {conditions.get('speed')} m/s, "
                f"terrain {conditions.get('terrain')}, sideslip {conditions.get('sideslip')}, "
                f"GNSS noise {' m / '.join(str(value) for value in noise)} rad")
    if name == TRADEOFF_STUDY:
        noise = conditions.get("gnss_noise") or []
        runs = conditions.get("runs") or []
        return (f"{'quick form' if data.get('quick') else 'full grids'}, {len(runs)} "
                f"conditions ({', '.join(str(row.get('name')) for row in runs)}) × "
                f"{len(conditions.get('mounts', []))} mounts, {conditions.get('speed')} m/s, "
                f"sideslip {conditions.get('sideslip')}, GNSS noise "
                f"{' m / '.join(str(value) for value in noise)} rad, seed "
                f"{conditions.get('seed')}, nominal robot known")
    if name in EXPERIMENT_STUDIES:
        join = lambda key: ", ".join(str(v) for v in conditions.get(key, []))  # noqa: E731
        return (f"parameter set `{conditions.get('parameter_set', data.get('parameter_set'))}` "
                f"(the paper's experimental Tables); {join('speed')} m/s; terrain "
                f"{join('terrain')}; sideslip {join('observer')}; tool {join('tool')}; "
                f"{conditions.get('path', '?')} path; perfect pose")
    params = conditions.get("params", {})
    gains = ", ".join(f"{key} {value}" for key, value in params.items()
                      if key != "horizon_length")
    return (f"the paper's simulation conditions: terrain {conditions.get('terrain')}, sideslip "
            f"{conditions.get('observer')}, tool {conditions.get('tool')}, predictive law "
            f"{gains} with s_h searched; baselines backstepping and lateral servoing with their "
            f"simulation parameters; training paths "
            f"{', '.join(conditions.get('training_paths', []))}"
            + ("" if name == "horizon" else
               f"; evaluation paths {', '.join(data.get('paths', [])) or '–'}")
            + "; perfect pose")


def _horizon_table(data: Mapping[str, Any]) -> list[str]:
    searches = list(data.get("searches") or [])
    speeds = sorted({float(s["speed"]) for s in searches})
    mounts = list(dict.fromkeys(s.get("mount") or "I" for s in searches))
    by = {(s.get("mount") or "I", float(s["speed"])): s for s in searches}
    lines = ["s_h* [m] (RMSE at s_h* [m]; width within 5 % [m]; `edge` when s_h* is an end of "
             "the grid):", "", "| mount | " + " | ".join(f"{v:g} m/s" for v in speeds) + " |",
             "|---|" + "---|" * len(speeds)]
    for mount_name in mounts:
        cells = []
        for speed in speeds:
            s = by.get((mount_name, speed))
            if s is None:
                cells.append("")
                continue
            edge = f" {s['at_edge']} edge" if s.get("at_edge") else ""
            cells.append(f"{_num(s.get('optimal_horizon'))} ({_num(s.get('optimal_rmse'))}; "
                         f"{_num(s.get('near_optimal_width'))}{edge})")
        lines.append(f"| {mount_name} | " + " | ".join(cells) + " |")
    return lines


def _speed_table(data: Mapping[str, Any]) -> list[str]:
    rows = list(data.get("aggregates") or [])
    controllers = list(dict.fromkeys(row["controller"] for row in rows))
    speeds = sorted({float(row["speed"]) for row in rows})
    by = {(row["controller"], row["group"], float(row["speed"])): row for row in rows}
    columns = [(c, g) for c in controllers for g in ("front", "rear")]
    lines = ["median (IQR) of |e| [m] over the evaluation paths and the group's mounts:", "",
             "| speed [m/s] | " + " | ".join(f"{c} {g}" for c, g in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for speed in speeds:
        cells = []
        for c, g in columns:
            row = by.get((c, g, speed))
            if row is None:
                cells.append("")
            elif row.get("median") is None:
                cells.append(f"not completed ({row.get('status')})")
            else:
                cells.append(f"{_num(row['median'])} ({_num(row.get('iqr'))})")
        lines.append(f"| {speed:g} | " + " | ".join(cells) + " |")
    return lines


def _offsets_table(data: Mapping[str, Any]) -> list[str]:
    cells = [c for c in data.get("cells") or [] if c.get("controller") == "predictive"]
    forward = sorted({float(c["implement_forward"]) for c in cells})
    left = sorted({float(c["implement_left"]) for c in cells}, reverse=True)
    by = {(float(c["implement_forward"]), float(c["implement_left"])): c for c in cells}
    if len(forward) * len(left) > 81:
        return ["The predictive law's maps are in the figure and the table file."]
    lines = ["Predictive law, median (IQR) of |e| [m]; rows I_y, columns I_s [m]:", "",
             "| I_y \\ I_s | " + " | ".join(f"{v:g}" for v in forward) + " |",
             "|---|" + "---|" * len(forward)]
    for y in left:
        row = []
        for s in forward:
            c = by.get((s, y))
            row.append("" if c is None else (f"{_num(c.get('median'))} ({_num(c.get('iqr'))})"
                                             if c.get("median") is not None
                                             else str(c.get("status"))))
        lines.append(f"| {y:g} | " + " | ".join(row) + " |")
    return lines


def _robustness_targets(data: Mapping[str, Any]) -> list[str]:
    """The robustness (or side-shift) study's targets as a list (from its JSON)."""
    targets = data.get("targets") or []
    if not targets:
        return ["No target measured (the controllers they are about did not run)."]
    return ["Targets:", ""] + [
        f"- {'OK' if target.get('met') else 'SLOW'}: {target.get('name')} — "
        f"{target.get('detail')}" for target in targets]


def _tradeoff_knees(data: Mapping[str, Any]) -> list[str]:
    """The tradeoff study's knee points, one per front (from its JSON)."""
    fronts = data.get("fronts") or []
    if not fronts:
        return ["No front (no configuration completed every run)."]
    lines = [f"Knee points (rule `{data.get('knee_method')}`):", ""]
    for front in fronts:
        accuracy, effort = front.get("objectives") or ["?", "?"]
        values = [_num(value) for value in front.get("knee_objectives") or [None, None]]
        lines.append(f"- {front.get('family')}, {accuracy} vs {effort}: "
                     f"{front.get('knee_family')} {front.get('knee')} ({values[0]}, {values[1]}); "
                     f"{len(front.get('points') or [])} of {front.get('candidates')} on the front"
                     + (", degenerate" if front.get("degenerate") else ""))
    return lines


def _statuses(data: Mapping[str, Any]) -> str:
    counts: dict[str, int] = {}
    for row in data.get("runs") or []:
        counts[row.get("status", "?")] = counts.get(row.get("status", "?"), 0) + 1
    return ", ".join(f"{count} {status}" for status, count in sorted(counts.items()))


class _Tally(TypedDict):
    numbers: int
    agree: int
    claims: int
    hold: int
    holding: list[str]


def _tally(names: Sequence[str], data: Mapping[str, Mapping[str, Any]],
           rows_of: Callable[[Mapping[str, Any]], Mapping[str, Any] | None]) -> _Tally:
    """Numbers that agree and claims that hold over the studies ``names`` found in ``data``.

    ``rows_of(study)`` gives the JSON the numbers are read from (``None``: study skipped);
    ``holding`` lists ``"study: claim"`` of the claims that hold.
    """
    tally: _Tally = {"numbers": 0, "agree": 0, "claims": 0, "hold": 0, "holding": []}
    for name in names:
        study = rows_of(data[name]) if name in data else None
        if study is None:
            continue
        compared = _compared(name, study)
        tally["numbers"] += len(compared)
        tally["agree"] += sum(ok for *_, ok in compared)
        for claim, check in paper.check_claims(name, study):
            tally["claims"] += 1
            if check.holds is True:
                tally["hold"] += 1
                tally["holding"].append(f"{name}: {claim.text}")
    return tally


def _why(data: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Why the numbers differ, and what the alternative parameter set gives (from ``data``)."""
    experiments = [name for name in EXPERIMENT_STUDIES
                   if isinstance(data.get(name, {}).get(ALTERNATIVE_KEY), dict)]
    if not experiments:
        return []
    field = _tally(experiments, data, lambda study: study)
    other = _tally(experiments, data, lambda study: study[ALTERNATIVE_KEY])
    simulation = _tally(SIMULATION_STUDY_NAMES, data, lambda study: study)
    per_study = []
    for name in experiments:
        mine = _tally([name], data, lambda study: study)
        alternative = _tally([name], data, lambda study: study[ALTERNATIVE_KEY])
        numbers = (f"{alternative['agree']} of {alternative['numbers']} numbers"
                   if alternative["numbers"] else "no number")
        per_study.append(f"{name} {numbers}, {alternative['hold']} of {alternative['claims']} "
                         "claims "
                         f"(`{EXPERIMENT_PARAMETER_SET}`: {mine['agree']} and {mine['hold']})")
    lines = [
        f"- Why: the experiment studies ({', '.join(experiments)}) run the paper's "
        f"*experimental* gains (parameter set `{EXPERIMENT_PARAMETER_SET}`, the Tables of its "
        "field trials, tuned by hand on the paper's real robot) on hitchtrack's simulator, "
        "which is not that robot: its plant, terrain and actuator are models "
        "(`docs/studies.md`), so gains tuned on the robot need not give the robot's errors "
        "here. With the paper's *simulation* gains "
        f"(`--params {ALTERNATIVE_PARAMETER_SET}`) the same studies give {other['agree']} of "
        f"{other['numbers']} numbers and {other['hold']} of {other['claims']} claims "
        f"(`{EXPERIMENT_PARAMETER_SET}`: {field['agree']} of {field['numbers']} and "
        f"{field['hold']} of {field['claims']}); per study: " + "; ".join(per_study)
        + (". The simulation studies, which use the simulation gains already: "
           + (f"{simulation['agree']} of {simulation['numbers']} numbers, "
              if simulation["numbers"] else "")
           + f"{simulation['hold']} of {simulation['claims']} claims."
           if simulation["numbers"] or simulation["claims"] else "."),
    ]
    gained = [item for item in other["holding"] if item not in field["holding"]]
    lost = [item for item in field["holding"] if item not in other["holding"]]
    if gained:
        lines.append(f"- Claims that hold with `--params {ALTERNATIVE_PARAMETER_SET}` and not "
                     f"with `{EXPERIMENT_PARAMETER_SET}`: " + "; ".join(gained) + ".")
    if lost:
        lines.append(f"- Claims that hold with `{EXPERIMENT_PARAMETER_SET}` and not with "
                     f"`--params {ALTERNATIVE_PARAMETER_SET}`: " + "; ".join(lost) + ".")
    return lines


def build_report(data: Mapping[str, Mapping[str, Any]], *, grid: StudyGrid,
                 figures: bool = True) -> str:
    """``report.md``: hitchtrack's numbers next to the paper's, and the claims checked.

    Parameters
    ----------
    data : mapping of str to dict
        Study name → the study's JSON as :func:`reproduce` writes it (with its
        ``"reproduce"`` block: runs, seconds, notes). Studies missing here are listed as not
        run.
    grid : StudyGrid
        The grid the simulation studies ran on (named in the report).
    figures : bool
        Link the figures.

    Returns
    -------
    str
        Markdown. Every hitchtrack number in it comes from ``data``.
    """
    sections: list[str] = []
    disagreements: list[str] = []
    totals = {"numbers": 0, "agree": 0, "claims": 0, "hold": 0, "undecided": 0,
              "runs": 0, "seconds": 0.0}
    for name in REPRODUCED_STUDIES:
        if name not in data:
            disagreements.append(f"**{name}**: not run (no finished results in this folder)")
            continue
        study = data[name]
        meta = study.get("reproduce") or {}
        lines = [f"## {name}", "", _DESCRIPTIONS[name] + ".", ""]
        files = [f"[table]({name}_table.txt)", f"[JSON]({name}.json)"]
        if figures:
            files.insert(0, f"[figure]({name}.png)")
        kind = "evaluation runs" if name in ("speed", "offsets") else "runs"
        statuses = _statuses(study)
        lines += [f"- Runs: {meta.get('runs', '?')}"
                  + (f" (status of the {len(study.get('runs') or [])} {kind}: {statuses})"
                     if statuses else "")
                  + f"; wall time {float(meta.get('seconds', math.nan)):.1f} s"
                  + (f" (resumed with {meta['from_checkpoint']} runs from its checkpoint)"
                     if meta.get("from_checkpoint") else ""),
                  f"- Conditions: {_conditions_text(name, study)}",
                  "- Files: " + ", ".join(files)]
        if name in SIMULATION_STUDY_NAMES:
            lines.append(f"- Grid: **{grid.name}** — {grid.describe()}")
        lines += [f"- Note: {note}" for note in meta.get("notes", [])]
        lines.append("")
        compared = _compared(name, study)
        if compared:
            lines += ["| case | metric | paper [m] | hitchtrack [m] | difference [m] | agrees |",
                      "|---|---|---|---|---|---|"]
            missed = []
            for number, value, ok in compared:
                difference = "–" if value is None else f"{value - number.value:+.3f}"
                lines.append(f"| {number.case} | {number.label} | {number.value:.2f} | "
                             f"{_num(value)} | {difference} | {'yes' if ok else '**no**'} |")
                totals["numbers"] += 1
                totals["agree"] += ok
                if not ok:
                    missed.append(f"{number.case} {number.label} {_num(value)} vs "
                                  f"{number.value:.2f}")
            lines += ["", f"{sum(ok for *_, ok in compared)} of {len(compared)} numbers agree "
                      f"(within {paper.ABSOLUTE_TOLERANCE:g} m or "
                      f"{paper.RELATIVE_TOLERANCE:.0%} of the paper's value).", ""]
            if missed:
                disagreements.append(f"**{name}** numbers ({len(missed)} of {len(compared)} "
                                     "outside the tolerance): " + "; ".join(missed))
        if name == "horizon":
            lines += [*_horizon_table(study), ""]
        elif name == "speed":
            lines += [*_speed_table(study), ""]
        elif name == "offsets":
            lines += [*_offsets_table(study), ""]
        elif name in (ROBUSTNESS_STUDY, SIDE_SHIFT_STUDY):
            lines += [*_robustness_targets(study), ""]
        elif name == TRADEOFF_STUDY:
            lines += [*_tradeoff_knees(study), ""]
        checks = paper.check_claims(name, study)
        if checks:
            lines += ["Claims of the paper:", ""]
            for claim, check in checks:
                lines.append(f"- {_MARK[check.holds]} {claim.text} — {check.measured} "
                             f"(paper: {claim.source})")
                totals["claims"] += 1
                totals["hold"] += check.holds is True
                totals["undecided"] += check.holds is None
                if check.holds is not True:
                    verdict = "does not hold" if check.holds is False else "cannot be checked"
                    disagreements.append(f"**{name}** claim {verdict}: {claim.text} — "
                                         f"{check.measured}")
            lines.append("")
        sections.append("\n".join(lines))
        totals["seconds"] += float(meta.get("seconds", 0.0))
        totals["runs"] += int(meta.get("runs", 0))
    header = ["# hitchtrack reproduce: the paper's studies next to the paper's numbers", ""]
    if grid.name == "quick":
        header += ["> **Quick run** (`--quick`): the simulation studies ran on coarse grids "
                   "and a few paths, not the paper's protocol. Their numbers are a first "
                   "look, not the reproduction.", ""]
    header += [
        f"Simulation grid: **{grid.name}** — {grid.describe()}.",
        "Experiment studies: parameter set `field` (the paper's experimental Tables).",
        "",
        "## Summary",
        "",
        f"- Numbers: {totals['agree']} of {totals['numbers']} of the paper's numbers agree "
        f"with hitchtrack's (within {paper.ABSOLUTE_TOLERANCE:g} m or "
        f"{paper.RELATIVE_TOLERANCE:.0%}).",
        f"- Claims: {totals['hold']} of {totals['claims']} hold"
        + (f", {totals['undecided']} cannot be checked" if totals["undecided"] else "") + ".",
        *_why(data),
        f"- Studies: {len(data)} of {len(REPRODUCED_STUDIES)} finished, {totals['runs']} runs, "
        f"{totals['seconds']:.1f} s of wall time in total (sum over the studies).",
        "",
    ]
    if disagreements:
        header += ["Disagreements:", "", *(f"- {item}" for item in disagreements), ""]
    else:
        header += ["No disagreement.", ""]
    return "\n".join(header + sections).rstrip() + "\n"
