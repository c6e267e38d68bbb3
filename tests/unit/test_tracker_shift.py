"""The tracker with a side-shift controller: its shift command is finite, within the stroke,
and held when the tracker cannot run it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitchtrack.controllers import Predictive
from hitchtrack.controllers.side_shift import ShiftController
from hitchtrack.models.side_shift import SIDE_SHIFTS
from hitchtrack.params import mount
from hitchtrack.paths import Path, Straight
from hitchtrack.runtime import Tracker

PATH = Path.from_segments([Straight(60.0)])
FRAME = SIDE_SHIFTS["default"]
#: The coordinated controller's command against the antenna's 3 cm: the path is straight, the
#: robot parallel to it and the fixes exact, so only round-off separates them [m].
ANTENNA_TOLERANCE = 1e-9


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


def _antenna_run(tracker: Tracker, antenna: list[object], offset: tuple[float, float] = (0, 0)
                 ) -> list[float]:
    """Shift commands of a robot driving the path with its RR implement on it (O at y = 0.5,
    I at y = 0) while the implement antenna reads 3 cm left of that, or ``antenna[k]`` says
    otherwise: ``"fix"`` (fresh), ``None`` (quiet), ``"stale"`` (a fix 1 s old), ``"nan"``."""
    commands = []
    for k, kind in enumerate(antenna):
        x, t = 5.0 + 0.1 * k, 0.1 * k
        position = (x - 2.0 + offset[0], 0.03 + offset[1])
        extra: dict[str, object] = {}
        if kind == "fix":
            extra = {"implement_position": position, "implement_time": t}
        elif kind == "stale":
            extra = {"implement_position": position, "implement_time": t - 1.0}
        elif kind == "nan":
            extra = {"implement_position": (math.nan, position[1])}
        command = tracker.step(x=x, y=0.5, heading=0.0, speed=1.0, steering=0.0, t=t,
                               yaw_rate=0.0, shift=0.0, **extra)
        assert command.status == "ok"
        commands.append(command.shift_command)
    return commands


def test_the_implement_antenna_steers_the_frame_and_falls_back_when_it_goes_quiet():
    # The antenna says the implement is 3 cm left: the frame moves 3 cm right. Quiet, stale
    # or not finite, the implement is where the pose and the frame sensor put it (on the
    # path): the frame goes back to the centre. Back, the antenna counts again at once.
    plan = ["fix"] * 10 + [None] * 5 + ["fix"] * 5 + ["stale"] * 5 + ["fix"] * 5 + ["nan"] * 5
    for offset in ((0.0, 0.0), (0.4, -0.2)):
        shift = ShiftController("coordinated", implement=mount("RR"), shift=FRAME, path=PATH)
        tracker = Tracker(PATH, Predictive(implement=mount("RR")), shift=shift,
                          implement_antenna=offset)
        commands = _antenna_run(tracker, plan, offset)
        expected = [0.0 if kind in (None, "stale", "nan") else -0.03 for kind in plan]
        np.testing.assert_allclose(commands, expected, atol=ANTENNA_TOLERANCE)


def test_the_implement_antenna_input_is_checked():
    shift = ShiftController("coordinated", implement=mount("RR"), shift=FRAME, path=PATH)
    for bad in ({"implement_antenna": (0.1,)}, {"implement_antenna": (math.nan, 0.0)},
                {"implement_timeout": 0.0}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            Tracker(PATH, Predictive(implement=mount("RR")), shift=shift, **bad)
    tracker = _tracker("coordinated")
    for position in ("fix", (1.0,), (1.0, 2.0, 3.0), (1e12, 0.0), object()):
        command = tracker.step(x=5.0, y=0.5, heading=0.0, speed=1.0, steering=0.0, t=0.0,
                               shift=0.0, implement_position=position)
        assert math.isfinite(command.shift_command) and command.status != "stop"
