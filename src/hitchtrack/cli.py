"""The ``hitchtrack COMMAND …`` command-line interface.

Commands: compare, simulate, tune, sweep, paths, check, bound, evaluate, reproduce, identify,
drive, robot-sim. It parses arguments (:func:`hitchtrack.cli_options.build_parser`) and calls
the library. ``hitchtrack`` alone runs ``hitchtrack compare``.

Exit status: 0 on success, 1 when ``check`` finds a stretch or ``bound``'s solver fails, 2 for
bad input (a one-line message); a programming error raises with its traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

from hitchtrack import cli_options as opt
from hitchtrack.cli_options import build_parser
from hitchtrack.cli_robot import HANDLERS as ROBOT_HANDLERS

__all__ = ["build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hitchtrack`` console script; returns the exit status.

    Bad input (``ValueError``, ``OSError``, a missing optional extra) is reported in one line
    with exit status 2; any other exception is a bug and raises with its traceback.
    """
    parser = build_parser()
    arguments = opt.protect_negative_ranges(list(sys.argv[1:] if argv is None else argv))
    if not arguments or (arguments[0].startswith("-") and arguments[0] not in (
        "-h", "--help", "--version"
    )):
        arguments = ["compare", *arguments]
    options = parser.parse_args(arguments)
    handlers = {"simulate": _simulate, "tune": _tune, "paths": _paths, "sweep": _sweep,
                "reproduce": _reproduce, "check": _check, "bound": _bound,
                "evaluate": _evaluate, **ROBOT_HANDLERS}
    try:
        _check_destinations(options)
        return handlers.get(options.command, _compare)(options)
    except (ValueError, OSError, ImportError) as error:
        if isinstance(error, ImportError) and not isinstance(
                error.__cause__ or error, ModuleNotFoundError):
            raise  # an import that fails inside hitchtrack is a bug, not a missing extra
        print(f"hitchtrack: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hitchtrack: interrupted", file=sys.stderr)
        return 130


# ---- reading options: outputs, implement, paths, workers, progress --------------------------

#: Options naming an output file, checked before anything is computed (some for one command).
_OUTPUT_FILES = ("json", "csv", "geojson", "checkpoint", "write_presets", "record")
_COMMAND_OUTPUT_FILES = {"drive": ("log",), "simulate": ("log",)}
#: Options naming an output folder.
_OUTPUT_FOLDERS = ("out", "example_bag")


def _check_destinations(options: argparse.Namespace) -> None:
    """Check every output of the command can be written; ``--plot`` becomes the real file."""
    from hitchtrack.io.outputs import check_output_file, check_output_folder, figure_file

    def flag(key: str) -> str:
        return "--" + key.replace("_", "-")

    for key in _OUTPUT_FOLDERS:
        if getattr(options, key, None) is not None:
            check_output_folder(getattr(options, key), what=flag(key))
    for key in (*_OUTPUT_FILES, *_COMMAND_OUTPUT_FILES.get(options.command, ())):
        if getattr(options, key, None) is not None:
            check_output_file(getattr(options, key), what=flag(key))
    if getattr(options, "plot", None) is not None:
        if getattr(options, "no_figure", False):
            raise ValueError("--plot writes the figure that --no-figure skips; give one of them")
        options.plot = figure_file(options.plot, what="--plot")


def _implement_from(options: argparse.Namespace) -> Any:
    """The implement point of ``--mount`` or ``--implement`` (an ImplementPoint)."""
    from hitchtrack.params import ImplementPoint, mount

    if options.mount:
        return mount(options.mount)
    if options.implement:
        return ImplementPoint(*options.implement)
    raise ValueError(f"{options.command} needs the implement: --mount M or --implement I_S I_Y")


def _paths_from(options: argparse.Namespace, items: Sequence[str]) -> dict[str, Any]:
    """The named paths of path-option items (:func:`hitchtrack.io.paths.resolve_paths`)."""
    from hitchtrack.io.paths import resolve_paths

    return resolve_paths(list(items), allow_crossings=options.allow_crossings)


def _robot_options(options: argparse.Namespace, ground: Any) -> dict[str, Any]:
    """The scenario fields of ``--robot`` / ``--model`` on ``ground`` (none without either)."""
    if not (options.robot or options.model):
        return {}
    from hitchtrack.robots import load_robots
    from hitchtrack.simulation import robot_options

    return robot_options(*load_robots(options.robot, options.model), ground=ground)


