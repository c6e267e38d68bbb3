"""The ``hitchtrack [compare|simulate|tune] …`` command: it parses arguments and calls the library.

``hitchtrack`` alone runs ``hitchtrack compare`` on the embedded validation path.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence

__all__ = ["build_parser", "main"]

DEFAULT_OUT = "hitchtrack-out"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hitchtrack`` command."""
    from hitchtrack import __version__
    from hitchtrack.experiments.compare import MOUNT_NAMES
    from hitchtrack.experiments.equal_tuning import (
        MAX_EXTENSIONS,
        TUNED_CONTROLLERS,
        TUNING_CONDITIONS,
    )
    from hitchtrack.experiments.parameter_sets import PARAMETER_SETS
    from hitchtrack.experiments.registry import CONTROLLERS
    from hitchtrack.experiments.studies import STUDIES
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS, TOOLS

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
        "--study", choices=sorted(STUDIES),
        help="run one of the paper's studies instead: " + "; ".join(
            f"{name}: {spec.description}" for name, spec in STUDIES.items()))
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

    simulate = commands.add_parser(
        "simulate",
        help="run one controller with one implement",
        description="Simulate one controller with one implement point on the validation path "
        "or on a CSV path (header 'x,y', metres).",
    )
    simulate.add_argument("--controller", required=True, choices=sorted(CONTROLLERS))
    where = simulate.add_mutually_exclusive_group(required=True)
    where.add_argument("--mount", type=str.upper, choices=MOUNT_NAMES,
                       help="one of the paper's mounts")
    where.add_argument("--implement", nargs=2, type=float, metavar=("I_S", "I_Y"),
                       help="implement point [m]: forward (+ front), left (+ left)")
    simulate.add_argument("--speed", type=float, default=1.0, help="forward speed [m/s]")
    simulate.add_argument("--path", metavar="FILE.csv",
                          help="reference path as CSV with header 'x,y' [m]")
    simulate.add_argument("--horizon", type=float, metavar="S_H",
                          help="prediction horizon s_h of the predictive law [m]")
    simulate.add_argument("--params", choices=PARAMETER_SETS, default="simulation",
                          help="controller parameters: the paper's simulation gains (default), "
                          "its experimental Tables (field), or the shipped tuned presets "
                          "(tuned; named mounts only)")
    simulate.add_argument("--terrain", choices=sorted(TERRAINS), default="wet-soil",
                          help="ground preset (default: wet-soil, the paper's simulations)")
    simulate.add_argument("--tool", choices=sorted(TOOLS), default="none",
                          help="soil-engaging tool in the ground (default: none)")
    simulate.add_argument("--observer", choices=SIDESLIP_SOURCES, default="none",
                          help="sideslip source given to the controller (default: none)")
    simulate.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                          help="GNSS noise: position std [m] and heading std [rad]")
    simulate.add_argument("--seed", type=int, default=0, help="seed of the noise and the soil")
    simulate.add_argument("--json", metavar="FILE", help="write the result row as JSON")
    simulate.add_argument("--plot", metavar="FILE", help="write a figure of the run")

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
                      f"(default: {MAX_EXTENSIONS}; 0: never)")
    tune.add_argument("--out", default=DEFAULT_OUT,
                      help=f"output folder (default: {DEFAULT_OUT})")
    tune.add_argument("--checkpoint", metavar="FILE",
                      help="JSON-lines checkpoint (default: OUT/tune_checkpoint.jsonl)")
    tune.add_argument("--write-presets", metavar="FILE",
                      help="also write the presets JSON to FILE (the shipped file is "
                      "src/hitchtrack/data/tuned_presets.json)")
    tune.add_argument("--workers", type=int, default=None,
                      help="worker processes (default: all CPUs)")
    tune.add_argument("--no-figure", action="store_true", help="skip the figure")
    tune.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hitchtrack`` console script; returns the exit status."""
    parser = build_parser()
    arguments = list(sys.argv[1:] if argv is None else argv)
    if not arguments or (arguments[0].startswith("-") and arguments[0] not in (
        "-h", "--help", "--version"
    )):
        arguments = ["compare", *arguments]
    options = parser.parse_args(arguments)
    try:
        if options.command == "simulate":
            return _simulate(options)
        if options.command == "tune":
            return _tune(options)
        return _compare(options)
    except (ValueError, TypeError, OSError, ImportError) as error:
        print(f"hitchtrack: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hitchtrack: interrupted", file=sys.stderr)
        return 130


def _study(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.parallel import default_workers
    from hitchtrack.experiments.studies import run_study
    from hitchtrack.io.results import format_study_table, write_json_atomic

    started = time.perf_counter()
    study = run_study(options.study, observer=options.observer, terrain_name=options.terrain,
                      parameter_set=options.params or "field", gnss_noise=options.gnss_noise,
                      seed=options.seed,
                      workers=options.workers or default_workers(),
                      progress=not options.quiet and sys.stderr.isatty())
    elapsed = time.perf_counter() - started
    table = format_study_table(study)
    print(table)
    os.makedirs(options.out, exist_ok=True)
    stem = os.path.join(options.out, f"study_{options.study}")
    with open(stem + "_table.txt", "w", encoding="utf-8") as stream:
        stream.write(table + "\n")
    written = [stem + "_table.txt"]
    if not options.no_figure:
        from hitchtrack.plots import plot_comparison

        plot_comparison(study, title=table.splitlines()[0]).save(stem + ".png")
        written.append(stem + ".png")
    if options.json:
        write_json_atomic(study.to_json(), options.json)
        written.append(options.json)
    print(f"\n{len(study.records)} runs in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _compare(options: argparse.Namespace) -> int:
    if options.study:
        return _study(options)
    for flag in ("observer", "terrain"):
        if getattr(options, flag):
            raise ValueError(f"--{flag} applies to --study runs only")
    from hitchtrack.experiments.compare import compare
    from hitchtrack.io.results import format_comparison_table, write_json_atomic
    from hitchtrack.simulation import PoseSensor

    parameter_set = options.params or "simulation"
    sensing: dict[str, object] = {"seed": options.seed}
    if options.gnss_noise:
        sensing["sensor"] = PoseSensor(*options.gnss_noise)
    started = time.perf_counter()
    comparison = compare(mounts=options.mounts, speed=options.speed, parameter_set=parameter_set,
                         scenario_options=sensing,
                         progress=not options.quiet and sys.stderr.isatty())
    elapsed = time.perf_counter() - started
    pose = "perfect pose"
    if options.gnss_noise:
        position_std, heading_std = options.gnss_noise
        pose = f"GNSS noise {position_std:g} m / {heading_std:g} rad, seed {options.seed}"
    title = (f"hitchtrack compare: validation path ({comparison.path.length:.1f} m), "
             f"{options.speed:g} m/s, wet soil (C = 7500 N/rad per axle), no sideslip observer, "
             f"parameters: {parameter_set}, {pose}")
    table = format_comparison_table(comparison, title=title)
    print(table)
    os.makedirs(options.out, exist_ok=True)
    table_file = os.path.join(options.out, "compare_table.txt")
    with open(table_file, "w", encoding="utf-8") as stream:
        stream.write(table + "\n")
    written = [table_file]
    if not options.no_figure:
        from hitchtrack.plots import plot_comparison

        figure_file = os.path.join(options.out, "compare.png")
        plot_comparison(comparison, title=title).save(figure_file)
        written.append(figure_file)
    if options.json:
        document = {"parameter_set": parameter_set,
                    "gnss_noise": list(options.gnss_noise) if options.gnss_noise else None,
                    "seed": options.seed, **comparison.to_json()}
        write_json_atomic(document, options.json)
        written.append(options.json)
    print(f"\n{len(comparison.records)} runs in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _simulate(options: argparse.Namespace) -> int:
    from dataclasses import replace

    from hitchtrack.experiments.compare import run_case
    from hitchtrack.experiments.parameter_sets import parameter_set_params
    from hitchtrack.io.paths import read_path_csv
    from hitchtrack.io.results import write_json_atomic
    from hitchtrack.observers import make_sideslip
    from hitchtrack.params import ImplementPoint, mount, terrain, tool
    from hitchtrack.paths import validation_path
    from hitchtrack.simulation import PoseSensor

    implement = mount(options.mount) if options.mount else ImplementPoint(*options.implement)
    path = read_path_csv(options.path) if options.path else validation_path()
    params = parameter_set_params(options.controller, implement, options.params)
    if options.horizon is not None:
        if not hasattr(params, "horizon_length"):
            raise ValueError(f"--horizon applies to the predictive law, not {options.controller}")
        params = replace(params, horizon_length=options.horizon)
    scenario_options = {"terrain": terrain(options.terrain), "tool": tool(options.tool),
                        "seed": options.seed}
    if options.gnss_noise:
        scenario_options["sensor"] = PoseSensor(*options.gnss_noise)
    record, result = run_case(path, options.controller, implement, speed=options.speed,
                              params=params, sideslip=make_sideslip(options.observer),
                              scenario_options=scenario_options)
    summary = record.summary
    print(f"{options.controller} with implement {implement.label()} at {options.speed:g} m/s: "
          f"{result.status} in {result.wall_seconds:.2f} s")
    print(f"  median {summary.median:.3f} m, IQR {summary.iqr:.3f} m, RMSE {summary.rmse:.3f} m, "
          f"max {summary.max:.3f} m")
    if summary.transition_max:
        print("  t.p. max: " + ", ".join(f"{value:.3f}" for value in summary.transition_max)
              + " m")
    if options.json:
        write_json_atomic({"runs": [record.to_json_row()]}, options.json)
        print(f"  wrote {options.json}")
    if options.plot:
        from hitchtrack.plots import plot_run

        plot_run(path, record, result).save(options.plot)
        print(f"  wrote {options.plot}")
    return 0


def _tune(options: argparse.Namespace) -> int:
    from hitchtrack.experiments.equal_tuning import tune_controllers
    from hitchtrack.experiments.parallel import default_workers
    from hitchtrack.io.results import format_tuning_table, write_json_atomic

    if options.workers is not None and options.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {options.workers}")
    os.makedirs(options.out, exist_ok=True)
    checkpoint = options.checkpoint or os.path.join(options.out, "tune_checkpoint.jsonl")
    started = time.perf_counter()
    run = tune_controllers(mounts=options.mounts, controllers=options.controllers,
                           terrain_name=options.terrain, sideslip=options.observer,
                           speed=options.speed, max_extensions=options.max_extensions,
                           workers=options.workers or default_workers(),
                           progress=not options.quiet and sys.stderr.isatty(),
                           checkpoint=checkpoint)
    elapsed = time.perf_counter() - started
    table = format_tuning_table(run)
    print(table)
    table_file = os.path.join(options.out, "tune_table.txt")
    with open(table_file, "w", encoding="utf-8") as stream:
        stream.write(table + "\n")
    presets_file = os.path.join(options.out, "tuned_presets.json")
    write_json_atomic(run.to_json(), presets_file)
    written = [table_file, presets_file]
    if options.write_presets:
        write_json_atomic(run.to_json(), options.write_presets)
        written.append(options.write_presets)
    if not options.no_figure:
        from hitchtrack.plots import plot_tuning

        figure_file = os.path.join(options.out, "tune.png")
        plot_tuning(run).save(figure_file)
        written.append(figure_file)
    runs = sum(len(search.candidates) * len(search.per_path_rmse) for search in run.searches)
    print(f"\n{runs} runs in {elapsed:.1f} s (checkpoint {checkpoint}); wrote "
          + ", ".join(written))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
