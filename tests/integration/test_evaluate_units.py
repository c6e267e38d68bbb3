"""``hitchtrack evaluate`` of logs a new user gets wrong: another frame, degrees, nanoseconds."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from test_evaluate_command import exact_validation_log

from hitchtrack.cli import main
from hitchtrack.experiments.analyses.evaluate import MAX_PATH_DISTANCE, PoseLog, evaluate_log
from hitchtrack.io.logs import LogUnitWarning, read_pose_csv, write_pose_csv
from hitchtrack.params import mount
from hitchtrack.paths import Path, Straight, validation_path


def _moved(log: PoseLog, **changes) -> PoseLog:
    values = {"time": log.time, "x": log.x, "y": log.y, "heading": log.heading}
    values.update(changes)
    return PoseLog(**values, source="run.csv")


def test_a_log_500_m_from_the_path_is_an_error_with_the_distance(tmp_path, capsys) -> None:
    log = exact_validation_log("RR")
    log_file = tmp_path / "far.csv"
    write_pose_csv(_moved(log, x=log.x + 500.0), log_file)
    arguments = ["evaluate", str(log_file), "--path", "validation", "--mount", "RR",
                 "--out", str(tmp_path), "--no-figure"]
    assert main(arguments) == 2
    err = capsys.readouterr().err
    assert f"0 of {log.samples} poses on the path 'validation'" in err
    assert "never comes closer than 4" in err  # about 490 m, whatever the path's shape
    assert "--origin LAT LON" in err
    # The same log where it belongs is evaluated.
    write_pose_csv(log, log_file)
    assert main(arguments) == 0


def test_a_log_just_within_reach_of_the_path_is_evaluated() -> None:
    path = Path.from_segments([Straight(30.0)])
    t = np.linspace(0.0, 30.0, 301)
    offset = 0.9 * MAX_PATH_DISTANCE
    log = PoseLog(t, t + 2.0, np.full_like(t, offset), np.zeros_like(t))
    run = evaluate_log(log, path, mount("RR"))
    assert run.summary.median == pytest.approx(offset - 0.5, abs=1e-9)


def test_headings_in_degrees_are_an_error_naming_the_convention(tmp_path, capsys) -> None:
    log = exact_validation_log("RR")
    log_file = tmp_path / "degrees.csv"
    write_pose_csv(_moved(log, heading=np.degrees(log.heading)), log_file)
    arguments = ["evaluate", str(log_file), "--path", "validation", "--mount", "RR",
                 "--out", str(tmp_path), "--no-figure"]
    assert main(arguments) == 2
    err = capsys.readouterr().err
    assert "headings reach 179.9 rad" in err and "they are probably degrees" in err
    assert "--heading-convention east-ccw-deg" in err
    assert main([*arguments, "--heading-convention", "east-ccw-deg"]) == 0


def test_unwrapped_headings_of_loops_are_a_warning_only(tmp_path) -> None:
    radius = 10.0
    t = np.linspace(0.0, 3 * 2 * math.pi * radius, 3000)  # three laps at 1 m/s
    heading = t / radius + math.pi / 2  # unwrapped: up to 6π + π/2
    file = tmp_path / "laps.csv"
    file.write_text("t,x,y,heading\n" + "".join(
        f"{a!r},{radius * math.cos(a / radius)!r},{radius * math.sin(a / radius)!r},{h!r}\n"
        for a, h in zip(t.tolist(), heading.tolist(), strict=True)))
    with pytest.warns(LogUnitWarning, match="unwrapped headings are fine, but if they are "
                                            "degrees, say so with --heading-convention "
                                            "east-ccw-deg"):
        log = read_pose_csv(file)
    np.testing.assert_allclose(np.cos(log.heading), np.cos(heading), atol=1e-9)


@pytest.mark.parametrize(("factor", "unit"), [(1e9, "ns"), (1e3, "ms")])
def test_times_in_nanoseconds_or_milliseconds_are_an_error(factor, unit) -> None:
    log = exact_validation_log("RR")
    scaled = _moved(log, time=log.time * factor)
    with pytest.raises(ValueError, match=rf"not seconds; in {unit} it would be a "
                                         rf"{log.duration:.4g} s run, a pose every 0.1 s"):
        evaluate_log(scaled, validation_path(), mount("RR"))


def test_a_log_in_seconds_passes_without_a_warning(tmp_path) -> None:
    file = tmp_path / "run.csv"
    write_pose_csv(exact_validation_log("FR"), file)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LogUnitWarning)
        run = evaluate_log(read_pose_csv(file), validation_path(), mount("FR"))
    assert run.summary.max == pytest.approx(0.0, abs=1e-6)
