"""``hitchtrack evaluate``: a CSV log and the example bag, end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.example_bag import EXAMPLE_ORIGIN
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.logs import PoseLog, write_pose_csv
from hitchtrack.models.frames import body_point
from hitchtrack.params import mount
from hitchtrack.paths import validation_path

#: Projection of a point lying on the path [m].
ON_PATH = 1e-7


def exact_validation_log(name: str, lateral: float = 0.0) -> PoseLog:
    """Rear-axle poses of a robot whose implement ``name`` drives ``lateral`` m left of the path."""
    path = validation_path()
    implement = mount(name)
    s = np.arange(0.0, path.length + 1e-9, 0.1)
    point = path.position(s, lateral)
    heading = np.asarray(path.heading_at(s))
    rear_x, rear_y = body_point(point[:, 0], point[:, 1], np.cos(heading), np.sin(heading),
                                -implement.forward, -implement.left)
    return PoseLog(s, rear_x, rear_y, heading)


@pytest.mark.slow
def test_a_csv_log_gives_the_table_the_figure_and_the_json(tmp_path, capsys):
    log_file = tmp_path / "run.csv"
    write_pose_csv(exact_validation_log("FL", lateral=0.05), log_file)
    out = tmp_path / "out"
    status = main(["evaluate", str(log_file), "--path", "validation", "--mount", "FL",
                   "--out", str(out), "--json", str(tmp_path / "run.json"),
                   "--plot", str(tmp_path / "run.png"), "--quiet"])
    printed = capsys.readouterr().out
    assert status == 0
    assert "Median" in printed and "recorded" in printed and "1st t.p. max (L1→C1)" in printed
    assert (out / "evaluate_table.txt").read_text(encoding="utf-8").strip() in printed
    assert (tmp_path / "run.png").stat().st_size > 10_000
    document = json.loads((tmp_path / "run.json").read_text(encoding="utf-8"))
    row = document["runs"][0]
    assert row["mount"] == "FL" and row["status"] == "completed"
    for field in ("median", "rmse", "max"):
        assert row[field] == pytest.approx(0.05, abs=ON_PATH)
    assert all(value == pytest.approx(0.05, abs=ON_PATH) for value in row["transition_max"])
    assert document["frame"] is None and document["path"]["name"] == "validation"


def test_a_lat_lon_log_needs_the_origin_of_a_metric_path(tmp_path, capsys):
    log_file = tmp_path / "run.csv"
    origin = LocalFrame(*EXAMPLE_ORIGIN)
    write_pose_csv(exact_validation_log("RR"), log_file, frame=origin)
    arguments = ["evaluate", str(log_file), "--path", "validation", "--implement", "-2", "-0.5",
                 "--out", str(tmp_path), "--no-figure", "--json", str(tmp_path / "run.json")]
    assert main(arguments) == 2
    assert "--origin LAT LON" in capsys.readouterr().err
    assert main([*arguments, "--origin", *map(str, EXAMPLE_ORIGIN)]) == 0
    document = json.loads((tmp_path / "run.json").read_text(encoding="utf-8"))
    assert document["frame"]["latitude"] == EXAMPLE_ORIGIN[0]
    assert document["runs"][0]["max"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize(("arguments", "message"), [
    (["--path", "validation", "--mount", "FL"], "evaluate needs LOG"),
    (["LOG", "--mount", "FL"], "evaluate needs --path"),
    (["LOG", "--path", "validation"], "--mount M or --implement"),
    (["LOG", "--path", "evaluation", "--mount", "FL"], "give one path"),
    (["LOG", "--path", "validation", "--mount", "FL", "--origin", "45", "3"],
     "--origin applies to latitude/longitude logs"),
    (["LOG", "--path", "validation", "--mount", "FL", "--pose-topic", "/odom"],
     "pose_topic applies to ROS 2 bags"),
])
def test_bad_evaluate_arguments_are_clear_errors(tmp_path, capsys, arguments, message):
    log_file = tmp_path / "run.csv"
    write_pose_csv(exact_validation_log("FL"), log_file)
    arguments = [str(log_file) if item == "LOG" else item for item in arguments]
    assert main(["evaluate", *arguments, "--out", str(tmp_path), "--no-figure"]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_the_example_bag_evaluates_as_the_readme_says(tmp_path, capsys, storage):
    bag = tmp_path / "example-run"
    assert main(["evaluate", "--example-bag", str(bag), "--storage", storage]) == 0
    hint = capsys.readouterr().out.strip().splitlines()[-1]
    command = hint.split("hitchtrack ", 1)[1].split()
    assert command[:2] == ["evaluate", str(bag)]
    assert main([*command, "--out", str(tmp_path / "out"), "--json",
                 str(tmp_path / "run.json")]) == 0
    printed = capsys.readouterr().out
    assert "skipped: 5 no fix" in printed
    document = json.loads((tmp_path / "run.json").read_text(encoding="utf-8"))
    assert (document["pose_topic"], document["heading_topic"]) == ("/gnss/fix", "/gnss/heading")
    row = document["runs"][0]
    assert row["status"] == "completed" and row["mount"] == "RR"
    # The simulated run's own median (hitchtrack simulate --controller predictive --mount RR)
    # is about 3 cm; RTK noise of 2 cm keeps it within a few centimetres.
    assert 0.0 < row["median"] < 0.08
    assert (tmp_path / "out" / "evaluate.png").exists()
    assert main(["evaluate", "--example-bag", str(bag)]) == 2
    assert "exists already" in capsys.readouterr().err
