"""The ``hitchtrack [compare|simulate|tune|sweep|paths|check|bound|evaluate|reproduce] …`` command.

It parses arguments and calls the library.

``hitchtrack`` alone runs ``hitchtrack compare`` on the embedded validation path.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from collections.abc import Sequence
from typing import Any

__all__ = ["build_parser", "main"]

DEFAULT_OUT = "hitchtrack-out"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hitchtrack`` command."""
    from hitchtrack import __version__
    from hitchtrack.controllers.parameter_sets import PARAMETER_SETS
    from hitchtrack.controllers.registry import CONTROLLERS
    from hitchtrack.experiments.compare import MOUNT_NAMES
    from hitchtrack.experiments.equal_tuning import (
        CLOSED_FORM_EXTENSIONS,
        MAX_EXTENSIONS,
        TUNED_CONTROLLERS,
        TUNING_CONDITIONS,
    )
    from hitchtrack.experiments.runs import ENGINES
    from hitchtrack.experiments.simulation_studies import SIMULATION_STUDIES
    from hitchtrack.experiments.studies import STUDIES
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS

    parser = argparse.ArgumentParser(
        prog="hitchtrack",
        description="Keep an agricultural robot's implement on the path: run the paper's "
        "controllers in simulation. Without a sub-command, runs 'compare'.",
    )
    parser.add_argument("--version", action="version", version=f"hitchtrack {__version__}")
    commands = parser.add_subparsers(dest="command")

    compare = commands.add_parser(
        "compare",
        help="backstepping vs predictive for the FL/FR/RL/RR mounts on the validation path",
        description="Run backstepping and the predictive law for the four mounts (I_s = ±2 m, "
        "I_y = ±0.5 m) on the embedded L1-C1-L2-C2-C3-L3 path; print the paper's table, write "
        "it and a figure to --out.",
    )
    compare.add_argument("--out", default=DEFAULT_OUT,
                         help=f"output folder for the table and figure (default: {DEFAULT_OUT})")
    compare.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    compare.add_argument("--speed", type=float, default=1.0, help="forward speed [m/s]")
    compare.add_argument("--mounts", nargs="+", choices=MOUNT_NAMES, default=list(MOUNT_NAMES),
                         help="mounts to run (default: all four)")
    compare.add_argument("--no-figure", action="store_true", help="skip the figure")
    compare.add_argument("--quiet", action="store_true", help="no progress bar")
    compare.add_argument(
        "--study", choices=sorted({*STUDIES, *SIMULATION_STUDIES, "limit", "faults"}),
        help="run one of the paper's studies instead: " + "; ".join(
            f"{name}: {spec.description}" for name, spec in STUDIES.items()) + "; " + "; ".join(
            f"{name}: {text}" for name, text in SIMULATION_STUDIES.items())
        + "; limit: the preview controller, the predictive law, the lag-aware MPC, "
        "backstepping and Stanley beside the optimal-control limit (validation and evaluation "
        "paths, four mounts; --quick: 3 evaluation paths); faults: the tracker and its supervisor "
        "through GNSS and steering-sensor faults on the validation and field paths")
    compare.add_argument("--observer", choices=SIDESLIP_SOURCES,
                         help="with --study: sideslip source of the cases that use one "
                         "(default: observer)")
    compare.add_argument("--terrain", choices=sorted(TERRAINS),
                         help="with --study: terrain preset (default: the study's)")
    compare.add_argument("--params", choices=PARAMETER_SETS, default=None,
                         help="controller parameters: the paper's simulation gains with the "
                         "grid-searched s_h (simulation, the default without --study), its "
                         "experimental Tables (field, the default with --study), or every "
                         "method tuned by 'hitchtrack tune' (tuned)")
    compare.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                         help="GNSS noise, position std [m] and heading std [rad] (RTK: 0.02 "
                         "0.0035); perfect sensing by default")
    compare.add_argument("--seed", type=int, default=0,
                         help="seed of the noise (and, with --study, of the soil forces)")
    compare.add_argument("--workers", type=int, default=None,
                         help="worker processes for --study (default: all CPUs)")
    _add_simulation_study_arguments(compare)

    simulate = commands.add_parser(
        "simulate",
        help="run one controller with one implement",
        description="Simulate one controller with one implement point on the validation path "
        "or on the path of --path (a CSV, GeoJSON or KML file, or an AB-line spec).",
    )
    simulate.add_argument("--controller", required=True, choices=sorted(CONTROLLERS))
    _add_implement_options(simulate)
    simulate.add_argument("--speed", type=float, default=1.0,
                          help="forward speed [m/s], 0.1 to 10 (default: 1)")
    _add_path_option(simulate, "--path", nargs=None, metavar="FILE_OR_SPEC",
                     help="reference path: a path file (CSV with header 'x,y' [m] or "
                     "'lat,lon' [deg], GeoJSON, KML), a guidance-line spec such as "
                     "'ab:LAT,LON;LAT,LON' or a set of one path (docs/geo.md)")
    simulate.add_argument("--horizon", type=float, metavar="S_H",
                          help="prediction horizon s_h of the predictive law [m]")
    simulate.add_argument("--params", choices=PARAMETER_SETS, default="simulation",
                          help="controller parameters: the paper's simulation gains (default), "
                          "its experimental Tables (field), or the shipped tuned presets "
                          "(tuned; named mounts only)")
    _add_condition_options(simulate, tool_help="soil-engaging tool in the ground (default: none)",
                           observer="none",
                           observer_help="sideslip source given to the controller (default: "
                           "none)")
    simulate.add_argument("--seed", type=int, default=0, help="seed of the noise and the soil")
    simulate.add_argument("--json", metavar="FILE", help="write the result row as JSON")
    simulate.add_argument("--plot", metavar="FILE", help="write a figure of the run")
    simulate.add_argument("--quiet", action="store_true",
                          help="no progress bar (shown on a terminal otherwise)")
    simulate.add_argument("--fault", action="append", metavar="NAME[:KEY=VALUE,...]",
                          help="run the controller behind the pose-in tracker and its "
                          "supervisor, with this sensor fault (repeatable): dropout, outliers, "
                          "rate, latency, heading-bias, stuck-steering, e.g. "
                          "dropout:start=30,duration=2 or latency:delay=0.2 (docs/runtime.md)")

    tune = commands.add_parser(
        "tune",
        help="grid-search every controller's gains on the training paths",
        description="Tune each controller for each mount by grid search on the five training "
        "paths (not the validation path), minimising the pooled RMSE of the implement error; "
        "print the winners, write a table, a figure and the presets JSON to --out. Finished "
        "runs go to a checkpoint, so an interrupted tuning resumes where it stopped.",
    )
    tune.add_argument("--controllers", nargs="+", choices=TUNED_CONTROLLERS,
                      default=list(TUNED_CONTROLLERS), help="controllers to tune (default: all)")
    tune.add_argument("--mounts", nargs="+", type=str.upper, choices=MOUNT_NAMES,
                      default=list(MOUNT_NAMES), help="mounts to tune for (default: all four)")
    tune.add_argument("--terrain", choices=sorted(TERRAINS),
                      default=TUNING_CONDITIONS["terrain"],
                      help=f"ground preset (default: {TUNING_CONDITIONS['terrain']})")
    tune.add_argument("--observer", choices=SIDESLIP_SOURCES,
                      default=TUNING_CONDITIONS["sideslip"],
                      help=f"sideslip source (default: {TUNING_CONDITIONS['sideslip']})")
    tune.add_argument("--speed", type=float, default=TUNING_CONDITIONS["speed"],
                      help="forward speed [m/s]")
    tune.add_argument("--max-extensions", type=int, default=MAX_EXTENSIONS,
                      help="widen a grid whose winner is on an edge at most this many times "
                      f"(MPC, pure pursuit, Stanley; default: {MAX_EXTENSIONS}; 0: never)")
    tune.add_argument("--closed-form-extensions", type=int, default=CLOSED_FORM_EXTENSIONS,
                      help="the same limit for the closed-form laws (predictive, backstepping, "
                      f"lateral servoing; default: {CLOSED_FORM_EXTENSIONS})")
    tune.add_argument("--out", default=DEFAULT_OUT,
                      help=f"output folder (default: {DEFAULT_OUT})")
    tune.add_argument("--checkpoint", metavar="FILE",
                      help="JSON-lines checkpoint (default: OUT/tune_checkpoint.jsonl)")
    tune.add_argument("--write-presets", metavar="FILE",
                      help="also write the presets JSON to FILE (the shipped file is "
                      "src/hitchtrack/data/tuned_presets.json)")
    tune.add_argument("--engine", choices=ENGINES, default="auto",
                      help="simulation engine (default: auto: batch for the closed-form laws, "
                      "scalar for the others)")
    tune.add_argument("--workers", type=int, default=None,
                      help="worker processes (default: all CPUs)")
    tune.add_argument("--scheduler", metavar="ADDRESS",
                      help="address of a Dask scheduler to run on (needs the dist extra)")
    tune.add_argument("--no-figure", action="store_true", help="skip the figure")
    tune.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_paths_parser(commands)
    _add_sweep_parser(commands)
    _add_check_parser(commands)
    _add_reproduce_parser(commands)
    _add_bound_parser(commands)
    _add_evaluate_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hitchtrack`` console script; returns the exit status."""
    parser = build_parser()
    arguments = _protect_negative_ranges(list(sys.argv[1:] if argv is None else argv))
    if not arguments or (arguments[0].startswith("-") and arguments[0] not in (
        "-h", "--help", "--version"
    )):
        arguments = ["compare", *arguments]
    options = parser.parse_args(arguments)
    handlers = {"simulate": _simulate, "tune": _tune, "paths": _paths, "sweep": _sweep,
                "reproduce": _reproduce, "check": _check, "bound": _bound,
                "evaluate": _evaluate}
    try:
        return handlers.get(options.command, _compare)(options)
    except (ValueError, TypeError, OSError, ImportError) as error:
        print(f"hitchtrack: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hitchtrack: interrupted", file=sys.stderr)
        return 130


def _protect_negative_ranges(arguments: list[str]) -> list[str]:
    """Let argparse read ranges that start with a minus (``-3:3:0.25``) as values."""
    return [f" {item}" if re.match(r"^-\.?\d[\d.]*:", item) else item for item in arguments]


# ---- options shared by several sub-commands, and how they are read --------------------------


def _add_implement_options(parser: argparse.ArgumentParser, *, required: bool = True) -> None:
    """Add the ``--mount M`` | ``--implement I_S I_Y`` choice of the implement point."""
    from hitchtrack.experiments.compare import MOUNT_NAMES

    where = parser.add_mutually_exclusive_group(required=required)
    where.add_argument("--mount", type=str.upper, choices=MOUNT_NAMES,
                       help="one of the paper's mounts")
    where.add_argument("--implement", nargs=2, type=float, metavar=("I_S", "I_Y"),
                       help="implement point [m]: forward (+ front), left (+ left)")


def _add_condition_options(parser: argparse.ArgumentParser, *, tool_help: str, observer: str,
                           observer_help: str) -> None:
    """Add the run conditions ``--terrain``, ``--tool``, ``--observer`` and ``--gnss-noise``."""
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS, TOOLS

    parser.add_argument("--terrain", choices=sorted(TERRAINS), default="wet-soil",
                        help="ground preset (default: wet-soil, the paper's simulations)")
    parser.add_argument("--tool", choices=sorted(TOOLS), default="none", help=tool_help)
    parser.add_argument("--observer", choices=SIDESLIP_SOURCES, default=observer,
                        help=observer_help)
    parser.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                        help="GNSS noise: position std [m] and heading std [rad]")


def _implement_from(options: argparse.Namespace) -> Any:
    """The implement point of ``--mount`` or ``--implement`` (an ImplementPoint)."""
    from hitchtrack.params import ImplementPoint, mount

    if options.mount:
        return mount(options.mount)
    if options.implement:
        return ImplementPoint(*options.implement)
    raise ValueError(f"{options.command} needs the implement: --mount M or --implement I_S I_Y")


def _add_path_option(container: argparse.ArgumentParser | argparse._ArgumentGroup,
                     flag: str, *, metavar: str, help: str, nargs: str | None = "+",
                     dest: str | None = None, default: list[str] | None = None,
                     required: bool = False, allow_crossings: bool = True) -> None:
    """Add a path option (set names, path files, specs) and ``--allow-crossings``.

    ``allow_crossings=False`` leaves ``--allow-crossings`` out, for all but one path option of
    a parser.
    """
    container.add_argument(flag, nargs=nargs, dest=dest, default=default, required=required,
                           metavar=metavar, help=help)
    if allow_crossings:
        container.add_argument("--allow-crossings", action="store_true",
                               help="accept path files whose path crosses itself at a point (a "
                               "loop, a circle driven more than once round); overlaps stay "
                               "errors (docs/geo.md)")


def _paths_from(options: argparse.Namespace, items: Sequence[str]) -> dict[str, Any]:
    """The named paths of path-option items (:func:`hitchtrack.io.paths.resolve_paths`)."""
    from hitchtrack.io.paths import resolve_paths

    return resolve_paths(list(items), allow_crossings=options.allow_crossings)


def _progress(options: argparse.Namespace) -> bool:
    """Whether to show progress bars: not with ``--quiet``, and only on a terminal."""
    return not options.quiet and sys.stderr.isatty()


def _workers(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.parallel import default_workers

    if options.workers is not None and options.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {options.workers}")
    return options.workers or default_workers()


def _plot(name: str) -> Any:
    """The figure function ``hitchtrack.plots.<name>``, imported on use (matplotlib).

    ``name`` is e.g. ``"plot_run"`` or ``"sweeps.plot_speed_study"``.
    """
    import importlib

    module, _, function = f"hitchtrack.plots.{name}".rpartition(".")
    return getattr(importlib.import_module(module), function)


def _write_table(table: str, file: str) -> str:
    """Write a text table and a final newline to ``file``; return ``file``."""
    with open(file, "w", encoding="utf-8") as stream:
        stream.write(table + "\n")
    return file


def _write_results(options: argparse.Namespace, table: str, name: str, figure: Any,
                   document: Any, *, figure_file: str | None = None,
                   always_json: bool = False) -> list[str]:
    """Print a command's table; write it, its figure and its JSON to ``--out``.

    The table goes to ``OUT/<name>_table.txt``; the figure ``figure()`` to ``figure_file``
    (default ``OUT/<name>.png``) unless ``--no-figure``; the JSON ``document()`` to ``--json``
    (with ``always_json``, by default to ``OUT/<name>.json``). Returns the files written, in
    that order.
    """
    from hitchtrack.io.results import write_json_atomic

    print(table)
    os.makedirs(options.out, exist_ok=True)
    stem = os.path.join(options.out, name)
    written = [_write_table(table, stem + "_table.txt")]
    if not options.no_figure:
        figure_file = figure_file or stem + ".png"
        figure().save(figure_file)
        written.append(figure_file)
    json_file = options.json or (stem + ".json" if always_json else None)
    if json_file:
        write_json_atomic(document(), json_file)
        written.append(json_file)
    return written


def _fault_study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.faults import format_fault_table, run_fault_study
    from hitchtrack.experiments.parallel import default_workers

    for flag in ("observer", "terrain", "params", "gnss_noise"):
        if getattr(options, flag, None):
            raise ValueError(f"--{flag.replace('_', '-')} does not apply to --study faults "
                             "(its conditions are fixed: docs/runtime.md)")
    started = time.perf_counter()
    study = run_fault_study(seed=options.seed, workers=options.workers or default_workers(),
                            progress=_progress(options))
    elapsed = time.perf_counter() - started
    table = format_fault_table(study)
    written = _write_results(
        options, table, "study_faults",
        lambda: _plot("plot_fault_study")(study, title=table.splitlines()[0]), study.to_json,
        always_json=True)
    print(f"\n{len(study.rows)} runs in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.simulation_studies import SIMULATION_STUDIES

    if options.study == "faults":
        return _fault_study(options)
    if options.study in SIMULATION_STUDIES:
        return _simulation_study(options)
    if options.study == "limit":
        return _limit_study(options)
    from hitchtrack.experiments.parallel import default_workers
    from hitchtrack.experiments.studies import run_study
    from hitchtrack.io.results import format_study_table

    started = time.perf_counter()
    study = run_study(options.study, observer=options.observer, terrain_name=options.terrain,
                      parameter_set=options.params or "field", gnss_noise=options.gnss_noise,
                      seed=options.seed,
                      workers=options.workers or default_workers(),
                      progress=_progress(options))
    elapsed = time.perf_counter() - started
    table = format_study_table(study)
    written = _write_results(
        options, table, f"study_{options.study}",
        lambda: _plot("plot_comparison")(study, title=table.splitlines()[0]), study.to_json)
    print(f"\n{len(study.records)} runs in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _limit_study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.limit_study import format_limit_table, run_limit_study
    from hitchtrack.experiments.parallel import default_workers

    started = time.perf_counter()
    os.makedirs(options.out, exist_ok=True)
    stem = os.path.join(options.out, "study_limit")
    study = run_limit_study(quick=options.quick, workers=options.workers or default_workers(),
                            progress=_progress(options),
                            checkpoint=stem + "_checkpoint.jsonl")
    elapsed = time.perf_counter() - started
    table = format_limit_table(study)
    written = _write_results(options, table, "study_limit", lambda: _plot("plot_limit_study")(
        study, title="limit study: worst transition peak, validation path, 1 m/s"), study.to_json)
    print(f"\n{len(study.rows)} rows in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _compare(options: argparse.Namespace) -> int:
    if options.study:
        return _study(options)
    for flag in ("observer", "terrain"):
        if getattr(options, flag):
            raise ValueError(f"--{flag} applies to --study runs only")
    from hitchtrack.experiments.compare import compare
    from hitchtrack.io.results import format_comparison_table
    from hitchtrack.simulation import PoseSensor

    parameter_set = options.params or "simulation"
    sensing: dict[str, object] = {"seed": options.seed}
    if options.gnss_noise:
        sensing["sensor"] = PoseSensor(*options.gnss_noise)
    started = time.perf_counter()
    comparison = compare(mounts=options.mounts, speed=options.speed, parameter_set=parameter_set,
                         scenario_options=sensing,
                         progress=_progress(options))
    elapsed = time.perf_counter() - started
    pose = "perfect pose"
    if options.gnss_noise:
        position_std, heading_std = options.gnss_noise
        pose = f"GNSS noise {position_std:g} m / {heading_std:g} rad, seed {options.seed}"
    title = (f"hitchtrack compare: validation path ({comparison.path.length:.1f} m), "
             f"{options.speed:g} m/s, wet soil (C = 7500 N/rad per axle), no sideslip observer, "
             f"parameters: {parameter_set}, {pose}")
    table = format_comparison_table(comparison, title=title)
    written = _write_results(
        options, table, "compare", lambda: _plot("plot_comparison")(comparison, title=title),
        lambda: {"parameter_set": parameter_set,
                 "gnss_noise": list(options.gnss_noise) if options.gnss_noise else None,
                 "seed": options.seed, **comparison.to_json()})
    print(f"\n{len(comparison.records)} runs in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _simulate(options: argparse.Namespace) -> int:
    from dataclasses import replace

    from hitchtrack.controllers.parameter_sets import parameter_set_params
    from hitchtrack.experiments.compare import run_case
    from hitchtrack.io.paths import resolve_path
    from hitchtrack.observers import make_sideslip
    from hitchtrack.params import terrain, tool
    from hitchtrack.paths import validation_path
    from hitchtrack.simulation import PoseSensor

    implement = _implement_from(options)
    path = (resolve_path(options.path, allow_crossings=options.allow_crossings) if options.path
            else validation_path())
    # Without --horizon the simulation set's predictive law takes s_h*(v, I_s) fitted to the
    # horizon study (hitchtrack.experiments.horizon_fit).
    from hitchtrack.experiments.horizon_fit import with_fitted_horizon

    params = parameter_set_params(options.controller, implement, options.params)
    if options.horizon is None and options.params == "simulation":
        params = with_fitted_horizon(params, options.speed, implement.forward)
    if options.horizon is not None:
        if not hasattr(params, "horizon_length"):
            raise ValueError(f"--horizon applies to the predictive law, not {options.controller}")
        params = replace(params, horizon_length=options.horizon)
    scenario_options = {"terrain": terrain(options.terrain), "tool": tool(options.tool),
                        "seed": options.seed}
    if options.gnss_noise:
        scenario_options["sensor"] = PoseSensor(*options.gnss_noise)
    if options.fault:
        return _simulate_with_faults(options, path, implement, params, scenario_options)
    record, result = run_case(path, options.controller, implement, speed=options.speed,
                              params=params, sideslip=make_sideslip(options.observer),
                              scenario_options=scenario_options,
                              progress=_progress(options))
    summary = record.summary
    print(f"{options.controller} with implement {implement.label()} at {options.speed:g} m/s: "
          f"{result.status} in {result.wall_seconds:.2f} s")
    print(f"  median {summary.median:.3f} m, IQR {summary.iqr:.3f} m, RMSE {summary.rmse:.3f} m, "
          f"max {summary.max:.3f} m")
    if summary.transition_max:
        print("  t.p. max: " + ", ".join(f"{value:.3f}" for value in summary.transition_max)
              + " m")
    return _write_run(options, path, record, result)


def _write_run(options: argparse.Namespace, path: Any, record: Any, result: Any) -> int:
    """Write the run's row to ``--json`` and its figure to ``--plot`` (simulate); return 0."""
    from hitchtrack.io.results import write_json_atomic

    if options.json:
        write_json_atomic({"runs": [record.to_json_row()]}, options.json)
        print(f"  wrote {options.json}")
    if options.plot:
        _plot("plot_run")(path, record, result).save(options.plot)
        print(f"  wrote {options.plot}")
    return 0


