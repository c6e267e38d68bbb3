"""The ``faults`` study end to end, and ``hitchtrack simulate --fault``."""

from __future__ import annotations

import json

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.faults import FAULT_CASES, RECOVERY_TOLERANCE
from hitchtrack.runtime import SupervisorParams

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("faults")
    assert main(["compare", "--study", "faults", "--out", str(out), "--workers", "2",
                 "--quiet"]) == 0
    for name in ("study_faults_table.txt", "study_faults.png", "study_faults.json"):
        assert (out / name).stat().st_size > 0
    return json.loads((out / "study_faults.json").read_text())


def _row(study, path, fault):
    (row,) = [row for row in study["runs"] if row["path"] == path and row["fault"] == fault]
    return row


def test_every_fault_runs_on_both_paths_and_no_command_is_nan(study):
    assert {(row["path"], row["fault"]) for row in study["runs"]} == {
        (path, fault) for path in ("validation", "field") for fault in FAULT_CASES}
    assert all(row["non_finite_commands"] == 0 for row in study["runs"])
    assert study["conditions"]["recovery_tolerance"] == RECOVERY_TOLERANCE


@pytest.mark.parametrize("path", ["validation", "field"])
def test_the_fault_free_run_completes_without_a_stop(study, path):
    row = _row(study, path, "none")
    assert row["status"] == "completed" and not row["stopped"]


@pytest.mark.parametrize("path", ["validation", "field"])
def test_a_dropout_shorter_than_the_dead_reckoning_time_rides_through(study, path):
    row = _row(study, path, "dropout 2 s")
    assert not row["stopped"] and row["status"] == "completed"
    assert row["degraded_ticks"] >= 19  # the 2 s at 10 Hz
    assert row["recovery_time"] is not None
    assert row["during_max"] <= row["reference_during_max"] + 0.05


@pytest.mark.parametrize("path", ["validation", "field"])
def test_a_longer_dropout_asks_for_a_stop(study, path):
    row = _row(study, path, "dropout 5 s")
    limit = SupervisorParams().dead_reckoning_time
    assert row["stopped"] and row["stop_reason"] == "localisation-lost"
    assert row["stop_time"] == pytest.approx(row["window"][0] + limit, abs=0.2)


@pytest.mark.parametrize("path", ["validation", "field"])
def test_outliers_are_rejected(study, path):
    row = _row(study, path, "outliers 1 m, 1/s")
    assert not row["stopped"]
    # 1 m jumps used as fixes would throw the implement far off; rejected, they cost little.
    assert row["during_max"] <= row["reference_during_max"] + 0.1


def test_simulate_with_faults_writes_the_stop_in_its_json(tmp_path):
    target = tmp_path / "run.json"
    assert main(["simulate", "--controller", "predictive", "--mount", "RR", "--quiet",
                 "--fault", "dropout:start=10,duration=6", "--json", str(target)]) == 0
    (row,) = json.loads(target.read_text())["runs"]
    assert row["status"] == "stopped"
    assert row["stop_reason"] == "localisation-lost"
    assert row["non_finite_commands"] == 0


def test_simulate_rejects_a_bad_fault(capsys):
    assert main(["simulate", "--controller", "predictive", "--mount", "RR", "--quiet",
                 "--fault", "dropout:length=2"]) == 2
    assert "unknown" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["lateral-servoing", "backstepping", "predictive",
                                  "pure-pursuit", "stanley"])
def test_every_controller_behind_the_tracker_drives_as_with_simulate(name):
    from hitchtrack.controllers.registry import make_controller
    from hitchtrack.observers import NoSideslip
    from hitchtrack.params import mount
    from hitchtrack.paths import validation_path
    from hitchtrack.runtime import Tracker
    from hitchtrack.simulation import Scenario, simulate, simulate_tracked

    path = validation_path()
    scenario = Scenario(path=path, implement=mount("FL"), plant="kinematic")
    direct = simulate(scenario, make_controller(name, mount("FL"), path=path))
    tracked = simulate_tracked(scenario, Tracker(path, make_controller(name, mount("FL"),
                                                                       path=path),
                                                 sideslip=NoSideslip()))
    assert tracked.result.status == direct.status == "completed"
    assert set(tracked.tracker.status.tolist()) == {"ok"}
    assert tracked.result.trace.implement_error == pytest.approx(direct.trace.implement_error,
                                                                 abs=1e-9)
