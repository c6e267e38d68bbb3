"""``hitchtrack compare --study NAME``: the studies' commands (parse, call, write).

Called by :mod:`hitchtrack.cli`; every default lives in the library.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

from hitchtrack.cli_common import (
    _done,
    _paths_from,
    _plot,
    _progress,
    _robots_title,
    _workers,
    _write_results,
)

__all__: list[str] = []


def _study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.studies.experiment_studies import STUDIES
    from hitchtrack.experiments.studies.simulation_studies import SIMULATION_STUDIES

    if (options.robot or options.model) and options.study not in {*STUDIES,
                                                                   *SIMULATION_STUDIES}:
        raise ValueError(f"--robot and --model apply to compare and to --study "
                         f"{', '.join([*STUDIES, *SIMULATION_STUDIES])}, not to --study "
                         f"{options.study}")
    if options.robots is not None and options.study != "robustness":
        raise ValueError("--robots applies to --study robustness only")
    if options.study in SIMULATION_STUDIES:
        return _simulation_study(options)
    started = time.perf_counter()
    title: str | None = None
    fixed = {"faults": "docs/runtime.md", "paper-robot": "docs/studies.md",
             "robustness": "docs/studies.md", "side-shift": "docs/side_shift.md",
             "tradeoff": "docs/studies.md"}
    for flag in ("observer", "terrain", "params", "gnss_noise"):
        if options.study in fixed and getattr(options, flag, None):
            raise ValueError(f"--{flag.replace('_', '-')} does not apply to --study "
                             f"{options.study} (its conditions are fixed: "
                             f"{fixed[options.study]})")
    if options.study == "faults":
        from hitchtrack.experiments.studies.faults import format_fault_table, run_fault_study

        study: Any = run_fault_study(seed=options.seed, workers=_workers(options),
                                     progress=_progress(options))
        table, figure, rows = format_fault_table(study), "plot_fault_study", study.rows
    elif options.study == "paper-robot":
        from hitchtrack.experiments.studies.paper_robot import run_paper_robot_search
        from hitchtrack.reports.paper_robot import format_paper_robot_table

        os.makedirs(options.out, exist_ok=True)
        study = run_paper_robot_search(
            quick=options.quick, seed=options.seed, workers=_workers(options),
            progress=_progress(options),
            checkpoint=os.path.join(options.out, "study_paper-robot_checkpoint.jsonl"))
        table, figure, rows = (format_paper_robot_table(study),
                               "paper_robot.plot_paper_robot_study", study.rows)
        title = "paper-robot search: FL, validation path, damp grass, observer, field gains"
    elif options.study == "side-shift":
        from hitchtrack.experiments.studies.side_shift_study import (
            format_side_shift_table,
            run_side_shift_study,
        )

        study = run_side_shift_study(quick=options.quick)
        table, figure, rows = (format_side_shift_table(study), "plot_side_shift_study",
                               study.rows)
    elif options.study == "limit":
        from hitchtrack.experiments.studies.limit_study import format_limit_table, run_limit_study

        os.makedirs(options.out, exist_ok=True)
        study = run_limit_study(quick=options.quick, workers=_workers(options),
                                progress=_progress(options),
                                checkpoint=os.path.join(options.out,
                                                        "study_limit_checkpoint.jsonl"))
        table, figure, rows = format_limit_table(study), "plot_limit_study", study.rows
        title = "limit study: worst transition peak, validation path, 1 m/s"
    elif options.study == "robustness":
        from hitchtrack.experiments.studies.robustness import (
            format_robustness_table,
            run_robustness_study,
        )

        os.makedirs(options.out, exist_ok=True)
        study = run_robustness_study(
            robots=options.robots, seed=options.seed, quick=options.quick,
            workers=_workers(options), progress=_progress(options),
            checkpoint=os.path.join(options.out, "study_robustness_checkpoint.jsonl"))
        table, figure, rows = format_robustness_table(study), "plot_robustness_study", study.runs
        title = table.splitlines()[0]
    elif options.study == "tradeoff":
        from hitchtrack.experiments.studies.tradeoff import (
            format_tradeoff_table,
            run_tradeoff_study,
        )

        os.makedirs(options.out, exist_ok=True)
        study = run_tradeoff_study(
            quick=options.quick, workers=_workers(options), progress=_progress(options),
            checkpoint=os.path.join(options.out, "study_tradeoff_checkpoint.jsonl"))
        table, figure, rows = format_tradeoff_table(study), "plot_tradeoff_study", study.runs
        title = "tradeoff study: accuracy against effort, Pareto fronts and knees"
    else:
        from hitchtrack.experiments.studies.experiment_studies import run_study
        from hitchtrack.reports.results import format_study_table
        from hitchtrack.robots import load_robots

        robot, model = (load_robots(options.robot, options.model)
                        if options.robot or options.model else (None, None))
        study = run_study(options.study, observer=options.observer,
                          terrain_name=options.terrain, parameter_set=options.params or "field",
                          gnss_noise=options.gnss_noise, seed=options.seed,
                          workers=_workers(options), progress=_progress(options),
                          robot=robot, model=model)
        first, _, rest = format_study_table(study).partition("\n")
        table, figure, rows = (f"{first}{_robots_title(options)}\n{rest}", "plot_comparison",
                               study.records)
    written = _write_results(
        options, table, f"study_{options.study}",
        lambda: _plot(figure)(study, title=title or table.splitlines()[0]), study.to_json,
        always_json=options.study in ("faults", "paper-robot", "robustness", "side-shift",
                                      "tradeoff"))
    _done(len(rows), {"limit": "rows", "paper-robot": "variants"}.get(options.study, "runs"),
          started, written)
    return 0


def _simulation_study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.running.sweep import parse_range
    from hitchtrack.experiments.studies import simulation_studies as studies
    from hitchtrack.reports import sweeps as tables

    def grid_range(text: str | None) -> Any:
        return None if text is None else parse_range(text)

    grid = studies.study_grid(quick=options.quick, horizons=grid_range(options.horizons),
                              horizon_step=options.horizon_step,
                              speeds=grid_range(options.speeds),
                              offsets=grid_range(options.offsets), offsets_speed=options.speed)
    from hitchtrack.robots import load_robots

    plant, model = load_robots(options.robot, options.model)
    conditions = studies.SimulationConditions(
        **{key: value for key, value in (("terrain", options.terrain),
                                         ("observer", options.observer)) if value},
        gnss_noise=tuple(options.gnss_noise) if options.gnss_noise else None, seed=options.seed,
        robot=plant, model=model)
    started = time.perf_counter()
    run = studies.run_simulation_study(
        options.study, options.out, grid=grid, conditions=conditions, mounts=options.mounts,
        training_paths=(_paths_from(options, options.training_paths)
                        if options.training_paths else None),
        paths=_paths_from(options, options.paths) if options.paths else None,
        wide_horizons=grid_range(options.wide_horizons), horizon=options.horizon,
        coarse_step=options.coarse_step, full_horizon_search=options.full_horizon_search,
        horizons_from=options.horizons_from,
        baselines=() if options.no_baselines else studies.BASELINES, engine=options.engine,
        workers=_workers(options), scheduler=options.scheduler,
        checkpoint=options.checkpoint, progress=_progress(options))
    table = getattr(tables, f"format_{run.name}_table")(run.result)
    written = _write_results(options, table, f"study_{run.name}",
                             lambda: _plot(f"sweeps.plot_{run.name}_study")(run.result),
                             run.result.to_json)
    _done(run.runs, "runs", started, written,
          f" (checkpoint {run.checkpoint}, s_h cache {run.cache})")
    return 0