def _simulate_with_faults(options: argparse.Namespace, path: Any, implement: Any, params: Any,
                          scenario_options: dict[str, Any]) -> int:
    from collections import Counter

    from hitchtrack.experiments.faults import run_tracked_case
    from hitchtrack.simulation import parse_fault

    faults = [parse_fault(text) for text in options.fault]
    record, run = run_tracked_case(path, options.controller, implement, faults,
                                   speed=options.speed, params=params, sideslip=options.observer,
                                   scenario_options=scenario_options,
                                   progress=_progress(options))
    summary = record.summary
    print(f"{options.controller} behind the tracker with implement {implement.label()} at "
          f"{options.speed:g} m/s, faults: " + "; ".join(fault.label() for fault in faults))
    print(f"  {run.result.status} in {run.result.wall_seconds:.2f} s; median {summary.median:.3f}"
          f" m, IQR {summary.iqr:.3f} m, RMSE {summary.rmse:.3f} m, max {summary.max:.3f} m")
    stop = (f"stop requested at {run.stop_time:.1f} s ({run.stop_reason})" if run.stop_reason
            else "no stop requested")
    reasons = Counter(reason for reason in run.tracker.reason.tolist() if reason)
    print(f"  {stop}; ticks: " + ", ".join(
        f"{status} {int((run.tracker.status == status).sum())}"
        for status in ("ok", "degraded", "stop")) + (
        "; reasons: " + ", ".join(f"{name} {count}" for name, count in reasons.most_common())
        if reasons else "") + f"; NaN commands: {run.non_finite_commands}")
    return _write_run(options, path, record, run.result)


