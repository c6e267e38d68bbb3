"""AB lines, A+ lines, parallel rows and their command-line specs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import DISCRETE, EXACT
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io.path_specs import is_path_spec, parse_path_spec
from hitchtrack.paths import (
    Arc,
    LatLon,
    Path,
    PathError,
    Straight,
    a_plus_line,
    ab_line,
    rows,
)

#: WGS84 meridian radius of curvature at 45° [m] (a(1 − e²)/(1 − e² sin²φ)^1.5).
MERIDIAN_45 = 6367381.8156
#: Tangent plane against ellipsoid over ~100 m [m].
PLANE = 1e-3


def test_an_ab_line_runs_from_a_through_b_with_its_extension() -> None:
    line = ab_line((1.0, 2.0), (4.0, 6.0), extension=2.5)
    assert line.length == pytest.approx(5.0 + 5.0, abs=EXACT)
    np.testing.assert_allclose(line.position(0.0), [1.0 - 1.5, 2.0 - 2.0], atol=EXACT)
    np.testing.assert_allclose(line.position(line.length), [4.0 + 1.5, 6.0 + 2.0], atol=EXACT)
    assert float(line.heading_at(3.0)) == pytest.approx(math.atan2(4.0, 3.0), abs=EXACT)
    assert line.segments[0].name == "AB" and line.frame is None
    assert line.max_abs_curvature == 0.0


def test_a_geodetic_ab_line_due_north() -> None:
    line = ab_line(LatLon(44.9995, 3.0), LatLon(45.0005, 3.0))
    assert line.frame == LocalFrame(44.9995, 3.0)
    assert line.length == pytest.approx(MERIDIAN_45 * math.radians(0.001), abs=PLANE)
    assert float(line.heading_at(0.0)) == pytest.approx(math.pi / 2.0, abs=1e-6)
    shared = LocalFrame(45.0, 3.0)
    moved = ab_line(LatLon(44.9995, 3.0), LatLon(45.0005, 3.0), frame=shared)
    assert moved.frame is shared
    assert float(moved.position(0.0)[1]) == pytest.approx(
        -MERIDIAN_45 * math.radians(0.0005), abs=PLANE)


def test_an_a_plus_line_follows_its_heading() -> None:
    line = a_plus_line((10.0, -5.0), 2.0, 30.0, extension=1.0)
    assert line.length == pytest.approx(32.0, abs=EXACT)
    end = np.array([10.0, -5.0]) + 31.0 * np.array([math.cos(2.0), math.sin(2.0)])
    np.testing.assert_allclose(line.position(line.length), end, atol=EXACT)
    assert line.segments[0].name == "A+"


@pytest.mark.parametrize(("call", "message"), [
    (lambda: ab_line((0.0, 0.0), (0.0, 0.0)), r"0 m apart"),
    (lambda: ab_line((0.0, 0.0), LatLon(45.0, 3.0)),
     r"must both be \(x, y\) metres or both LatLon"),
    (lambda: ab_line((0.0, math.nan), (1.0, 0.0)), r"a\[1\] must be finite"),
    (lambda: ab_line((0.0, 0.0, 0.0), (1.0, 0.0)), r"a must be \(x, y\)"),
    (lambda: ab_line(LatLon(95.0, 3.0), LatLon(45.0, 3.0)), r"not a WGS84 point .*swapped"),
    (lambda: ab_line((0.0, 0.0), (1.0, 0.0), extension=-1.0), r"extension must be >= 0"),
    (lambda: a_plus_line((0.0, 0.0), 0.0, 0.0), r"length must be > 0"),
    (lambda: a_plus_line((0.0, 0.0), "north", 5.0), r"heading must be a number"),
    (lambda: rows(ab_line((0.0, 0.0), (1.0, 0.0)), 0.0, 2), r"spacing must be > 0"),
    (lambda: rows(ab_line((0.0, 0.0), (1.0, 0.0)), 1.0, 0), r"count must be an integer >= 1"),
    (lambda: rows(ab_line((0.0, 0.0), (1.0, 0.0)), 1.0, 2, side="up"), r"side must be one"),
    (lambda: rows(Path.from_segments([Arc(5.0, 1.0)]), 3.0, 3), r"row at 6 m folds: .*radius "
     r"at s = 0 m is 5 m"),
])
def test_bad_guidance_lines_raise_clear_errors(call, message: str) -> None:
    with pytest.raises(PathError, match=message):
        call()


@settings(max_examples=40, deadline=None)
@given(heading=st.floats(-math.pi, math.pi), spacing=st.floats(0.5, 12.0),
       count=st.integers(1, 6), side=st.sampled_from(["left", "right"]),
       alternate=st.booleans())
def test_rows_of_a_straight_line_are_exact_parallels(heading: float, spacing: float, count: int,
                                                     side: str, alternate: bool) -> None:
    line = a_plus_line((3.0, 4.0), heading, 50.0, frame=LocalFrame(45.0, 3.0))
    laid = rows(line, spacing, count, side=side, alternate=alternate)  # type: ignore[arg-type]
    assert len(laid) == count and laid[0] is line
    sign = 1.0 if side == "left" else -1.0
    for index, row in enumerate(laid):
        assert row.frame == line.frame and row.length == pytest.approx(50.0, abs=EXACT)
        s = np.linspace(0.0, row.length, 7)
        _, d = line.project_many(row.position(s))
        np.testing.assert_allclose(d, sign * spacing * index, atol=1e-9)
        reversed_row = alternate and index % 2 == 1
        expected = heading + (math.pi if reversed_row else 0.0)
        assert math.remainder(float(row.heading_at(0.0)) - expected, 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-12)


def test_rows_of_an_arc_have_the_radius_less_the_offset() -> None:
    radius = 20.0
    line = Path.from_segments([Straight(5.0), Arc(radius, math.pi / 2), Straight(5.0)])
    left, right = rows(line, 3.0, 2)[1], rows(line, 3.0, 2, side="right")[1]
    for row, offset in ((left, 3.0), (right, -3.0)):
        middle = row.length / 2.0
        assert float(row.curvature_at(middle)) == pytest.approx(1.0 / (radius - offset),
                                                                abs=DISCRETE)
        assert row.length == pytest.approx(10.0 + (radius - offset) * math.pi / 2, abs=DISCRETE)
    back = rows(line, 3.0, 2, alternate=True)[1]
    np.testing.assert_allclose(back.position(0.0), left.position(left.length), atol=1e-6)


# -- specs -------------------------------------------------------------------------------------

def test_specs_are_recognised_and_case_insensitive() -> None:
    assert is_path_spec("ab:1,2;3,4") and is_path_spec(" APlus-XY:0,0;90;length=3")
    assert not is_path_spec("fields/ab.csv") and not is_path_spec("abc:1")


def test_a_metric_a_plus_spec_takes_its_heading_clockwise_from_north() -> None:
    paths = parse_path_spec("aplus-xy:0,0;90;length=40;extension=2")
    line = paths["aplus"]
    assert line.frame is None and line.length == pytest.approx(44.0, abs=EXACT)
    assert float(line.heading_at(0.0)) == pytest.approx(0.0, abs=EXACT)  # 90° → east
    north = parse_path_spec("aplus-xy:0,0;0;length=10;name=up")["up"]
    assert float(north.heading_at(0.0)) == pytest.approx(math.pi / 2, abs=EXACT)


def test_a_geodetic_spec_builds_rows_in_its_frame() -> None:
    frame = LocalFrame(45.0, 3.0)
    paths = parse_path_spec("aplus:45,3;0;length=100;rows=3;spacing=6;side=right;"
                            "alternate=yes", frame=frame)
    assert list(paths) == ["aplus-1", "aplus-2", "aplus-3"]
    first, second, third = paths.values()
    assert all(path.frame is frame for path in paths.values())
    assert float(first.heading_at(0.0)) == pytest.approx(math.pi / 2, abs=1e-6)
    np.testing.assert_allclose(third.position(0.0), [12.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(second.position(0.0), [6.0, 100.0], atol=1e-6)
    ab = parse_path_spec("ab:44.9995,3;45.0005,3")["ab"]
    assert ab.length == pytest.approx(MERIDIAN_45 * math.radians(0.001), abs=PLANE)


@pytest.mark.parametrize(("spec", "message"), [
    ("ab:1,2", r"expected A;B after the prefix"),
    ("aplus:45,3", r"expected A;HEADING"),
    ("ab:45,3;45", r"B must be 'LAT,LON', got '45'"),
    ("ab-xy:0,zero;1,1", r"A y 'zero' is not a number"),
    ("ab-xy:0,0;1,inf", r"B y must be finite"),
    ("ab-xy:0,0;1,1;colour=red", r"option 'colour=red' is not one of"),
    ("ab-xy:0,0;1,1;rows=2;rows=3", r"option 'rows' is given twice"),
    ("ab-xy:0,0;1,1;length=5", r"length= applies to A\+ lines"),
    ("aplus-xy:0,0;90", r"an A\+ line needs length=M"),
    ("aplus:95,3;0;length=5", r"not a WGS84 point"),
    ("ab-xy:0,0;1,1;rows=2", r"rows=2 needs spacing=M"),
    ("ab-xy:0,0;1,1;rows=two;spacing=3", r"rows='two' must be a whole number"),
    ("ab-xy:0,0;1,1;rows=5000;spacing=3", r"more than 1000"),
    ("ab-xy:0,0;1,1;spacing=3", r"spacing= need rows=N > 1"),
    ("ab-xy:0,0;1,1;rows=2;spacing=3;side=up", r"side='up' must be left or right"),
    ("ab-xy:0,0;1,1;rows=2;spacing=3;alternate=maybe", r"alternate='maybe' must be yes or no"),
    ("ab-xy:0,0;1,1;rows=2;spacing=-3", r"spacing must be > 0"),
])
def test_bad_specs_quote_the_spec(spec: str, message: str) -> None:
    with pytest.raises(PathError, match=message) as raised:
        parse_path_spec(spec)
    assert str(raised.value).startswith(f"path spec {spec!r}: ")
