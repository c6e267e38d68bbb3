"""Study ``limit`` on a reduced set: its rows, its targets and its table."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from hitchtrack.experiments.studies import limit_study
from hitchtrack.experiments.studies.limit_study import (
    LimitRow,
    LimitStudy,
    format_limit_table,
    limit_targets,
    run_limit_study,
)
from hitchtrack.params import MOUNTS
from hitchtrack.paths import evaluation_paths
from hitchtrack.plots import plot_limit_study


@pytest.fixture
def reduced(monkeypatch):
    """One evaluation path and two speeds, 1 m/s among them (a repeat of the paper runs)."""
    first = dict(list(evaluation_paths().items())[1:2])
    monkeypatch.setattr(limit_study, "evaluation_paths", lambda: first)
    monkeypatch.setattr(limit_study, "SPEEDS", (0.5, 1.0))
    return next(iter(first))


def _fake_bound(path, implement, speed):
    summary = SimpleNamespace(transition_max=(0.0001, math.nan), rmse=0.00005, max=0.0002)
    return SimpleNamespace(replay_summary=summary, solver=SimpleNamespace(status="Solve_Succeeded"))


@pytest.mark.slow
def test_the_study_runs_each_spec_once_and_reports_every_row(reduced, tmp_path):
    study = run_limit_study(controllers=("preview", "predictive"), bound_function=_fake_bound,
                            checkpoint=str(tmp_path / "runs.jsonl"))
    mounts = len(MOUNTS)
    assert len(study.select(condition="paper", controller="preview")) == 2 * mounts
    assert len(study.select(condition="rtk")) == 2 * mounts
    assert len(study.select(condition="speeds")) == 2 * mounts
    assert len(study.select(controller="limit")) == 2 * mounts
    # The completion count's 1 m/s runs are the paper runs, not a second simulation.
    for mount in MOUNTS:
        again = study.select(condition="speeds", path=reduced, mount=mount, speed=1.0)[0]
        paper = study.select(condition="paper", path=reduced, mount=mount,
                             controller="preview")[0]
        assert (again.rmse, again.worst_transition) == (paper.rmse, paper.worst_transition)
    # The checkpoint holds each distinct run once.
    lines = (tmp_path / "runs.jsonl").read_text().strip().splitlines()
    assert len(lines) == len({line for line in lines})
    names = [target.name for target in limit_targets(study)]
    assert len(names) == 4 and any("0.25" in name for name in names)
    table = format_limit_table(study)
    assert "targets:" in table and "limit" in table and reduced in table


def test_unknown_controllers_are_refused():
    with pytest.raises(ValueError, match="unknown controllers"):
        run_limit_study(controllers=("preview", "pid"))


def _row(condition, path, controller, mount, worst, status="completed"):
    return LimitRow(condition, path, controller, mount, 1.0, status, worst, worst / 3, worst)


def test_the_figure_marks_failed_runs_and_maps_the_ratios():
    rows = []
    for path in ("validation", "E02"):
        for mount in MOUNTS:
            rows.append(_row("paper", path, "preview", mount, 0.01))
            rows.append(_row("paper", path, "predictive", mount, 0.2))
    rows.append(_row("paper", "validation", "mpc", "RR", 5.0, status="diverged"))
    handle = plot_limit_study(LimitStudy(tuple(rows)))
    assert set(handle.axes) == {"paper", "ratio"}
    hatched = [patch for patch in handle.axes["paper"].patches if patch.get_hatch()]
    assert len(hatched) == 1 and hatched[0].get_height() == 5.0
    image = handle.axes["ratio"].images[0].get_array()
    np.testing.assert_allclose(image, 0.05)
    # Only the validation path: no ratio map.
    only = LimitStudy(tuple(row for row in rows if row.path == "validation"))
    assert "ratio" not in plot_limit_study(only).axes


def test_the_table_keeps_its_columns_for_long_names_and_failed_runs():
    rows = tuple(_row("paper", path, controller, mount, worst, status)
                 for path in ("validation", "E08-tightening-20-7")
                 for controller, worst, status in (("preview", 0.0051, "completed"),
                                                   ("mpc", 5.0093, "diverged"),
                                                   ("stanley", math.nan, "completed"))
                 for mount in MOUNTS)
    table = format_limit_table(LimitStudy(rows))
    lines = [line for line in table.splitlines() if line.startswith(("E08", "validation"))]
    assert lines and len({len(line) for line in lines}) == 1  # one width: columns line up
    assert all(line.startswith(("E08-tightening-20-7  ", "validation  ")) for line in lines)
    assert "diverged 5.0093" in table and "nan" not in table
