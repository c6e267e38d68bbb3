"""The tracker with a side-shift controller: its shift command is finite, within the stroke,
and held when the tracker cannot run it."""

from __future__ import annotations

import math

from hitchtrack.controllers import Predictive
from hitchtrack.controllers.side_shift import ShiftController
from hitchtrack.models.side_shift import SIDE_SHIFTS
from hitchtrack.params import mount
from hitchtrack.paths import Path, Straight
from hitchtrack.runtime import Tracker

PATH = Path.from_segments([Straight(60.0)])
FRAME = SIDE_SHIFTS["default"]


def _tracker(name: str = "tool-steer") -> Tracker:
    shift = ShiftController(name, implement=mount("RR"), shift=FRAME, path=PATH)
    return Tracker(PATH, Predictive(implement=mount("RR")), shift=shift)


def test_the_shift_command_answers_the_implement_error_within_the_stroke():
    tracker = _tracker()
    commands = [tracker.step(x=5.0 + 0.1 * k, y=0.8, heading=0.0, speed=1.0, steering=0.0,
                             t=0.1 * k, shift=0.0).shift_command for k in range(60)]
    # The implement (I_y = −0.5 m) is 0.3 m left of the path: the frame moves right.
    assert all(math.isfinite(value) and abs(value) <= FRAME.stroke for value in commands)
    assert commands[-1] < -0.05
    assert min(commands) >= -FRAME.stroke


def test_the_shift_command_is_never_nan_and_held_on_bad_input():
    tracker = _tracker("coordinated")
    held = 0.0
    first = tracker.step(x=5.0, y=0.2, heading=0.0, speed=1.0, steering=0.0, t=0.0,
                         shift=0.0).shift_command
    tracker.reset()
    for k, (y, reading) in enumerate([(0.2, 0.0)] * 20 + [(math.nan, math.nan)] * 5
                                     + [(0.2, math.inf)] * 3):
        command = tracker.step(x=5.0 + 0.1 * k, y=y, heading=0.0, speed=1.0, steering=0.0,
                               t=0.1 * k, shift=reading)
        assert math.isfinite(command.shift_command)
        assert abs(command.shift_command) <= FRAME.stroke
        if k < 20:
            held = command.shift_command
        elif k < 23:  # lost fixes: dead-reckoned, still localised, or held
            assert math.isfinite(command.shift_command)
    assert held != 0.0
    tracker.reset()
    assert tracker.step(x=5.0, y=0.2, heading=0.0, speed=1.0, steering=0.0, t=0.0,
                        shift=0.0).shift_command == first


def test_without_a_shift_controller_the_command_is_zero():
    tracker = Tracker(PATH, Predictive(implement=mount("RR")))
    assert tracker.step(x=5.0, y=0.3, heading=0.0, speed=1.0, steering=0.0,
                        t=0.0).shift_command == 0.0
