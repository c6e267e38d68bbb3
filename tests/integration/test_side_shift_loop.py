"""The side-shift frame in the one environment step: geometry, limits, both engines.

A robot carrying a frame is one more plant of the step (``"<robot>+side-shift"``); these
tests check that the truth's implement is the shifted one, that the frame's stroke, rate and
dead zone hold in closed loop, that a frame held at q = 0 changes no number, and that the
scalar and batch engines give the same shift runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.controllers.registry import make_controller
from hitchtrack.controllers.side_shift import (
    CoordinatedShiftParams,
    ShiftController,
    ToolSteerParams,
)
from hitchtrack.experiments.running.runs import (
    EFFORT_FIELDS,
    SHIFT_EFFORT_FIELDS,
    RunOutcome,
    RunSpec,
    simulate_many,
)
from hitchtrack.models.side_shift import SIDE_SHIFTS, SideShiftParams
from hitchtrack.observers import make_sideslip
from hitchtrack.params import MOUNTS, TOOLS
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation import PoseSensor, Scenario, simulate
from hitchtrack.simulation.batch import simulate_batch

pytestmark = pytest.mark.slow

PATH = Path.from_segments([Straight(10.0), Arc(radius=7.0, angle=0.9),
                           Arc(radius=-8.0, angle=0.7), Straight(8.0)])
#: A frame that saturates: ±3 cm at 2 cm/s, a 1 cm dead zone.
TIGHT = SideShiftParams(stroke=0.03, max_rate=0.02, time_constant=0.1, deadband=0.01)


def _scenario(mount: str = "RR", **changes) -> Scenario:
    return Scenario(path=PATH, implement=MOUNTS[mount], speed=1.5, **changes)


def _run(scenario: Scenario, name: str | None, params: object = None,
         sideslip: str = "observer"):
    controller = make_controller("preview", scenario.implement, vehicle=scenario.model_vehicle,
                                 path=PATH)
    shift = None
    if name is not None:
        shift = ShiftController(name, implement=scenario.implement,
                                shift=scenario.side_shift, path=PATH, params=params,
                                vehicle=scenario.model_vehicle)
    result = simulate(scenario, controller, shift=shift,
                      sideslip=make_sideslip(sideslip, vehicle=scenario.model_vehicle))
    return controller, result


def test_a_shift_of_q_moves_the_true_implement_by_q_sideways_in_the_robot_frame():
    scenario = _scenario(plant="dynamic", side_shift=SIDE_SHIFTS["wide"])
    _, result = _run(scenario, "tool-steer", ToolSteerParams(proportional_gain=2.0))
    trace, control = result.trace, result.control
    assert control.shift is not None and np.abs(control.shift).max() > 0.01
    # The trace's rows at the ticks (one per plant step, the tick times among them).
    rows = np.searchsorted(trace.time, control.time)
    assert np.allclose(trace.time[rows], control.time, atol=EXACT)
    dx = trace.implement_x[rows] - trace.rear_x[rows]
    dy = trace.implement_y[rows] - trace.rear_y[rows]
    cos, sin = np.cos(trace.heading[rows]), np.sin(trace.heading[rows])
    forward = cos * dx + sin * dy
    left = -sin * dx + cos * dy
    np.testing.assert_allclose(forward, scenario.implement.forward, rtol=0, atol=EXACT)
    np.testing.assert_allclose(left - scenario.implement.left, control.shift, rtol=0,
                               atol=EXACT)


@pytest.mark.parametrize("plant", ["kinematic", "dynamic"])
def test_a_frame_held_centred_changes_no_number(plant):
    tool = TOOLS["weeder"] if plant == "dynamic" else None
    extra = {"tool": tool} if tool is not None else {}
    base = _scenario(plant=plant, sensor=PoseSensor(0.02, 0.0035), seed=5, **extra)
    framed = _scenario(plant=plant, sensor=PoseSensor(0.02, 0.0035), seed=5,
                       side_shift=SIDE_SHIFTS["hoe"], **extra)
    _, alone = _run(base, None)
    _, held = _run(framed, None)
    assert held.control.shift is not None and np.all(held.control.shift == 0.0)
    for name in ("time", "rear_x", "rear_y", "heading", "implement_error", "steering"):
        np.testing.assert_array_equal(getattr(held.trace, name), getattr(alone.trace, name))
    np.testing.assert_array_equal(held.control.steering_command,
                                  alone.control.steering_command)
    params = make_controller("preview", base.implement, path=PATH).params
    batch_alone, batch_held = simulate_batch([base, framed], [params, params],
                                             ["observer", "observer"])
    np.testing.assert_array_equal(batch_held.implement_error, batch_alone.implement_error)


def test_stroke_rate_and_dead_zone_hold_in_closed_loop():
    scenario = _scenario(plant="dynamic", side_shift=TIGHT)
    _, result = _run(scenario, "tool-steer",
                     ToolSteerParams(proportional_gain=5.0, integral_gain=5.0, deadband=0.0,
                                     rate_limit=1.0))
    q = result.control.shift
    command = result.control.shift_command
    assert q is not None and command is not None
    period = scenario.control_period
    assert np.abs(q).max() <= TIGHT.stroke + EXACT
    assert np.abs(command).max() == TIGHT.stroke  # the command is clipped to the stroke
    # and the frame settles within the dead zone of it
    assert np.abs(q).max() > 0.9 * (TIGHT.stroke - TIGHT.deadband)
    assert np.abs(np.diff(q)).max() <= TIGHT.max_rate * period * (1 + 1e-9)
    assert np.abs(np.diff(q)).max() > 0.9 * TIGHT.max_rate * period  # the rate binds too
    # Inside the dead zone at a tick, the frame does not move over it.
    target = np.clip(command[:-1], -TIGHT.stroke, TIGHT.stroke)
    still = np.abs(target - q[:-1]) <= TIGHT.deadband
    assert still.any() and (~still).any()
    np.testing.assert_array_equal(q[1:][still], q[:-1][still])


CASES = [("kinematic", "tool-steer", ToolSteerParams(), "none", "default"),
         ("dynamic", "tool-steer", ToolSteerParams(), "observer", "hoe"),
         ("dynamic", "coordinated", CoordinatedShiftParams(), "observer", "hoe"),
         ("dynamic", "coordinated", CoordinatedShiftParams(steering_share=0.3), "oracle",
          "default")]


def test_both_engines_agree_on_shift_runs():
    scenarios, shifts, sources, scalars = [], [], [], []
    for seed, (plant, name, params, source, frame) in enumerate(CASES):
        extra = {"tool": TOOLS["weeder"]} if plant == "dynamic" else {}
        scenario = _scenario("FL" if seed % 2 else "RR", plant=plant,
                             sensor=PoseSensor(0.02, 0.0035), seed=seed,
                             side_shift=SIDE_SHIFTS[frame], **extra)
        controller, result = _run(scenario, name, params, source)
        scenarios.append(scenario)
        shifts.append(params)
        sources.append(source)
        scalars.append((controller.params, result))
    batch = simulate_batch(scenarios, [item[0] for item in scalars], sources, shift=shifts)
    for (_, scalar), run in zip(scalars, batch):
        s = scalar.trace.implement_s
        inside = (s >= 0.0) & (s <= PATH.length)
        assert run.status == scalar.status == "completed"
        assert np.abs(run.implement_error - scalar.trace.implement_error[inside]).max() <= EXACT
        assert run.ticks is not None and scalar.control.shift is not None
        assert np.abs(run.ticks["shift"] - scalar.control.shift).max() <= EXACT
        assert np.abs(scalar.control.shift).max() > 1e-3  # the frame moved


def test_a_shift_controller_needs_a_frame():
    scenario = _scenario()
    controller = make_controller("preview", scenario.implement, path=PATH)
    with pytest.raises(ValueError, match="side_shift"):
        simulate_batch([scenario], [controller.params], ["none"], shift=[ToolSteerParams()])
    shift = ShiftController("tool-steer", implement=scenario.implement,
                            shift=SIDE_SHIFTS["default"], path=PATH)
    with pytest.raises(ValueError, match="side_shift"):
        simulate(scenario, controller, shift=shift)


def test_run_specs_carry_the_frame_and_the_shift_effort_on_both_engines():
    fixed = RunSpec(PATH, "shift", "preview", MOUNTS["RR"], speed=1.5, sideslip="observer",
                    tool="weeder", terrain="damp-grass", gnss_noise=(0.02, 0.0035), seed=2)
    held = dataclasses.replace(fixed, side_shift=SIDE_SHIFTS["default"])
    steered = dataclasses.replace(held, shift_controller="coordinated")
    assert fixed.key() != held.key() != steered.key()
    assert fixed.key() == RunSpec(PATH, "shift", "preview", MOUNTS["RR"], speed=1.5,
                                  sideslip="observer", tool="weeder", terrain="damp-grass",
                                  gnss_noise=(0.02, 0.0035), seed=2).key()
    assert isinstance(steered.shift_params, CoordinatedShiftParams)
    with pytest.raises(ValueError, match="side_shift"):
        dataclasses.replace(fixed, shift_controller="tool-steer")
    with pytest.raises(ValueError, match="unknown shift controller"):
        dataclasses.replace(held, shift_controller="none")
    specs = [fixed, held, steered]
    scalar = simulate_many(specs, engine="scalar")
    batch = simulate_many(specs, engine="batch")
    for one, other in zip(scalar, batch):
        for name in ("median", "max", *EFFORT_FIELDS, *SHIFT_EFFORT_FIELDS):
            first, second = getattr(one, name), getattr(other, name)
            assert (first is None) == (second is None), name
            if first is not None:
                assert abs(first - second) <= EXACT, name
    assert all(getattr(scalar[0], name) is None for name in SHIFT_EFFORT_FIELDS)
    assert scalar[1].shift_stroke_max == 0.0 and scalar[1].shift_travel == 0.0
    assert scalar[1].max == scalar[0].max  # held centred: the fixed implement's run
    assert 0.0 < scalar[2].shift_stroke_p95 <= scalar[2].shift_stroke_max <= 0.15
    assert scalar[2].shift_travel > 0.0
    assert RunOutcome.from_dict(scalar[2].to_dict()) == scalar[2]


#: The tracker's run against the scalar engine's: the same plant, sensors and controllers
#: (NoSideslip on both sides); the tracker finds the pose on the path by its own warm-started
#: projection, which agrees with the step's to round-off [m].
TRACKED_TOLERANCE = 1e-9


@pytest.mark.parametrize("plant, name, frame", [("kinematic", "tool-steer", "default"),
                                                ("kinematic", "coordinated", "default"),
                                                ("dynamic", "coordinated", "hoe")])
def test_the_tracker_drives_the_frame_as_the_scalar_engine_does(plant, name, frame):
    from hitchtrack.observers import NoSideslip
    from hitchtrack.runtime import Tracker
    from hitchtrack.simulation import simulate_tracked

    extra = {"tool": TOOLS["weeder"]} if plant == "dynamic" else {}
    scenario = _scenario(plant=plant, side_shift=SIDE_SHIFTS[frame], seed=3, **extra)
    _, direct = _run(scenario, name, sideslip="none")

    def shift() -> ShiftController:
        return ShiftController(name, implement=scenario.implement, shift=scenario.side_shift,
                               path=PATH, vehicle=scenario.model_vehicle)

    controller = make_controller("preview", scenario.implement,
                                 vehicle=scenario.model_vehicle, path=PATH)
    tracked = simulate_tracked(scenario, Tracker(PATH, controller, sideslip=NoSideslip(),
                                                 shift=shift()))
    assert tracked.result.status == direct.status == "completed"
    assert set(tracked.tracker.status.tolist()) == {"ok"}
    control = tracked.result.control
    assert control.shift_command is not None and direct.control.shift_command is not None
    np.testing.assert_allclose(control.shift_command, direct.control.shift_command, rtol=0,
                               atol=TRACKED_TOLERANCE)
    np.testing.assert_allclose(control.shift, direct.control.shift, rtol=0,
                               atol=TRACKED_TOLERANCE)
    np.testing.assert_allclose(tracked.result.trace.implement_error,
                               direct.trace.implement_error, rtol=0, atol=TRACKED_TOLERANCE)
    assert np.abs(control.shift).max() > 1e-3  # the frame moved
    # A tracker with a shift controller needs a frame to drive.
    with pytest.raises(ValueError, match="side_shift"):
        simulate_tracked(_scenario(plant=plant, **extra),
                         Tracker(PATH, controller, sideslip=NoSideslip(), shift=shift()))
