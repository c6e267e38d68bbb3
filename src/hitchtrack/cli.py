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
from collections.abc import Sequence
from contextlib import nullcontext
from typing import Any

from hitchtrack import cli_options as opt
from hitchtrack._compiled import compile_notice
from hitchtrack.cli_common import (
    _check_destinations,
    _done,
    _implement_from,
    _paths_from,
    _plot,
    _progress,
    _robot_options,
    _robots_title,
    _workers,
    _write_results,
)
from hitchtrack.cli_options import build_parser
from hitchtrack.cli_robot import HANDLERS as ROBOT_HANDLERS
from hitchtrack.cli_studies import _study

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
    notice = nullcontext() if getattr(options, "quiet", False) else compile_notice()
    try:
        _check_destinations(options)
        with notice:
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



# --------------------------------------------------------------------------- hitchtrack compare


def _compare(options: argparse.Namespace) -> int:
    if options.study:
        return _study(options)
    for flag in ("observer", "terrain", "robots"):
        if getattr(options, flag) is not None:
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
