"""Closed-loop runs on the default validation path (the claims of `hitchtrack compare`)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.compare import MOUNT_NAMES, compare

pytestmark = pytest.mark.slow

#: |true implement error| over the last 5 m of the final straight below which a run has
#: "converged" [m]; it must also still be decreasing there. (Backstepping's e_I settles over
#: ≈ 3/k_y = 20 m, the length of L3, so it is still a few cm off at the end.)
CONVERGED = 0.05


@pytest.fixture(scope="module")
def comparison():
    return compare()


@pytest.mark.parametrize("mount_name", MOUNT_NAMES)
@pytest.mark.parametrize("controller", ["backstepping", "predictive"])
def test_both_controllers_converge_for_every_mount(comparison, controller, mount_name):
    record = comparison.record(controller, mount_name)
    result = comparison.results[comparison.records.index(record)]
    assert record.status == "completed"
    tail = np.abs(result.trace.implement_error[
        result.trace.implement_s > comparison.path.length - 5.0])
    assert np.max(tail) < CONVERGED
    assert tail[-1] <= tail[0]


@pytest.mark.parametrize("mount_name", MOUNT_NAMES)
def test_predictive_beats_backstepping_in_median_and_worst_transition(comparison, mount_name):
    backstepping = comparison.record("backstepping", mount_name).summary
    predictive = comparison.record("predictive", mount_name).summary
    assert predictive.median < backstepping.median
    assert max(predictive.transition_max) < max(backstepping.transition_max)


def test_compare_command_writes_the_json_schema(tmp_path, capsys):
    out = tmp_path / "out"
    target = tmp_path / "out.json"
    assert main(["compare", "--out", str(out), "--json", str(target), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "t.p. max" in printed and "Median" in printed
    assert (out / "compare.png").stat().st_size > 10_000
    assert (out / "compare_table.txt").read_text().startswith("hitchtrack compare")
    runs = json.loads(target.read_text())["runs"]
    assert len(runs) == 8
    assert {(run["controller"], run["mount"]) for run in runs} == {
        (c, m) for c in ("backstepping", "predictive") for m in MOUNT_NAMES
    }
    for run in runs:
        assert isinstance(run["controller"], str)
        assert run["mount"] in MOUNT_NAMES
        for key in ("implement_forward", "implement_left", "speed", "median", "iqr", "rmse",
                    "max"):
            assert isinstance(run[key], float), key
        assert len(run["transition_max"]) == 5
        assert all(isinstance(value, float) for value in run["transition_max"])
        assert run["max"] >= max(run["transition_max"]) - 1e-12
        assert 0.0 <= run["median"] <= run["max"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["compare", "--observer", "oracle"], "--observer applies to --study"),
        (["simulate", "--controller", "backstepping", "--mount", "FL", "--horizon", "2"],
         "horizon applies to the predictive law"),
        (["simulate", "--controller", "predictive", "--implement", "9", "0"], "H5"),
        (["simulate", "--controller", "predictive", "--mount", "FL", "--path", "missing.csv"],
         "missing.csv"),
    ],
)
def test_command_line_errors_are_clear(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_simulate_command_writes_one_row_and_a_plot(tmp_path, capsys):
    target = tmp_path / "one.json"
    figure = tmp_path / "one.png"
    assert main(["simulate", "--controller", "predictive", "--mount", "rr", "--speed", "1.5",
                 "--json", str(target), "--plot", str(figure)]) == 0
    runs = json.loads(target.read_text())["runs"]
    assert len(runs) == 1 and runs[0]["mount"] == "RR" and runs[0]["speed"] == 1.5
    assert figure.stat().st_size > 10_000
    assert "completed" in capsys.readouterr().out