def _robots_title(options: argparse.Namespace) -> str:
    """``", robot FILE, model FILE"`` for a table title (empty without either option)."""
    return "".join(f", {flag} {getattr(options, flag)}" for flag in ("robot", "model")
                   if getattr(options, flag))


def _progress(options: argparse.Namespace) -> bool:
    """Whether to show progress bars: not with ``--quiet``, and only on a terminal."""
    return not options.quiet and sys.stderr.isatty()


def _workers(options: argparse.Namespace) -> int:
    """``--workers`` (≥ 1 by its argparse type), else every CPU."""
    from hitchtrack.experiments.running.parallel import default_workers

    return options.workers or default_workers()


def _plot(name: str) -> Any:
    """The figure function ``hitchtrack.plots.<name>``, imported on use (matplotlib)."""
    import importlib

    module, _, function = f"hitchtrack.plots.{name}".rpartition(".")
    return getattr(importlib.import_module(module), function)


def _write_results(options: argparse.Namespace, table: str, name: str, figure: Callable[[], Any],
                   document: Callable[[], Any], *, figure_file: str | None = None,
                   always_json: bool = False) -> list[str]:
    """Print a command's table; write it, its figure and its JSON; return the files written.

    The table goes to ``OUT/<name>_table.txt``; the figure ``figure()`` to ``figure_file``
    (default ``OUT/<name>.png``) unless ``--no-figure``; the JSON ``document()`` to ``--json``
    (with ``always_json``, by default to ``OUT/<name>.json``).
    """
    from hitchtrack.io.outputs import write_json_atomic, write_text_atomic

    print(table)
    stem = os.path.join(options.out, name)
    written = [write_text_atomic(table + "\n", stem + "_table.txt")]
    if not options.no_figure:
        written.append(figure().save(figure_file or stem + ".png"))
    json_file = options.json or (stem + ".json" if always_json else None)
    if json_file:
        write_json_atomic(document(), json_file)
        written.append(json_file)
    return written


def _done(count: int, what: str, started: float, written: Sequence[str], extra: str = "") -> None:
    """The last line of a command: how many runs, how long, which files."""
    print(f"\n{count} {what} in {time.perf_counter() - started:.1f} s{extra}"
          + ("; wrote " + ", ".join(written) if written else ""))


# --------------------------------------------------------------------------- hitchtrack compare


def _study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.studies.experiment_studies import STUDIES
    from hitchtrack.experiments.studies.simulation_studies import SIMULATION_STUDIES

    if (options.robot or options.model) and options.study not in {*STUDIES,
                                                                   *SIMULATION_STUDIES}:
        raise ValueError(f"--robot and --model apply to compare and to --study "
                         f"{', '.join([*STUDIES, *SIMULATION_STUDIES])}, not to --study "
                         f"{options.study}")
    if options.study in SIMULATION_STUDIES:
        return _simulation_study(options)
    started = time.perf_counter()
    title: str | None = None
    fixed = {"faults": "docs/runtime.md", "paper-robot": "docs/studies.md",
             "side-shift": "docs/side_shift.md"}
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
        table, figure, rows = format_side_shift_table(study), "", study.rows
        options = argparse.Namespace(**{**vars(options), "no_figure": True})  # no figure yet
    elif options.study == "limit":
        from hitchtrack.experiments.studies.limit_study import format_limit_table, run_limit_study

        os.makedirs(options.out, exist_ok=True)
        study = run_limit_study(quick=options.quick, workers=_workers(options),
                                progress=_progress(options),
                                checkpoint=os.path.join(options.out,
                                                        "study_limit_checkpoint.jsonl"))
        table, figure, rows = format_limit_table(study), "plot_limit_study", study.rows
        title = "limit study: worst transition peak, validation path, 1 m/s"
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
        always_json=options.study in ("faults", "paper-robot", "side-shift"))
    _done(len(rows), {"limit": "rows", "paper-robot": "variants"}.get(options.study, "runs"),
          started, written)
    return 0


