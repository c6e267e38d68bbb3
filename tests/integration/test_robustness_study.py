"""``hitchtrack compare --study robustness --quick``: it runs, its rows add up, it resumes."""

from __future__ import annotations

import json
import math
import os

import pytest

from conftest import nonblank_lines
from hitchtrack.cli import main
from hitchtrack.experiments.analyses.identify import identify
from hitchtrack.experiments.studies.robustness import (
    QUICK_EVALUATION_PATHS,
    QUICK_SENSITIVITY_POINTS,
    drive_log_of,
    study_variants,
)
from hitchtrack.params import MOUNTS
from hitchtrack.robots import SENSITIVITY_FACTORS, sample_robots

pytestmark = pytest.mark.slow


def test_the_quick_study_runs_its_rows_add_up_and_it_resumes(tmp_path, capsys):
    out = str(tmp_path)
    robots = 2
    assert main(["compare", "--study", "robustness", "--quick", "--robots", str(robots),
                 "--out", out, "--quiet"]) == 0
    printed = capsys.readouterr().out
    document = json.load(open(os.path.join(out, "study_robustness.json"), encoding="utf-8"))
    assert os.path.getsize(os.path.join(out, "study_robustness.png")) > 0
    variants = [variant.label for variant in study_variants()]
    paths = 1 + QUICK_EVALUATION_PATHS
    assert document["conditions"]["variants"] == variants
    assert len(document["runs"]) == robots * len(variants) * paths * len(MOUNTS)
    assert len(document["identified"]) == robots
    rows = document["rows"]
    assert len(rows) == len(variants) * len(MOUNTS)
    for row in rows:
        assert row["runs"] == robots * paths
        runs = [run for run in document["runs"]
                if run["variant"] == row["variant"] and run["mount"] == row["mount"]]
        assert row["completed"] == sum(run["status"] == "completed" for run in runs)
        for metric in ("worst_transition", "median"):
            p50, p95, peak = (row[f"{metric}_{name}"] for name in ("p50", "p95", "max"))
            assert 0.0 <= p50 <= p95 <= peak
            assert peak == max(run[metric] for run in runs if run[metric] is not None)
    # The sensitivity curves: every factor, every point, the variants but the identified one.
    curves = document["sensitivity"]
    curve_variants = [label for label in variants if label != "preview-identified"]
    assert {point["factor"] for point in curves} == set(SENSITIVITY_FACTORS)
    assert len(curves) == (len(SENSITIVITY_FACTORS) * QUICK_SENSITIVITY_POINTS
                           * len(curve_variants) * len(MOUNTS))
    # The controller knowing the true robot does better than the nominal one on the lag curve.
    lag = [point for point in curves if point["factor"] == "steering_time_constant"
           and point["value"] == 2.0]
    worst = {label: max(p["worst_transition"] for p in lag if p["variant"] == label)
             for label in ("preview", "preview-true")}
    assert worst["preview-true"] < worst["preview"]
    # The targets are printed as OK / SLOW lines.
    assert "targets:" in printed
    assert any(line.strip().startswith(("[OK]", "[SLOW]")) for line in printed.splitlines())

    runs_file = os.path.join(out, "study_robustness_checkpoint.jsonl")
    identify_file = os.path.join(out, "study_robustness_checkpoint.identify.jsonl")
    runs_before = nonblank_lines(runs_file)
    assert nonblank_lines(identify_file) == robots
    assert main(["compare", "--study", "robustness", "--quick", "--robots", str(robots),
                 "--out", out, "--quiet", "--no-figure"]) == 0
    capsys.readouterr()
    # Everything came from the checkpoints: nothing ran again.
    assert nonblank_lines(runs_file) == runs_before
    assert nonblank_lines(identify_file) == robots
    again = json.load(open(os.path.join(out, "study_robustness.json"), encoding="utf-8"))
    assert again["rows"] == rows


def test_a_drive_at_two_speeds_separates_the_wheelbase_from_the_understeer():
    robot = sample_robots(1, 3)[0]
    one = identify(drive_log_of(robot, seed=0))
    two_log = drive_log_of(robot, seed=0, speeds=(0.7, 1.5))
    assert len(two_log) > len(drive_log_of(robot, seed=0, speeds=(1.5,)))
    two = identify(two_log)
    assert one.notes["wheelbase_effective"] and not two.notes["wheelbase_effective"]
    assert math.isfinite(two.notes["understeer"])
    # The actuator is the same robot's either way.
    assert two.robot.steering_time_constant == pytest.approx(robot.steering_time_constant,
                                                             rel=0.05)
