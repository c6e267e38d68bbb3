"""What the figures must show: the maxima, rows in one frame, one colour scale per statistic."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.experiments.studies.compare import Comparison, run_case
from hitchtrack.experiments.studies.simulation_studies import run_offsets_study
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight, training_paths
from hitchtrack.paths.ablines import ab_line, rows
from hitchtrack.plots import plot_comparison, plot_path_set
from hitchtrack.plots.paths import are_parallel_rows
from hitchtrack.plots.sweeps import plot_offsets_study

CURVED = Path.from_segments([Straight(6.0), Arc(8.0, 0.6), Straight(6.0)])


def test_the_box_plot_whiskers_reach_each_runs_max():
    # Long straights around one turn: the turn's peak lies far beyond 1.5 IQR of the errors.
    path = Path.from_segments([Straight(40.0), Arc(8.0, 0.6), Straight(40.0)])
    records, results = [], []
    for name in ("FL", "RR"):
        record, result = run_case(path, "backstepping", mount(name), speed=2.0)
        records.append(dataclasses.replace(record, extra={"group": "backstepping",
                                                          "column": name}))
        results.append(result)
    handle = plot_comparison(Comparison(path, tuple(records), tuple(results)))
    box = handle.axes["box"]
    tops = [float(np.max(line.get_ydata())) for line in box.lines]
    for record in records:
        # The whisker of the run ends at the table's max, within the axes.
        assert min(abs(top - record.summary.max) for top in tops) <= EXACT
        assert box.get_ylim()[1] >= record.summary.max


def test_parallel_rows_share_one_panel_and_other_sets_do_not():
    straight = {f"ab-{k + 1}": path
                for k, path in enumerate(rows(ab_line((0.0, 0.0), (0.0, 100.0)), 6.0, 8))}
    curved = {f"row-{k + 1}": path for k, path in enumerate(rows(CURVED, 3.0, 3))}
    for paths in (straight, curved):
        assert are_parallel_rows(paths)
        handle = plot_path_set(paths)
        assert list(handle.axes) == list(paths)
        assert len({id(ax) for ax in handle.axes.values()}) == 1
        ax = handle.axes[next(iter(paths))]
        low_x, high_x = ax.get_xlim()
        for path in paths.values():  # every row inside the one frame
            points = path.position(np.linspace(0.0, path.length, 11))
            assert np.all((points[:, 0] >= low_x) & (points[:, 0] <= high_x))
    assert not are_parallel_rows(training_paths())
    assert not are_parallel_rows({"one": CURVED})
    # The same line twice is not a set of rows.
    assert not are_parallel_rows({"a": CURVED, "b": CURVED})


def test_the_offsets_panels_share_one_colour_scale_per_statistic():
    gentle = Path.from_segments([Straight(10.0), Arc(radius=8.0, angle=0.6), Straight(10.0)])
    study = run_offsets_study(forward=(-1.0, 1.0), left=(0.0, 0.5), paths={"gentle": gentle},
                              horizon=2.0, baselines=("backstepping",))
    handle = plot_offsets_study(study)
    for statistic in ("median", "iqr"):
        norms = [(mesh.norm.vmin, mesh.norm.vmax)
                 for mesh in (handle.axes[f"{controller} {statistic}"].collections[0]
                              for controller in study.controllers)]
        assert len(set(norms)) == 1
        values = np.concatenate([np.ravel(study.grid(controller, statistic)[0])
                                 for controller in study.controllers])
        assert norms[0] == pytest.approx((np.nanmin(values), np.nanmax(values)), abs=EXACT)
