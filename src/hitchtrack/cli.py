"""The ``hitchtrack [compare|simulate] …`` command: it parses arguments and calls the library.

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
    from hitchtrack.experiments.registry import CONTROLLERS, PARAMETER_SETS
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
    compare.add_argument("--params", choices=PARAMETER_SETS, default="field",
                         help="with --study: the paper's experimental Tables (field, default) or "
                         "hitchtrack's simulation-tuned values")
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
                          help="controller parameters: hitchtrack's simulation-tuned values "
                          "(default) or the paper's experimental Tables (field)")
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
                      parameter_set=options.params,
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

    started = time.perf_counter()
    comparison = compare(mounts=options.mounts, speed=options.speed,
                         progress=not options.quiet and sys.stderr.isatty())
    elapsed = time.perf_counter() - started
    title = (f"hitchtrack compare: validation path ({comparison.path.length:.1f} m), "
             f"{options.speed:g} m/s, wet soil (C = 7500 N/rad per axle), no sideslip observer")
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
        write_json_atomic(comparison.to_json(), options.json)
        written.append(options.json)
    print(f"\n{len(comparison.records)} runs in {elapsed:.1f} s; wrote " + ", ".join(written))
    return 0


def _simulate(options: argparse.Namespace) -> int:
    from dataclasses import replace

    from hitchtrack.experiments.compare import run_case
    from hitchtrack.experiments.registry import field_params, paper_params
    from hitchtrack.io.paths import read_path_csv
    from hitchtrack.io.results import write_json_atomic
    from hitchtrack.observers import make_sideslip
    from hitchtrack.params import ImplementPoint, mount, terrain, tool
    from hitchtrack.paths import validation_path
    from hitchtrack.simulation import PoseSensor

    implement = mount(options.mount) if options.mount else ImplementPoint(*options.implement)
    path = read_path_csv(options.path) if options.path else validation_path()
    chooser = field_params if options.params == "field" else paper_params
    params = chooser(options.controller, implement)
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


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