def _compare(options: argparse.Namespace) -> int:
    if options.study:
        return _study(options)
    for flag in ("observer", "terrain"):
        if getattr(options, flag):
            raise ValueError(f"--{flag} applies to --study runs only")
    from hitchtrack.experiments.studies.compare import compare
    from hitchtrack.reports.results import format_comparison_table
    from hitchtrack.simulation import PoseSensor

    parameter_set = options.params or "simulation"
    from hitchtrack.params import WET_SOIL

    sensing: dict[str, object] = {"seed": options.seed, **_robot_options(options, WET_SOIL)}
    pose = "perfect pose"
    if options.gnss_noise:
        sensing["sensor"] = PoseSensor(*options.gnss_noise)
        position_std, heading_std = options.gnss_noise
        pose = f"GNSS noise {position_std:g} m / {heading_std:g} rad, seed {options.seed}"
    started = time.perf_counter()
    comparison = compare(mounts=options.mounts, speed=options.speed, parameter_set=parameter_set,
                         scenario_options=sensing, progress=_progress(options))
    title = (f"hitchtrack compare: validation path ({comparison.path.length:.1f} m), "
             f"{options.speed:g} m/s, wet soil (C = 7500 N/rad per axle), no sideslip observer, "
             f"parameters: {parameter_set}, {pose}{_robots_title(options)}")
    table = format_comparison_table(comparison, title=title)
    written = _write_results(
        options, table, "compare", lambda: _plot("plot_comparison")(comparison, title=title),
        lambda: {"parameter_set": parameter_set,
                 "gnss_noise": list(options.gnss_noise) if options.gnss_noise else None,
                 "seed": options.seed, **comparison.to_json()})
    _done(len(comparison.records), "runs", started, written)
    return 0


# --------------------------------------------------------------------------- hitchtrack simulate


