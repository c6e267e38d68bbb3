"""Bad input as a new user would try it: every case ends in a clear error or a sane answer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitchtrack.controllers import PurePursuit, Stanley
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.types import Observation


@pytest.fixture(scope="module")
def bend() -> Path:
    return Path.from_segments([Straight(10.0), Arc(10.0, 1.0), Straight(10.0)])


def _observation(**changes: object) -> Observation:
    values: dict[str, object] = dict(lateral_error=0.0, heading_error=0.0, curvature=0.0,
                                     speed=1.0, steering=0.0, arc_length=5.0)
    values.update(changes)
    return Observation(**values)  # type: ignore[arg-type]


# -- Path queries ------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_path_queries_reject_non_finite_abscissae(bend, bad):
    for method in (bend.position, bend.heading_at, bend.curvature_at, bend.segment_at):
        with pytest.raises(ValueError, match="s must be finite"):
            method(bad)
    for method in (bend.position, bend.heading_at, bend.curvature_at):
        with pytest.raises(ValueError, match=r"index \(1,\)"):
            method(np.array([1.0, bad]))
    with pytest.raises(ValueError, match="d must be finite"):
        bend.position(1.0, bad)


@pytest.mark.parametrize("point", [(math.nan, 0.0), (0.0, math.inf), (1e200, 0.0),
                                   (0.0, -1e300)])
def test_project_rejects_non_finite_and_absurd_points(bend, point):
    with pytest.raises(ValueError, match=r"Path\.project"):
        bend.project(point)
    with pytest.raises(ValueError, match=r"Path\.project"):
        bend.project(point, s_hint=1.0)
    with pytest.raises(ValueError, match="row 1"):
        bend.project_many([(0.0, 0.0), point])


@pytest.mark.parametrize("hint", [math.nan, 1e300, -1e300])
def test_project_rejects_absurd_hints(bend, hint):
    with pytest.raises(ValueError, match="s_hint"):
        bend.project((1.0, 0.0), s_hint=hint)


def test_project_of_large_but_sane_points_still_works(bend):
    far = bend.project((1e6, 0.0))
    assert far.s > bend.length
    assert math.isfinite(far.d)
    assert bend.project((5.0, 0.2), s_hint=5.0, window=1e300).s == pytest.approx(5.0)


# -- Path-aware controllers --------------------------------------------------------------------

@pytest.mark.parametrize("arc_length", [2.5e15, 1e18, 1e300, -1e300])
def test_pure_pursuit_ends_for_huge_abscissae(bend, arc_length):
    controller = PurePursuit(implement=mount("FL"), path=bend)
    command = controller.step(_observation(arc_length=arc_length))  # used to loop forever
    assert math.isfinite(command.steering)


@pytest.mark.parametrize("changes", [dict(lateral_error=1e200), dict(arc_length=1e300),
                                     dict(lateral_error=-1.7e308)])
def test_stanley_raises_value_error_for_huge_inputs(bend, changes):
    controller = Stanley(implement=mount("FL"), path=bend)
    with pytest.raises(ValueError, match=r"Path\.project"):
        controller.step(_observation(**changes))


def test_mpc_raises_value_error_for_huge_inputs(bend):
    pytest.importorskip("casadi")
    from hitchtrack.experiments.registry import make_controller

    controller = make_controller("mpc", mount("FL"), path=bend)
    with pytest.raises(ValueError, match=r"Path\.project"):
        controller.step(_observation(lateral_error=1e200))
