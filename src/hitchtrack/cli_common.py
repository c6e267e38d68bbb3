"""What the commands of :mod:`hitchtrack.cli` share: outputs, paths, robots, progress, workers.

Argument handling only; every default lives in the library.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__: list[str] = []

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
