"""Plain `hitchtrack compare` (no `--study`) honours `--params`, `--gnss-noise` and `--seed`."""

from __future__ import annotations

import dataclasses
import json

import pytest

from hitchtrack.cli import main
from hitchtrack.controllers.parameter_sets import parameter_set_params
from hitchtrack.params import mount


def _compare(tmp_path, *flags):
    target = tmp_path / f"compare{len(list(tmp_path.iterdir()))}.json"
    argv = ["compare", "--mounts", "RR", "--out", str(tmp_path / "out"), "--json", str(target),
            "--no-figure", "--quiet", *flags]
    assert main(argv) == 0
    return json.loads(target.read_text())


@pytest.mark.parametrize("flags, parameter_set", [
    ((), "simulation"),
    (("--params", "simulation"), "simulation"),
    (("--params", "field"), "field"),
    (("--params", "tuned"), "tuned"),
])
def test_compare_runs_both_controllers_with_the_chosen_parameter_set(tmp_path, flags,
                                                                     parameter_set):
    document = _compare(tmp_path, *flags)
    assert document["parameter_set"] == parameter_set
    assert [row["controller"] for row in document["runs"]] == ["backstepping", "predictive"]
    for row in document["runs"]:
        expected = parameter_set_params(row["controller"], mount("RR"), parameter_set)
        assert row["params"] == dataclasses.asdict(expected)
        assert row["status"] == "completed"


def test_compare_field_parameters_change_the_runs(tmp_path):
    simulation = _compare(tmp_path)["runs"]
    field = _compare(tmp_path, "--params", "field")["runs"]
    assert [row["median"] for row in simulation] != [row["median"] for row in field]


def test_compare_gnss_noise_is_seeded_and_recorded(tmp_path):
    noise = ("--gnss-noise", "0.02", "0.0035")
    perfect = _compare(tmp_path)
    first = _compare(tmp_path, *noise, "--seed", "4")
    again = _compare(tmp_path, *noise, "--seed", "4")
    other = _compare(tmp_path, *noise, "--seed", "5")
    assert (perfect["gnss_noise"], perfect["seed"]) == (None, 0)
    assert (first["gnss_noise"], first["seed"]) == ([0.02, 0.0035], 4)
    medians = [[row["median"] for row in document["runs"]]
               for document in (perfect, first, again, other)]
    assert medians[1] == medians[2]
    assert medians[1] != medians[3]
    assert medians[1] != medians[0]


def test_compare_refuses_bad_gnss_noise(tmp_path, capsys):
    assert main(["compare", "--mounts", "RR", "--out", str(tmp_path), "--no-figure", "--quiet",
                 "--gnss-noise", "-0.1", "0.0"]) == 2
    assert "position_noise" in capsys.readouterr().err
