"""The paper's studies: rows, schema, and the claims that hold in hitchtrack's simulator."""

from __future__ import annotations

import json
import math

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.experiment_studies import STUDIES, run_study
from hitchtrack.paths import validation_path
from hitchtrack.simulation import Scenario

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
            # A count of the ticks whose solve failed; the paper's cases solve every tick.
            assert type(row["solver_failures"]) is int
            assert row["solver_failures"] == 0, (name, row.get("column"))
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


def _assert_predictive_beats_reactive_in_deviations(rows):
    for tool in ("weeder", "cultivator"):
        by_controller = {row["controller"]: row for row in rows if row["tool"] == tool}
        predictive = by_controller["predictive"]["section_max"]
        for baseline in ("lateral-servoing", "backstepping"):
            reactive = by_controller[baseline]["section_max"]
            for section in ("D1", "D2"):
                assert predictive[section] < reactive[section], (tool, baseline, section)


def test_field_predictive_beats_both_reactive_baselines_in_the_deviations(studies):
    _assert_predictive_beats_reactive_in_deviations(_rows(studies["field"]))


def test_rear_mpc_diverges_with_the_rear_mounts_and_the_predictive_law_does_not(studies):
    # The paper: "when the implement is positioned at the rear, the method fails to converge".
    # Measured (docs/studies.md): the MPC, with or without the actuator lag in its model,
    # completes with FL and diverges with RL and RR early in the first arc C1 (|e| > 5 m, the
    # divergence threshold) with no solver failure; the predictive law completes at the rear.
    path = validation_path()
    arc = next(segment for segment in path.segments if segment.name == "C1")
    status = {(row["group"], row["mount"]): row["status"] for row in _rows(studies["rear-mpc"])}
    assert status == {
        ("MPC", "FL"): "completed", ("MPC", "RL"): "diverged", ("MPC", "RR"): "diverged",
        ("MPC+actuator", "FL"): "completed", ("MPC+actuator", "RL"): "diverged",
        ("MPC+actuator", "RR"): "diverged",
        ("Predictive", "RL"): "completed", ("Predictive", "RR"): "completed",
    }
    for row in _rows(studies["rear-mpc"]):
        if row["status"] == "diverged":
            assert arc.start < row["end_abscissa"] < arc.end, row["column"]
            assert row["max"] > Scenario.divergence_threshold, row["column"]
        else:
            assert row["end_abscissa"] == pytest.approx(path.length, abs=0.1), row["column"]
            assert row["max"] < 1.0, row["column"]
        if row["controller"] == "mpc":
            assert row["solver_failures"] == 0, row["column"]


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


@pytest.fixture(scope="module")
def tuned():
    pytest.importorskip("casadi")
    return {name: run_study(name, parameter_set="tuned", workers=2)
            for name in ("methods", "field")}


def test_tuned_studies_use_the_shipped_presets(tuned):
    import dataclasses

    from hitchtrack.controllers.parameter_sets import tuned_params
    from hitchtrack.params import mount

    assert tuned["methods"].to_json()["parameter_set"] == "tuned"
    for row in _rows(tuned["methods"]):
        assert row["parameter_set"] == "tuned"
        expected = dataclasses.asdict(tuned_params(row["controller"], mount("FL")))
        assert row["params"] == expected


def test_tuned_predictive_has_smaller_peaks_and_spread_than_the_reactive_offset_laws(tuned):
    rows = {row["controller"]: row for row in _rows(tuned["methods"])}
    predictive = rows["predictive"]
    for baseline in ("lateral-servoing", "backstepping"):
        assert predictive["max"] < rows[baseline]["max"], baseline
        assert predictive["iqr"] < rows[baseline]["iqr"], baseline


def test_tuned_field_predictive_beats_both_reactive_baselines_in_the_deviations(tuned):
    _assert_predictive_beats_reactive_in_deviations(_rows(tuned["field"]))


def test_gnss_noise_is_seeded_and_recorded():
    first = run_study("ablation", gnss_noise=(0.02, 0.0035), seed=4)
    again = run_study("ablation", gnss_noise=(0.02, 0.0035), seed=4)
    other = run_study("ablation", gnss_noise=(0.02, 0.0035), seed=5)
    rows = _rows(first)
    assert all(row["gnss_noise"] == [0.02, 0.0035] and row["seed"] == 4 for row in rows)
    assert [row["median"] for row in rows] == [row["median"] for row in _rows(again)]
    assert [row["median"] for row in rows] != [row["median"] for row in _rows(other)]
    assert all(math.isfinite(row["median"]) for row in rows)
    with pytest.raises(ValueError, match="position_noise"):
        run_study("ablation", gnss_noise=(-0.1, 0.0))