def _tune(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.equal_tuning import tune_controllers
    from hitchtrack.io.results import format_tuning_table, write_json_atomic

    workers = _workers(options)
    os.makedirs(options.out, exist_ok=True)
    checkpoint = options.checkpoint or os.path.join(options.out, "tune_checkpoint.jsonl")
    started = time.perf_counter()
    run = tune_controllers(mounts=options.mounts, controllers=options.controllers,
                           terrain_name=options.terrain, sideslip=options.observer,
                           speed=options.speed, max_extensions=options.max_extensions,
                           closed_form_extensions=options.closed_form_extensions,
                           engine=options.engine, scheduler=options.scheduler,
                           workers=workers, progress=_progress(options),
                           checkpoint=checkpoint)
    elapsed = time.perf_counter() - started
    table = format_tuning_table(run)
    print(table)
    table_file = _write_table(table, os.path.join(options.out, "tune_table.txt"))
    presets_file = os.path.join(options.out, "tuned_presets.json")
    write_json_atomic(run.to_json(), presets_file)
    written = [table_file, presets_file]
    if options.write_presets:
        write_json_atomic(run.to_json(), options.write_presets)
        written.append(options.write_presets)
    if not options.no_figure:
        figure_file = os.path.join(options.out, "tune.png")
        _plot("plot_tuning")(run).save(figure_file)
        written.append(figure_file)
    runs = sum(len(search.candidates) * len(search.per_path_rmse) for search in run.searches)
    print(f"\n{runs} runs in {elapsed:.1f} s (checkpoint {checkpoint}); wrote "
          + ", ".join(written))
    return 0


# ---- hitchtrack paths: describe a path set (parser and handler kept together) ----------------


def _add_paths_parser(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from hitchtrack.paths import PATH_SETS

    paths = commands.add_parser(
        "paths",
        help="list a set of reference paths (lengths, radii, transitions), plot them",
        description="Print a table of a path set (name, length, smallest radius, number of "
        "curvature transitions); optionally write a figure of the paths and a JSON "
        "description. Sets: " + ", ".join(PATH_SETS) + "; path files (CSV 'x,y' or "
        "'lat,lon', GeoJSON, KML) and guidance-line specs ('ab:LAT,LON;LAT,LON;rows=4;"
        "spacing=6', docs/geo.md) may be given as well.",
    )
    _add_path_option(paths, "--set", dest="items", default=["evaluation"],
                     metavar="SET_FILE_OR_SPEC",
                     help=f"path sets ({', '.join(PATH_SETS)}), path files and/or specs "
                     "(default: evaluation)")
    paths.add_argument("--geojson", metavar="FILE",
                       help="write the paths as GeoJSON LineStrings (WGS84 lon, lat)")
    paths.add_argument("--origin", nargs=2, type=float, metavar=("LAT", "LON"),
                       help="WGS84 origin [deg] of metric paths for --geojson (paths read "
                       "from lat/lon files keep their own frame)")
    paths.add_argument("--plot", metavar="FILE", help="write a figure of the paths")
    paths.add_argument("--json", metavar="FILE",
                       help='write {"paths": [{"name", "length", "min_radius", '
                       '"transitions"}, ...]}')


def _paths(options: argparse.Namespace) -> int:
    from hitchtrack.io.paths import format_path_table, path_set_json
    from hitchtrack.io.results import write_json_atomic

    paths = _paths_from(options, options.items)
    total = sum(path.length for path in paths.values())
    title = f"{' + '.join(options.items)}: {len(paths)} paths, {total:.1f} m"
    print(format_path_table(paths, title=title))
    written = []
    if options.plot:
        _plot("plot_path_set")(paths, title=title).save(options.plot)
        written.append(options.plot)
    if options.json:
        write_json_atomic(path_set_json(paths), options.json)
        written.append(options.json)
    if options.geojson:
        from hitchtrack.geodesy import LocalFrame
        from hitchtrack.io.geojson import write_path_geojson

        origin = LocalFrame(*options.origin) if options.origin else None
        metric = [name for name, path in paths.items() if path.frame is None]
        if metric and origin is None:
            raise ValueError(f"--geojson: {len(metric)} path(s) ({metric[0]!r} …) are metric "
                             "x, y without a geodetic frame; give --origin LAT LON")
        write_path_geojson({name: path if path.frame or origin is None else
                            path.with_frame(origin) for name, path in paths.items()},
                           options.geojson)
        written.append(options.geojson)
    if written:
        print("\nwrote " + ", ".join(written))
    return 0


# --------------------------------------------------------------------------- hitchtrack check


def _add_check_parser(commands: argparse._SubParsersAction) -> None:
    from hitchtrack.experiments.feasibility import DEFAULT_MAX_STEERING_RATE

    check = commands.add_parser(
        "check",
        help="before driving: where the implement cannot follow a path, and how far off it is",
        description="Integrate the robot path that holds the implement on the reference path "
        "and list the stretches where it cannot (H5, no forward robot motion, steering angle "
        "or rate saturation), with their abscissae and the implement error the preview "
        "controller makes there in the kinematic plant. Exit status 1 when a stretch is found.",
    )
    _add_path_option(check, "--path", required=True, metavar="FILE_OR_SET",
                     help="path files or sets (validation, field, evaluation, training)")
    _add_implement_options(check)
    check.add_argument("--speed", type=float, default=1.0, help="forward speed [m/s]")
    check.add_argument("--max-steering-rate", type=float, default=DEFAULT_MAX_STEERING_RATE,
                       help="steering rate limit [rad/s] (default: %(default)s)")
    check.add_argument("--no-drive", action="store_true",
                       help="skip the kinematic drive that measures the implement error")
    check.add_argument("--json", metavar="FILE",
                       help='write {"checks": [{"path", "feasible", "stretches": [...]}, ...]}')


def _check(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.feasibility import check_path
    from hitchtrack.io.results import write_json_atomic

    implement = _implement_from(options)
    paths = _paths_from(options, options.path)
    reports = [check_path(path, implement, options.speed, path_name=name,
                          max_steering_rate=options.max_steering_rate,
                          drive=not options.no_drive) for name, path in paths.items()]
    for report in reports:
        print(report.format())
    if options.json:
        write_json_atomic({"checks": [report.to_json() for report in reports]}, options.json)
        print(f"wrote {options.json}")
    return 0 if all(report.feasible for report in reports) else 1


# --------------------------------------------------------------------------- hitchtrack sweep


def _add_sweep_parser(commands: argparse._SubParsersAction) -> None:
    from hitchtrack.controllers.registry import CONTROLLERS
    from hitchtrack.experiments.compare import MOUNT_NAMES
    from hitchtrack.experiments.runs import ENGINES
    from hitchtrack.experiments.sweep import PATH_SETS

    sweep = commands.add_parser(
        "sweep",
        help="run one controller over a grid of paths, implements, speeds, horizons, seeds",
        description="Run one controller over every combination of the given paths, implement "
        "points, speeds, prediction horizons and seeds; print a summary, write every run to "
        "--json/--csv. Ranges are START:STOP:STEP (both ends included) or one number. "
        "Finished runs go to a checkpoint next to the output, so an interrupted sweep resumes "
        "where it stopped. Parameters not swept are the controller's simulation parameters.",
    )
    sweep.add_argument("--controller", required=True, choices=sorted(CONTROLLERS))
    _add_path_option(sweep, "--paths", default=["evaluation"], metavar="SET_OR_FILE",
                     help=f"path sets ({', '.join(PATH_SETS)}), path files (CSV 'x,y' or "
                     "'lat,lon', GeoJSON, KML) or specs ('ab:…', docs/geo.md); default: "
                     "evaluation")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--implements", nargs=2, metavar=("IS_RANGE", "IY_RANGE"),
                       help="grid of implement points: I_s range and I_y range [m], "
                       "e.g. -3:3:0.25 -3:3:0.25")
    where.add_argument("--mount", nargs="+", type=str.upper, choices=MOUNT_NAMES,
                       help="the paper's mounts (default: all four)")
    sweep.add_argument("--speeds", default="1", metavar="RANGE",
                       help="forward speeds [m/s] (default: 1)")
    sweep.add_argument("--horizons", metavar="RANGE",
                       help="prediction horizons s_h [m], predictive law only "
                       "(default: its simulation parameters')")
    _add_condition_options(sweep, tool_help="soil-engaging tool (default: none)",
                           observer="observer",
                           observer_help="sideslip source of the controller (default: observer)")
    sweep.add_argument("--seeds", default="0", metavar="RANGE",
                       help="seeds of the noise and the soil, whole numbers (default: 0)")
    sweep.add_argument("--engine", choices=ENGINES, default="auto",
                       help="simulation engine (default: auto)")
    sweep.add_argument("--workers", type=int, default=None,
                       help="worker processes (default: all CPUs)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler to run on (needs the dist extra)")
    sweep.add_argument("--json", metavar="FILE", help="write every run as JSON")
    sweep.add_argument("--csv", metavar="FILE",
                       help="write every run as CSV (transition_max joined by ';')")
    sweep.add_argument("--checkpoint", metavar="FILE",
                       help="JSON-lines checkpoint (default: next to --json, else --csv)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")


def _sweep(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.sweep import (
        SweepGrid,
        default_checkpoint,
        implement_grid,
        mounts_of,
        parse_range,
        run_sweep,
    )
    from hitchtrack.io.results import write_json_atomic
    from hitchtrack.io.sweeps import format_sweep_table, write_rows_csv

    if options.implements:
        implements = implement_grid(parse_range(options.implements[0]),
                                    parse_range(options.implements[1]))
    else:
        implements = mounts_of(options.mount or ("FL", "FR", "RL", "RR"))
    grid = SweepGrid(
        controller=options.controller, paths=_paths_from(options, options.paths),
        implements=implements, speeds=parse_range(options.speeds),
        horizons=parse_range(options.horizons) if options.horizons else None,
        seeds=tuple(int(seed) for seed in parse_range(options.seeds, integer=True)),
        terrain=options.terrain,
        observer=options.observer, tool=options.tool,
        gnss_noise=tuple(options.gnss_noise) if options.gnss_noise else None)
    checkpoint = options.checkpoint or default_checkpoint(options.json, options.csv)
    started = time.perf_counter()
    result = run_sweep(grid, engine=options.engine, workers=_workers(options),
                       scheduler=options.scheduler,
                       progress=_progress(options),
                       checkpoint=checkpoint)
    elapsed = time.perf_counter() - started
    print(format_sweep_table(result))
    written = []
    if options.json:
        write_json_atomic(result.to_json(), options.json)
        written.append(options.json)
    if options.csv:
        write_rows_csv(result.rows(), options.csv)
        written.append(options.csv)
    where = f" (checkpoint {checkpoint})" if checkpoint else ""
    print(f"\n{grid.size} runs in {elapsed:.1f} s{where}"
          + ("; wrote " + ", ".join(written) if written else ""))
    return 0


# --------------------------------------------------------------- compare --study horizon|...


def _add_simulation_study_arguments(compare: argparse.ArgumentParser) -> None:
    from hitchtrack.experiments.runs import ENGINES

    group = compare.add_argument_group(
        "simulation studies (--study horizon, speed, offsets)",
        "The paper's SIMULATIONS section on wet soil with the sideslip observer (--terrain, "
        "--observer, --gnss-noise, --seed, --mounts, --workers and --json apply too; "
        "--params does not: the predictive law uses the paper's simulation gains).")
    group.add_argument("--quick", action="store_true",
                       help="tiny grids for a first look: 3 horizons, 2 speeds, 3x3 offsets, "
                       "2 paths of each set")
    _add_path_option(group, "--paths", metavar="SET_OR_FILE", allow_crossings=False,
                     help="evaluation paths of speed/offsets (default: evaluation)")
    _add_path_option(group, "--training-paths", metavar="SET_OR_FILE",
                     help="paths of the s_h search (default: training)")
    group.add_argument("--speeds", metavar="RANGE",
                       help="speeds of horizon/speed [m/s] (default: 0.25:2:0.25)")
    group.add_argument("--horizons", metavar="RANGE",
                       help="s_h search grid [m] (default: 0.5:3:0.01, the paper's)")
    group.add_argument("--horizon-step", type=float, metavar="STEP",
                       help="coarser step of the s_h search over 0.5–3 m [m], for a first look")
    group.add_argument("--wide-horizons", metavar="RANGE",
                       help="wider s_h interval searched when s_h* is on an edge [m] "
                       "(default: 0.1:6:0.1 for horizon/speed, none for offsets)")
    group.add_argument("--offsets", metavar="RANGE",
                       help="I_s and I_y grid of offsets [m] (default: -3:3:0.25)")
    group.add_argument("--horizon", type=float, metavar="S_H",
                       help="offsets: one fixed s_h [m] instead of the per-point search")
    group.add_argument("--coarse-step", type=float, metavar="STEP", default=None,
                       help="offsets: coarse step of the per-point coarse-to-fine s_h search "
                       "[m] (default 0.1)")
    group.add_argument("--full-horizon-search", action="store_true",
                       help="offsets: score every s_h of the grid at every point (the paper's "
                       "protocol, about 5x the runs of the default coarse-to-fine search)")
    group.add_argument("--horizons-from", metavar="FILE",
                       help="reuse the s_h searches of a finished horizon study (its --json "
                       "or cache file; default: the cache in --out when it matches)")
    group.add_argument("--no-baselines", action="store_true",
                       help="speed/offsets: skip backstepping and lateral servoing")
    group.add_argument("--engine", choices=ENGINES, default="auto",
                       help="simulation engine (default: auto)")
    group.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler (needs the dist extra)")
    group.add_argument("--checkpoint", metavar="FILE",
                       help="JSON-lines checkpoint (default: OUT/study_NAME_checkpoint.jsonl)")


def _first(paths: dict, count: int | None) -> dict:
    return paths if count is None else dict(list(paths.items())[:count])


def _simulation_study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments import simulation_studies as studies
    from hitchtrack.experiments.sweep import parse_range
    from hitchtrack.io.results import write_json_atomic
    from hitchtrack.io.sweeps import (
        format_horizon_table,
        format_offsets_table,
        format_speed_table,
    )

    name = options.study
    quick = studies.QUICK_GRID if options.quick else None
    count = quick["paths"] if quick else None
    conditions = studies.SimulationConditions(
        terrain=options.terrain or "wet-soil", observer=options.observer or "observer",
        gnss_noise=tuple(options.gnss_noise) if options.gnss_noise else None, seed=options.seed)
    if options.horizons:
        horizons = parse_range(options.horizons)
    elif options.horizon_step is not None:
        horizons = parse_range(f"0.5:3:{options.horizon_step}")
    else:
        horizons = quick["horizons"] if quick else studies.PAPER_HORIZONS
    if options.wide_horizons:
        wide = parse_range(options.wide_horizons)
    else:
        wide = () if quick or name == "offsets" else studies.WIDE_HORIZONS
    if options.speeds:
        speeds = parse_range(options.speeds)
    else:
        speeds = quick["speeds"] if quick else studies.PAPER_SPEEDS
    training = _first(_paths_from(options, options.training_paths or ["training"]), count)
    os.makedirs(options.out, exist_ok=True)
    stem = os.path.join(options.out, f"study_{name}")
    checkpoint = options.checkpoint or stem + "_checkpoint.jsonl"
    cache = os.path.join(options.out, studies.horizon_cache_name(conditions, tuple(training),
                                                                  horizons))
    reuse = None
    if options.horizons_from:
        reuse = studies.read_horizon_study(options.horizons_from)
    elif os.path.exists(cache):
        reuse = studies.read_horizon_study(cache)

    def keep(found: studies.HorizonStudy) -> None:
        write_json_atomic(found.merged(reuse).to_json(include_runs=False), cache)

    run = {"engine": options.engine, "workers": _workers(options),
           "scheduler": options.scheduler, "checkpoint": checkpoint,
           "progress": _progress(options)}
    common = {"horizons": horizons, "wide_horizons": wide, "conditions": conditions, **run}
    baselines = () if options.no_baselines else studies.BASELINES
    started = time.perf_counter()
    result: Any
    if name == "horizon":
        result = studies.search_horizons(options.mounts, speeds, paths=training, reuse=reuse,
                                         **common)
        keep(result)
        table = format_horizon_table(result)
        runs = len(result.runs)
    else:
        evaluation = _first(_paths_from(options, options.paths or ["evaluation"]), count)
        if name == "speed":
            result = studies.run_speed_study(
                mounts=options.mounts, speeds=speeds, paths=evaluation,
                training_paths=training, horizon_study=reuse, baselines=baselines, **common)
            keep(result.horizons)
            table = format_speed_table(result)
        else:
            if options.offsets:
                offsets = parse_range(options.offsets)
            else:
                offsets = quick["offsets"] if quick else studies.PAPER_OFFSETS
            result = studies.run_offsets_study(
                forward=offsets, left=offsets, speed=options.speed, paths=evaluation,
                training_paths=training, horizon=options.horizon, horizon_study=reuse,
                baselines=baselines, on_horizons=keep,
                coarse_step=(None if options.full_horizon_search else
                             options.coarse_step or studies.OFFSETS_COARSE_STEP), **common)
            table = format_offsets_table(result)
        runs = len(result.specs) + (len(result.horizons.runs) if result.horizons else 0)
    elapsed = time.perf_counter() - started
    written = _write_results(options, table, f"study_{name}",
                             lambda: _plot(f"sweeps.plot_{name}_study")(result), result.to_json)
    print(f"\n{runs} runs in {elapsed:.1f} s (checkpoint {checkpoint}, s_h cache {cache}); "
          "wrote " + ", ".join(written))
    return 0


# --------------------------------------------------------------------------- hitchtrack reproduce


def _add_reproduce_parser(commands: argparse._SubParsersAction) -> None:
    from hitchtrack.experiments.reproduce import REPORT_NAME, REPRODUCED_STUDIES
    from hitchtrack.experiments.runs import ENGINES

    reproduce = commands.add_parser(
        "reproduce",
        help="run every study of the paper and write a report next to the paper's numbers",
        description="Run the paper's five experiment studies (parameter set 'field', the "
        "paper's experimental Tables) and its three simulation studies (horizon, speed, "
        "offsets, the paper's simulation conditions); write NAME_table.txt, NAME.png and "
        f"NAME.json per study and {REPORT_NAME} to --out. Finished studies are kept and the "
        "simulation studies checkpoint every run, so an interrupted reproduce resumes where "
        "it stopped; with everything finished it only rebuilds the report.",
    )
    reproduce.add_argument("--out", required=True, help="output folder")
    reproduce.add_argument("--quick", action="store_true",
                           help="coarse grids for a first look (s_h every 10 cm, 3 speeds, "
                           "5x5 offsets, 3 training and 4 evaluation paths)")
    reproduce.add_argument("--only", nargs="+", choices=REPRODUCED_STUDIES, metavar="NAME",
                           help="run only these studies (" + ", ".join(REPRODUCED_STUDIES)
                           + "); the report covers every finished study in --out")
    reproduce.add_argument("--workers", type=int, default=None,
                           help="worker processes (default: all CPUs)")
    reproduce.add_argument("--scheduler", metavar="ADDRESS",
                           help="address of a Dask scheduler for the simulation studies "
                           "(needs the dist extra)")
    reproduce.add_argument("--engine", choices=ENGINES, default="auto",
                           help="simulation engine of the simulation studies (default: auto)")
    reproduce.add_argument("--no-figure", action="store_true", help="skip the figures")
    reproduce.add_argument("--quiet", action="store_true", help="no progress bars")


def _reproduce(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.reproduce import reproduce

    result = reproduce(options.out, quick=options.quick, only=options.only,
                       workers=_workers(options), scheduler=options.scheduler,
                       engine=options.engine, figures=not options.no_figure,
                       progress=_progress(options),
                       log=lambda line: print(line, flush=True))
    print(f"\n{len(result.studies)} studies in {result.seconds:.1f} s "
          f"({result.grid.name} grid); wrote {result.report}")
    return 0


# --------------------------------------------------------------------------- hitchtrack bound


def _add_bound_parser(commands: argparse._SubParsersAction) -> None:
    from hitchtrack.experiments.bound import OBJECTIVES
    from hitchtrack.paths import PATH_SETS

    bound = commands.add_parser(
        "bound",
        help="the best tracking any steering can reach on a path (offline optimal control)",
        description="Solve an optimal-control problem over the whole path (CasADi/IPOPT, the "
        "'mpc' extra): the kinematic bicycle with the 1 s steering lag and the steering angle "
        "and rate limits, the implement's true distance to the path as the error; replay the "
        "optimal steering open-loop on the simulator's kinematic plant; print the solve's and "
        "the replay's errors (docs/bound.md).",
    )
    _add_path_option(bound, "--path", dest="items", default=["validation"],
                     metavar="SET_OR_CSV",
                     help=f"path sets ({', '.join(PATH_SETS)}) and/or CSV files (header "
                     "'x,y', metres); default: validation")
    _add_implement_options(bound)
    bound.add_argument("--speed", type=float, default=1.0, help="forward speed [m/s]")
    bound.add_argument("--objective", choices=OBJECTIVES, default="rmse",
                       help="minimise the implement error's integral of squares (rmse, "
                       "default) or its largest magnitude (peak)")
    bound.add_argument("--free-rate", action="store_true",
                       help="no steering rate limit (the paper's simulated actuator); "
                       "default: the Alpo robot's 0.2433 rad/s")
    bound.add_argument("--node-spacing", type=float, default=0.1, metavar="DT",
                       help="time between nodes, over which each command is held [s] "
                       "(default: 0.1, the controller period)")
    bound.add_argument("--json", metavar="FILE",
                       help='write {"bounds": [{"path", ...}, ...]} (docs/bound.md)')
    bound.add_argument("--plot", metavar="FILE", help="write a figure (one path only)")
    bound.add_argument("--quiet", action="store_true", help="no progress bar")


def _bound(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.bound import (
        BoundSettings,
        format_bound_table,
        tracking_bounds,
    )
    from hitchtrack.io.results import write_json_atomic
    from hitchtrack.params import ALPO_ACTUATOR, FIRST_ORDER_1S

    implement = _implement_from(options)
    paths = _paths_from(options, options.items)
    if options.plot and len(paths) != 1:
        raise ValueError(f"--plot draws one path; {len(paths)} were given")
    actuator = FIRST_ORDER_1S if options.free_rate else ALPO_ACTUATOR
    started = time.perf_counter()
    results = tracking_bounds(paths, implement, options.speed, actuator=actuator,
                              objective=options.objective,
                              settings=BoundSettings(node_spacing=options.node_spacing),
                              progress=_progress(options))
    elapsed = time.perf_counter() - started
    rate = ("no rate limit" if actuator.max_rate is None
            else f"rate <= {actuator.max_rate:g} rad/s")
    title = (f"hitchtrack bound ({options.objective}): implement {implement.label()}, "
             f"{options.speed:g} m/s, kinematic plant, {actuator.time_constant:g} s lag, "
             f"|delta| <= {actuator.max_angle:g} rad, {rate}")
    print(format_bound_table(results, title=title))
    written = []
    if options.json:
        write_json_atomic({"bounds": [{"path": name, **result.to_json()}
                                      for name, result in results.items()]}, options.json)
        written.append(options.json)
    if options.plot:
        (name, result), = results.items()
        _plot("plot_bound")(paths[name], result).save(options.plot)
        written.append(options.plot)
    failed = [name for name, result in results.items() if not result.solver.success]
    print(f"\n{len(results)} paths in {elapsed:.1f} s"
          + (f"; wrote {', '.join(written)}" if written else ""))
    if failed:
        print("hitchtrack: the solver did not converge on: " + ", ".join(failed),
              file=sys.stderr)
        return 1
    return 0


# --------------------------------------------------------------------------- hitchtrack evaluate


def _add_evaluate_parser(commands: argparse._SubParsersAction) -> None:
    from hitchtrack.io.logs import HEADING_CONVENTIONS, MAX_HEADING_GAP
    from hitchtrack.io.rosbag import STORAGES, TIME_SOURCES

    evaluate = commands.add_parser(
        "evaluate",
        help="the implement error of a recorded run (CSV or ROS 2 bag of poses)",
        description="Compute the implement error of a real run from its recorded poses: a CSV "
        "file (t,x,y,heading in metres and radians CCW from east, or t,lat,lon,heading in "
        "degrees, heading clockwise from north) or a ROS 2 bag (sqlite3 or mcap; "
        "nav_msgs/Odometry, geometry_msgs/PoseStamped or sensor_msgs/NavSatFix plus a heading "
        "topic). Prints the table of 'compare' and segment medians, writes it and a figure to "
        "--out. See docs/evaluate.md.",
    )
    evaluate.add_argument("log", nargs="?", metavar="LOG",
                          help="CSV file, or ROS 2 bag folder (or its .mcap/.db3 file)")
    _add_path_option(evaluate, "--path", nargs=None, metavar="PATH",
                     help="reference path: a CSV file of x,y [m] or a one-path set name "
                     "(validation)")
    _add_implement_options(evaluate, required=False)
    evaluate.add_argument("--pose-point", nargs=2, type=float, metavar=("FORWARD", "LEFT"),
                          default=(0.0, 0.0),
                          help="where the logged point (GNSS antenna, base_link) is on the "
                          "robot, from the rear-axle centre [m] (default: 0 0, the rear axle)")
    evaluate.add_argument("--origin", nargs=2, type=float, metavar=("LAT", "LON"),
                          help="latitude and longitude [deg] of the path's x,y origin, for a "
                          "lat/lon log and a path in metres without a geodetic frame")
    evaluate.add_argument("--heading-convention", choices=HEADING_CONVENTIONS,
                          help="how CSV and std_msgs headings are written (default: "
                          "east-ccw-rad with x,y, north-cw-deg with lat,lon or NavSatFix)")
    evaluate.add_argument("--pose-topic", metavar="TOPIC",
                          help="bag topic of the poses (default: the only Odometry, "
                          "PoseStamped, PoseWithCovarianceStamped or NavSatFix topic)")
    evaluate.add_argument("--heading-topic", metavar="TOPIC",
                          help="bag topic of the headings of NavSatFix poses (default: the "
                          "only Imu, QuaternionStamped, Float64 or Float32 topic)")
    evaluate.add_argument("--max-heading-gap", type=float, default=MAX_HEADING_GAP,
                          metavar="SECONDS",
                          help="largest time between a fix and its heading [s] (default: "
                          f"{MAX_HEADING_GAP:g})")
    evaluate.add_argument("--time-source", choices=TIME_SOURCES, default="auto",
                          help="bag stamps: header.stamp, recording time, or auto (header "
                          "when every used topic has one)")
    evaluate.add_argument("--out", default=DEFAULT_OUT,
                          help=f"output folder of the table and figure (default: {DEFAULT_OUT})")
    evaluate.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    evaluate.add_argument("--plot", metavar="FILE",
                          help="write the figure here (default: OUT/evaluate.png)")
    evaluate.add_argument("--no-figure", action="store_true", help="skip the figure")
    evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    evaluate.add_argument("--example-bag", metavar="FOLDER",
                          help="instead: write a ROS 2 bag of a simulated run (predictive, "
                          "RR mount, validation path) to FOLDER, to try this command")
    evaluate.add_argument("--storage", choices=STORAGES, default="mcap",
                          help="with --example-bag: the bag's storage (default: mcap)")


def _evaluate(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.evaluate import PosePoint, evaluate_log
    from hitchtrack.geodesy import LocalFrame
    from hitchtrack.io.logs import read_pose_log
    from hitchtrack.io.results import format_evaluation_table

    if options.example_bag:
        from hitchtrack.io.rosbag import write_example_bag

        if options.log:
            raise ValueError("--example-bag writes a bag; give no LOG with it")
        bag = write_example_bag(options.example_bag, storage=options.storage)
        latitude, longitude = bag.origin
        print(f"wrote {bag.directory} ({bag.storage}): {bag.fixes} fixes on {bag.pose_topic} "
              f"({bag.no_fix} without a fix), headings on {bag.heading_topic}, of a simulated "
              f"run of the predictive law with mount {bag.mount} on the validation path.\n"
              f"Evaluate it: hitchtrack evaluate {bag.directory} --path validation --mount "
              f"{bag.mount} --origin {latitude:g} {longitude:g}")
        return 0
    missing = [name for name, value in (("LOG", options.log), ("--path", options.path))
               if not value]
    if missing:
        raise ValueError(f"evaluate needs {' and '.join(missing)} (or --example-bag FOLDER)")
    implement = _implement_from(options)
    paths = _paths_from(options, [options.path])
    if len(paths) != 1:
        raise ValueError(f"--path {options.path!r} gives {len(paths)} paths "
                         f"({', '.join(paths)}); give one path")
    (path_name, path), = paths.items()
    frame = path.frame
    if options.origin:
        given = LocalFrame(*options.origin)
        if frame is not None and (frame.latitude, frame.longitude) != (given.latitude,
                                                                      given.longitude):
            raise ValueError(f"--origin {given.latitude:g} {given.longitude:g} differs from "
                             f"the geodetic origin of the path {options.path!r} "
                             f"({frame.latitude:g} {frame.longitude:g}); drop --origin")
        frame = frame or given
    log = read_pose_log(options.log, frame=frame, heading_convention=options.heading_convention,
                        pose_topic=options.pose_topic, heading_topic=options.heading_topic,
                        max_heading_gap=options.max_heading_gap,
                        time_source=options.time_source)
    if options.origin and not log.geodetic:
        raise ValueError(f"--origin applies to latitude/longitude logs; {options.log} gives "
                         "x, y in metres")
    evaluation = evaluate_log(log, path, implement, pose_point=PosePoint(*options.pose_point),
                              path_name=path_name,
                              progress=_progress(options))
    source = log.source + (f" ({log.pose_topic}" + (f" + {log.heading_topic}"
                                                     if log.heading_topic else "") + ")"
                           if log.pose_topic else "")
    title = (f"hitchtrack evaluate: {source} on {path_name} ({path.length:.1f} m), "
             f"{log.duration:.1f} s, mean speed {evaluation.record.speed:.2f} m/s, "
             f"pose point ({evaluation.pose_point.forward:g}, {evaluation.pose_point.left:g}) m")
    table = format_evaluation_table(evaluation, title=title)
    written = _write_results(options, table, "evaluate",
                             lambda: _plot("plot_evaluation")(evaluation, title=title),
                             evaluation.to_json, figure_file=options.plot)
    print("\nwrote " + ", ".join(written))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
