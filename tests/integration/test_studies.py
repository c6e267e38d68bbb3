"""The paper's studies: rows, schema, and the claims that hold in hitchtrack's simulator."""

from __future__ import annotations

import json
import math

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies import STUDIES, run_study

pytestmark = [pytest.mark.slow, pytest.mark.mpc]

#: Keys every study row carries beside the ``compare`` schema.
STUDY_KEYS = ("study", "observer", "terrain", "tool", "segment_median")
COMPARE_KEYS = ("controller", "mount", "implement_forward", "implement_left", "speed", "median",
                "iqr", "rmse", "max", "transition_max")


@pytest.fixture(scope="module")
def studies():
    pytest.importorskip("casadi")
    return {name: run_study(name, workers=2) for name in STUDIES}


def _rows(study):
    return study.to_json()["runs"]


@pytest.mark.parametrize("name", sorted(STUDIES))
def test_every_row_has_the_schema(studies, name):
    rows = _rows(studies[name])
    assert rows
    for row in rows:
        for key in (*COMPARE_KEYS, *STUDY_KEYS):
            assert key in row, key
        assert row["study"] == name
        assert row["observer"] in ("none", "observer", "oracle")
        if row["controller"] == "mpc":
            assert row["solver_failures"] >= 0
            assert 0.0 < row["solve_ms_median"] <= row["solve_ms_max"]
        if name == "field":
            assert set(row["section_max"]) == {"D1", "D2"}


def test_methods_runs_the_papers_four_methods_and_the_classic_baselines(studies):
    controllers = [row["controller"] for row in _rows(studies["methods"])]
    for name in ("lateral-servoing", "backstepping", "mpc", "predictive", "pure-pursuit",
                 "stanley"):
        assert name in controllers
    assert {row["mount"] for row in _rows(studies["methods"])} == {"FL"}
    assert all(row["terrain"] == "damp-grass" for row in _rows(studies["methods"]))


def test_ablation_observer_lowers_the_median_error_in_every_arc(studies):
    with_observer, without = _rows(studies["ablation"])
    assert (with_observer["observer"], without["observer"]) == ("observer", "none")
    for arc in ("C1", "C2", "C3"):
        assert with_observer["segment_median"][arc] < without["segment_median"][arc], arc


def test_field_predictive_beats_both_reactive_baselines_in_the_deviations(studies):
    rows = _rows(studies["field"])
    for tool in ("weeder", "cultivator"):
        by_controller = {row["controller"]: row for row in rows if row["tool"] == tool}
        predictive = by_controller["predictive"]["section_max"]
        for baseline in ("lateral-servoing", "backstepping"):
            reactive = by_controller[baseline]["section_max"]
            for section in ("D1", "D2"):
                assert predictive[section] < reactive[section], (tool, baseline, section)


def test_rear_mpc_reports_what_happens(studies):
    rows = [row for row in _rows(studies["rear-mpc"]) if row["controller"] == "mpc"]
    assert {row["mount"] for row in rows} == {"FL", "RL", "RR"}
    for row in rows:
        assert row["status"] in ("completed", "diverged", "timeout")
        assert math.isfinite(row["end_abscissa"])
    predictive = [row for row in _rows(studies["rear-mpc"]) if row["controller"] == "predictive"]
    assert all(row["status"] == "completed" for row in predictive)


def test_mounts_runs_the_predictive_law_on_the_four_mounts(studies):
    rows = _rows(studies["mounts"])
    assert [row["mount"] for row in rows] == ["FL", "FR", "RL", "RR"]
    assert all(row["controller"] == "predictive" and row["status"] == "completed"
               for row in rows)


def test_study_command_writes_table_figure_and_json(tmp_path, capsys):
    pytest.importorskip("casadi")
    target = tmp_path / "a.json"
    assert main(["compare", "--study", "ablation", "--out", str(tmp_path), "--json",
                 str(target), "--quiet", "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "Median during C2" in printed
    assert (tmp_path / "study_ablation.png").stat().st_size > 10_000
    data = json.loads(target.read_text())
    assert data["study"] == "ablation" and len(data["runs"]) == 2
