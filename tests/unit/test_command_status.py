"""Command.status: what a supervisor learns about a tick beyond the steering angle."""

from __future__ import annotations

import math

import pytest

from hitchtrack.controllers import (
    PREDICTIVE_PRESETS,
    Backstepping,
    LateralServoing,
    Predictive,
    PurePursuit,
    Stanley,
)
from hitchtrack.laws.commands import (
    COMMAND_STATUS_CODES,
    SINGULARITY_MARGIN,
    finish_command,
)
from hitchtrack.params import mount
from hitchtrack.paths import Path, Straight
from hitchtrack.types import COMMAND_STATUSES, Command, Observation


def _observation(**changes: object) -> Observation:
    values: dict[str, object] = dict(lateral_error=0.0, heading_error=0.0, curvature=0.0,
                                     curvature_ahead=0.0, speed=1.0, steering=0.0,
                                     arc_length=10.0)
    values.update(changes)
    return Observation(**values)  # type: ignore[arg-type]


def _closed_form(name: str):
    implement = mount("RR")
    if name == "predictive":
        return Predictive(PREDICTIVE_PRESETS["simulation"], implement=implement)
    if name == "backstepping":
        return Backstepping(implement=implement)
    return LateralServoing(implement=implement)


def test_codes_and_names_agree():
    assert tuple(COMMAND_STATUS_CODES) == COMMAND_STATUSES
    assert [COMMAND_STATUSES[code] for code in COMMAND_STATUS_CODES.values()] == list(
        COMMAND_STATUSES)


def test_finish_command_orders_the_statuses():
    assert finish_command(0.1, 0.5, False) == (0.1, False, COMMAND_STATUS_CODES["ok"])
    assert finish_command(0.9, 0.5, False) == (0.5, True, COMMAND_STATUS_CODES["saturated"])
    assert finish_command(0.9, 0.5, True) == (0.5, True, COMMAND_STATUS_CODES["singular"])
    for bad in (math.nan, math.inf, -math.inf):
        assert finish_command(bad, 0.5, True) == (0.0, True, COMMAND_STATUS_CODES["non-finite"])


def test_command_validates_and_derives_its_status():
    assert Command(0.1).status == "ok"
    assert Command(0.5, saturated=True).status == "saturated"
    assert Command(0.0, saturated=True, status="non-finite").status == "non-finite"
    with pytest.raises(ValueError, match=r"Command\.status"):
        Command(0.0, status="fine")


@pytest.mark.parametrize("name", ["predictive", "backstepping", "lateral-servoing"])
def test_on_the_path_the_status_is_ok(name):
    controller = _closed_form(name)
    command = controller.step(_observation(lateral_error=0.5))
    assert command.status == "ok"


@pytest.mark.parametrize("name", ["predictive", "backstepping", "lateral-servoing"])
def test_far_off_the_path_the_status_is_saturated(name):
    command = _closed_form(name).step(_observation(lateral_error=-4.0, heading_error=-0.5))
    assert command.saturated
    assert command.status == "saturated"


@pytest.mark.parametrize("name", ["predictive", "backstepping", "lateral-servoing"])
@pytest.mark.parametrize("heading", [math.pi / 2, -math.pi / 2 + 0.02, math.pi / 2 - 0.05])
def test_across_the_path_the_status_is_singular(name, heading):
    assert abs(math.cos(heading)) < SINGULARITY_MARGIN
    command = _closed_form(name).step(_observation(lateral_error=1.0, heading_error=heading))
    assert command.status == "singular"
    assert abs(command.steering) < 0.3  # the law commands ≈ 0 there: the reason for the flag


@pytest.mark.parametrize("name", ["predictive", "backstepping", "lateral-servoing"])
def test_next_to_the_centre_of_curvature_the_status_is_singular(name):
    # α = 1 − c y = 1 − 0.2 · 4.8 = 0.04.
    command = _closed_form(name).step(_observation(lateral_error=4.8, curvature=0.2,
                                                   curvature_ahead=0.2))
    assert command.status == "singular"


@pytest.mark.parametrize("name", ["predictive", "backstepping", "lateral-servoing"])
def test_beyond_the_centre_of_curvature_the_status_is_singular(name):
    # α = 1 − c y = 1 − 0.2 · 50 < 0: the law's steering is ≈ 0 there.
    command = _closed_form(name).step(_observation(lateral_error=50.0, curvature=0.2,
                                                   curvature_ahead=0.2))
    assert command.status == "singular"


@pytest.mark.parametrize(("name", "changes"), [
    ("predictive", dict(lateral_error=1e10, curvature_ahead=-1e300)),
    ("lateral-servoing", dict(lateral_error=1e300, sideslip_rear=1.5707963, curvature=0.1,
                              curvature_ahead=0.1)),
])
def test_an_overflowing_law_reports_non_finite(name, changes):
    # Finite observations whose law overflows to inf or NaN (the curvature ahead times the
    # huge error, tan of a sideslip near π/2 times a huge error).
    command = _closed_form(name).step(_observation(**changes))
    assert command.steering == 0.0
    assert command.saturated
    assert command.status == "non-finite"


def test_geometric_controllers_report_a_status():
    path = Path.from_segments([Straight(50.0)])
    for controller in (PurePursuit(implement=mount("FL"), path=path),
                       Stanley(implement=mount("FL"), path=path)):
        assert controller.step(_observation(lateral_error=-0.5)).status == "ok"
        far = controller.step(_observation(lateral_error=-3.0, heading_error=-1.2))
        assert far.saturated
        assert far.status == "saturated"
