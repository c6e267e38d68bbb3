"""Identification of the actuator, the sensor offset and the wheelbase from drive logs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hitchtrack.experiments.analyses.identify import identify
from hitchtrack.io.drive_log import DriveLog, DriveLogError, read_drive_log, write_drive_log
from hitchtrack.models.actuator import actuator_response
from hitchtrack.robots import Robot, sample_robots

#: Relative accuracy of the identification on noise-free logs.
NOISE_FREE = 0.01

TIMES = np.arange(0.0, 120.0, 0.1)
# Curves, reversals and small weaves: a command history that excites the lag and dead zone.
COMMANDS = (0.25 * np.sin(2 * np.pi * TIMES / 40) + 0.1 * np.sign(np.sin(2 * np.pi * TIMES / 13))
            + 0.02 * np.sin(2 * np.pi * TIMES / 3))
UNDERSTEER = 0.03  # [rad s²/m]


def _log(robot: Robot, speed: np.ndarray, commands: np.ndarray = COMMANDS) -> DriveLog:
    measured = actuator_response(TIMES, commands, robot.actuator, initial=0.0)
    wheel = measured - robot.steering_offset
    yaw_rate = np.tan(wheel) / (robot.wheelbase / speed + UNDERSTEER * speed)
    zeros = np.zeros_like(TIMES)
    return DriveLog(TIMES, zeros, zeros, zeros, speed, commands, measured, yaw_rate,
                    source="synthetic")


@pytest.mark.slow
@pytest.mark.parametrize("robot", sample_robots(3, seed=11), ids=["r0", "r1", "r2"])
def test_noise_free_logs_give_the_robot_back_within_one_percent(robot):
    two_speeds = np.where(TIMES < 60.0, 0.7, 1.5)
    found = identify(_log(robot, two_speeds))
    for name in ("steering_time_constant", "steering_dead_time", "wheelbase"):
        assert getattr(found.robot, name) == pytest.approx(getattr(robot, name),
                                                           rel=NOISE_FREE), name
    for name in ("steering_deadband", "steering_offset"):  # small angles: 1 % of 1°
        assert getattr(found.robot, name) == pytest.approx(getattr(robot, name),
                                                           abs=NOISE_FREE * 0.0175), name
    assert found.notes["understeer"] == pytest.approx(UNDERSTEER, rel=NOISE_FREE)
    assert "wheelbase" not in found.excitation
    assert "steering_max_rate" in found.excitation  # no limit: the log cannot show one
    assert found.robot.steering_max_rate is None
    assert set(found.robot_file()["uncertainty"]) >= {"steering_time_constant", "wheelbase"}


@pytest.mark.slow
def test_a_rate_limit_is_found_when_the_log_reaches_it_and_one_speed_says_effective():
    robot = Robot(steering_time_constant=0.8, steering_dead_time=0.1, steering_max_rate=0.08)
    found = identify(_log(robot, np.full_like(TIMES, 1.0)))
    assert found.robot.steering_max_rate == pytest.approx(0.08, rel=NOISE_FREE)
    assert found.robot.steering_time_constant == pytest.approx(0.8, rel=NOISE_FREE)
    # One speed: the wheelbase is the effective one, L + K v², and the log says so.
    assert found.robot.wheelbase == pytest.approx(robot.wheelbase + UNDERSTEER, rel=NOISE_FREE)
    assert found.notes["wheelbase_effective"] is True
    assert "two speeds" in found.excitation["wheelbase"]


def test_a_log_that_does_not_steer_says_so():
    still = np.zeros_like(TIMES)
    robot = Robot()
    log = dataclasses.replace(_log(robot, np.full_like(TIMES, 1.0), still),
                              yaw_rate=np.full_like(TIMES, np.nan))
    found = identify(log)
    assert "steering command spans only" in found.excitation["steering_time_constant"]
    assert "no gyro" in found.excitation["wheelbase"]
    assert found.robot.wheelbase == robot.wheelbase  # kept from the base robot


def test_drive_logs_round_trip_and_bad_logs_are_named(tmp_path):
    log = _log(Robot(), np.full_like(TIMES, 1.0))
    log = dataclasses.replace(log, yaw_rate=np.where(TIMES < 1.0, np.nan, log.yaw_rate))
    target = tmp_path / "drive.csv"
    write_drive_log(log, target)
    back = read_drive_log(target)
    for name in ("time", "speed", "steering_command", "steering"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
    np.testing.assert_array_equal(np.isnan(back.yaw_rate), np.isnan(log.yaw_rate))
    (tmp_path / "short.csv").write_text("t,x,y,heading\n0,0,0,0\n1,1,0,0\n")
    with pytest.raises(DriveLogError, match=r"short.csv: line 1: the header lacks \['speed'"):
        read_drive_log(tmp_path / "short.csv")
    text = target.read_text().splitlines()
    (tmp_path / "back.csv").write_text("\n".join([text[0], text[2], text[1]]) + "\n")
    with pytest.raises(DriveLogError, match=r"line 3: t = 0\.0 s does not follow"):
        read_drive_log(tmp_path / "back.csv")


@pytest.mark.slow
def test_the_identification_figure_shows_measured_and_predicted(tmp_path):
    from hitchtrack.plots import plot_identification

    robot = Robot(steering_dead_time=0.1)
    log = _log(robot, np.full_like(TIMES, 1.0))
    found = identify(log)
    handle = plot_identification(log, found)
    lines = handle.axes["steering"].get_lines()
    assert [line.get_label() for line in lines] == ["command", "measured", "identified actuator"]
    np.testing.assert_allclose(lines[2].get_ydata(), np.degrees(found.predicted_steering))
    handle.save(str(tmp_path / "identify.png"))
    assert (tmp_path / "identify.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_identify_command_writes_a_robot_file_the_model_option_reads(tmp_path, capsys):
    from hitchtrack.cli import main
    from hitchtrack.robots import load_robot

    robot = Robot(steering_time_constant=1.2, steering_dead_time=0.15)
    write_drive_log(_log(robot, np.full_like(TIMES, 1.0)), tmp_path / "drive.csv")
    status = main(["identify", str(tmp_path / "drive.csv"), "--json",
                   str(tmp_path / "model.json"), "--plot", str(tmp_path / "fit")])
    assert status == 0
    printed = capsys.readouterr().out
    assert "steering_dead_time" in printed and "not excited: steering_max_rate" in printed
    assert f"wrote {tmp_path / 'fit.png'}" in printed
    model = load_robot(tmp_path / "model.json")
    assert model.steering_time_constant == pytest.approx(1.2, rel=NOISE_FREE)
    assert model.steering_dead_time == pytest.approx(0.15, rel=NOISE_FREE)