def _simulate(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.analyses.horizon_fit import simulate_params
    from hitchtrack.io.paths import resolve_path
    from hitchtrack.params import terrain, tool
    from hitchtrack.paths import validation_path
    from hitchtrack.reports.results import format_run_summary, format_tracker_summary
    from hitchtrack.simulation import PoseSensor

    implement = _implement_from(options)
    path = (validation_path() if options.path is None else
            resolve_path(options.path, allow_crossings=options.allow_crossings))
    scenario_options: dict[str, Any] = {"terrain": terrain(options.terrain),
                                        "tool": tool(options.tool), "seed": options.seed}
    if options.gnss_noise:
        scenario_options["sensor"] = PoseSensor(*options.gnss_noise)
    scenario_options.update(_robot_options(options, scenario_options["terrain"]))
    if options.side_shift is not None:
        from hitchtrack.models.side_shift import side_shift_from_values

        scenario_options["side_shift"] = side_shift_from_values(options.side_shift)
    if options.shift_controller is not None and options.fault:
        raise ValueError("--shift-controller runs on the simulator, not behind the tracker "
                         "with --fault")
    params = simulate_params(options.controller, implement, options.speed,
                             parameter_set=options.params, horizon=options.horizon,
                             model=scenario_options.get("model"))
    where = f"{options.controller}{{}} with implement {implement.label()} at {options.speed:g} m/s"
    if options.fault:
        from hitchtrack.experiments.studies.faults import run_tracked_case
        from hitchtrack.simulation import parse_fault

        faults = [parse_fault(text) for text in options.fault]
        record, run = run_tracked_case(path, options.controller, implement, faults,
                                       speed=options.speed, params=params,
                                       sideslip=options.observer,
                                       scenario_options=scenario_options,
                                       progress=_progress(options))
        result = run.result
        print(where.format(" behind the tracker") + ", faults: "
              + "; ".join(fault.label() for fault in faults))
    else:
        from hitchtrack.experiments.studies.compare import run_case

        record, result = run_case(path, options.controller, implement, speed=options.speed,
                                  params=params, sideslip=options.observer,
                                  scenario_options=scenario_options,
                                  progress=_progress(options),
                                  shift_controller=options.shift_controller)
        print(where.format("" if options.shift_controller is None
                           else f" and the {options.shift_controller} side-shift"))
    print(f"  {format_run_summary(record, result)}")
    if options.fault:
        print(f"  {format_tracker_summary(run)}")
    if options.json:
        from hitchtrack.io.outputs import write_json_atomic

        write_json_atomic({"runs": [record.to_json_row()]}, options.json)
        print(f"  wrote {options.json}")
    if options.plot:
        print(f"  wrote {_plot('plot_run')(path, record, result).save(options.plot)}")
    if options.log:
        from hitchtrack.io.drive_log import write_drive_log

        write_drive_log(result.drive_log(path), options.log)
        print(f"  wrote {options.log}")
    return 0


# --------------------------------------------------------------------------- hitchtrack tune


def _tune(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.studies.equal_tuning import tune_controllers
    from hitchtrack.io.outputs import write_json_atomic, write_text_atomic
    from hitchtrack.reports.results import format_tuning_table

    os.makedirs(options.out, exist_ok=True)
    checkpoint = options.checkpoint or os.path.join(options.out, "tune_checkpoint.jsonl")
    started = time.perf_counter()
    run = tune_controllers(mounts=options.mounts, controllers=options.controllers,
                           terrain_name=options.terrain, sideslip=options.observer,
                           speed=options.speed, max_extensions=options.max_extensions,
                           closed_form_extensions=options.closed_form_extensions,
                           engine=options.engine, scheduler=options.scheduler,
                           workers=_workers(options), progress=_progress(options),
                           checkpoint=checkpoint)
    table = format_tuning_table(run)
    print(table)
    written = [write_text_atomic(table + "\n", os.path.join(options.out, "tune_table.txt"))]
    for file in (os.path.join(options.out, "tuned_presets.json"), options.write_presets):
        if file:
            write_json_atomic(run.to_json(), file)
            written.append(file)
    if not options.no_figure:
        written.append(_plot("plot_tuning")(run).save(os.path.join(options.out, "tune.png")))
    runs = sum(len(search.candidates) * len(search.per_path_rmse) for search in run.searches)
    _done(runs, "runs", started, written, f" (checkpoint {checkpoint})")
    return 0


# --------------------------------------------------------------------------- hitchtrack paths


def _paths(options: argparse.Namespace) -> int:
    from hitchtrack.io.outputs import write_json_atomic
    from hitchtrack.io.paths import format_path_table, path_set_json

    paths = _paths_from(options, options.items)
    if options.geojson:
        from hitchtrack.geodesy import LocalFrame

        origin = LocalFrame(*options.origin) if options.origin else None
        metric = [name for name, path in paths.items() if path.frame is None]
        if metric and origin is None:
            raise ValueError(f"--geojson: {len(metric)} path(s) ({metric[0]!r} …) are metric "
                             "x, y without a geodetic frame; give --origin LAT LON")
        located = {name: path if path.frame or origin is None else path.with_frame(origin)
                   for name, path in paths.items()}
    total = sum(path.length for path in paths.values())
    title = f"{' + '.join(options.items)}: {len(paths)} paths, {total:.1f} m"
    print(format_path_table(paths, title=title))
    written = []
    if options.plot:
        written.append(_plot("plot_path_set")(paths, title=title).save(options.plot))
    if options.json:
        write_json_atomic(path_set_json(paths), options.json)
        written.append(options.json)
    if options.geojson:
        from hitchtrack.io.geojson import write_path_geojson

        write_path_geojson(located, options.geojson)
        written.append(options.geojson)
    if written:
        print("\nwrote " + ", ".join(written))
    return 0


# --------------------------------------------------------------------------- hitchtrack check


def _check(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.analyses.feasibility import check_path
    from hitchtrack.io.outputs import write_json_atomic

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


def _sweep(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.running.sweep import (
        SweepGrid,
        default_checkpoint,
        implement_grid,
        mounts_of,
        parse_range,
        run_sweep,
    )
    from hitchtrack.io.outputs import write_json_atomic
    from hitchtrack.reports.sweeps import format_sweep_table, write_rows_csv
    from hitchtrack.robots import load_robots

    plant, model = load_robots(options.robot, options.model)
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
        terrain=options.terrain, observer=options.observer, tool=options.tool,
        gnss_noise=tuple(options.gnss_noise) if options.gnss_noise else None,
        robot=plant, model=model)
    checkpoint = options.checkpoint or default_checkpoint(options.json, options.csv)
    started = time.perf_counter()
    result = run_sweep(grid, engine=options.engine, workers=_workers(options),
                       scheduler=options.scheduler, progress=_progress(options),
                       checkpoint=checkpoint)
    print(format_sweep_table(result))
    written = []
    if options.json:
        write_json_atomic(result.to_json(), options.json)
        written.append(options.json)
    if options.csv:
        write_rows_csv(result.rows(), options.csv)
        written.append(options.csv)
    _done(grid.size, "runs", started, written, f" (checkpoint {checkpoint})" if checkpoint else "")
    return 0


# --------------------------------------------------------------- compare --study horizon|...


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


# --------------------------------------------------------------------------- hitchtrack reproduce


def _reproduce(options: argparse.Namespace) -> int:
    from hitchtrack.reports.reproduce import reproduce

    result = reproduce(options.out, quick=options.quick, only=options.only,
                       workers=_workers(options), scheduler=options.scheduler,
                       engine=options.engine, figures=not options.no_figure,
                       progress=_progress(options), log=lambda line: print(line, flush=True))
    print(f"\n{result.summary()}")
    return 0


# --------------------------------------------------------------------------- hitchtrack bound


def _bound(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.analyses.bound import (
        BoundSettings,
        format_bound_table,
        tracking_bounds,
    )
    from hitchtrack.io.outputs import write_json_atomic
    from hitchtrack.models.side_shift import side_shift_from_values
    from hitchtrack.params import ALPO_ACTUATOR, FIRST_ORDER_1S

    implement = _implement_from(options)
    paths = _paths_from(options, options.items)
    if options.plot and len(paths) != 1:
        raise ValueError(f"--plot draws one path; {len(paths)} were given")
    actuator = FIRST_ORDER_1S if options.free_rate else ALPO_ACTUATOR
    shift = (None if options.side_shift is None
             else side_shift_from_values(options.side_shift))
    started = time.perf_counter()
    results = tracking_bounds(paths, implement, options.speed, actuator=actuator,
                              objective=options.objective,
                              settings=BoundSettings(node_spacing=options.node_spacing),
                              progress=_progress(options), shift=shift)
    rate = ("no rate limit" if actuator.max_rate is None
            else f"rate <= {actuator.max_rate:g} rad/s")
    frame = ("" if shift is None else
             f"; side shift |q| <= {shift.stroke:g} m, {shift.max_rate:g} m/s, "
             f"{shift.time_constant:g} s lag")
    print(format_bound_table(results, title=(
        f"hitchtrack bound ({options.objective}): implement {implement.label()}, "
        f"{options.speed:g} m/s, kinematic plant, {actuator.time_constant:g} s lag, "
        f"|delta| <= {actuator.max_angle:g} rad, {rate}{frame}")))
    written = []
    if options.json:
        write_json_atomic({"bounds": [{"path": name, **result.to_json()}
                                      for name, result in results.items()]}, options.json)
        written.append(options.json)
    if options.plot:
        (name, result), = results.items()
        written.append(_plot("plot_bound")(paths[name], result).save(options.plot))
    _done(len(results), "paths", started, written)
    failed = [name for name, result in results.items() if not result.solver.success]
    if failed:
        print("hitchtrack: the solver did not converge on: " + ", ".join(failed),
              file=sys.stderr)
        return 1
    return 0


# --------------------------------------------------------------------------- hitchtrack evaluate


def _evaluate(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.analyses.evaluate import PosePoint, evaluate_log, read_log_on_path
    from hitchtrack.reports.results import format_evaluation_table

    if options.example_bag:
        from hitchtrack.experiments.studies.example_bag import write_example_bag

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
    log = read_log_on_path(options.log, path, origin=options.origin,
                           path_label=repr(options.path),
                           heading_convention=options.heading_convention,
                           pose_topic=options.pose_topic, heading_topic=options.heading_topic,
                           max_heading_gap=options.max_heading_gap,
                           time_source=options.time_source)
    evaluation = evaluate_log(log, path, implement, pose_point=PosePoint(*options.pose_point),
                              path_name=path_name, progress=_progress(options))
    topics = (f" ({log.pose_topic}" + (f" + {log.heading_topic}" if log.heading_topic else "")
              + ")") if log.pose_topic else ""
    title = (f"hitchtrack evaluate: {log.source}{topics} on {path_name} ({path.length:.1f} m), "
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
