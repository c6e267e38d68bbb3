"""hitchtrack.paths: exact segment geometry, projection, extensions, sampled paths, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

from conftest import DISCRETE, EXACT
from hitchtrack.paths import (
    Arc,
    Clothoid,
    FrenetPoint,
    Path,
    PathError,
    SegmentSpan,
    Straight,
)

#: Relative accuracy asked of the fitted curvature of a sampled arc, away from its ends [1].
SAMPLED_CURVATURE_RTOL = 0.02
#: Noise added to the sampled straight line [m].
NOISE = 0.01


def clothoid_end_by_quad(
    length: float, c0: float, c1: float, heading: float = 0.0
) -> tuple[float, float, float]:
    """End pose of a clothoid from the origin, by adaptive quadrature."""
    slope = (c1 - c0) / length

    def theta(u: float) -> float:
        return heading + c0 * u + 0.5 * slope * u * u

    options = {"epsabs": 1e-13, "epsrel": 1e-12, "limit": 500}
    x = quad(lambda u: math.cos(theta(u)), 0.0, length, **options)[0]
    y = quad(lambda u: math.sin(theta(u)), 0.0, length, **options)[0]
    return x, y, theta(length)


def angle_gap(a: float, b: float) -> float:
    """|a − b| modulo 2π [rad]."""
    return abs(math.remainder(a - b, 2.0 * math.pi))


def u_turn(radius: float = 2.5, spacing: float = 1.0, straight: float = 20.0) -> Path:
    """Outbound straight east at y = 0, Ω turn, return straight west at y = ``spacing``."""

    def build(angle: float) -> Path:
        return Path.from_segments(
            [
                Straight(straight, name="out"),
                Arc(-radius, angle, name="bulb-in"),
                Arc(radius, math.pi + 2.0 * angle, name="bulb"),
                Arc(-radius, angle, name="bulb-out"),
                Straight(straight, name="back"),
            ]
        )

    angle = brentq(lambda a: build(a).position(build(a).length)[1] - spacing, 0.1, 1.5)
    return build(angle)


# ----------------------------------------------------------------------------------------------
# Closed-form geometry
# ----------------------------------------------------------------------------------------------


def test_left_quarter_arc_ends_at_10_10_heading_north() -> None:
    path = Path.from_segments([Arc(10.0, math.pi / 2)])
    assert path.length == pytest.approx(5.0 * math.pi, abs=EXACT)
    np.testing.assert_allclose(path.position(path.length), [10.0, 10.0], atol=EXACT)
    assert path.heading_at(path.length) == pytest.approx(math.pi / 2, abs=EXACT)
    assert path.curvature_at(3.0) == pytest.approx(0.1, abs=EXACT)
    # Midpoint on the circle of centre (0, 10).
    np.testing.assert_allclose(
        path.position(path.length / 2),
        [10.0 * math.sin(math.pi / 4), 10.0 - 10.0 * math.cos(math.pi / 4)],
        atol=EXACT,
    )


def test_right_arc_turns_clockwise() -> None:
    path = Path.from_segments([Arc(-10.0, math.pi / 2)])
    np.testing.assert_allclose(path.position(path.length), [10.0, -10.0], atol=EXACT)
    assert path.heading_at(path.length) == pytest.approx(-math.pi / 2, abs=EXACT)
    assert path.curvature_at(1.0) == pytest.approx(-0.1, abs=EXACT)
    # A point 1 m to the left of a right turn is outside the circle.
    np.testing.assert_allclose(path.position(0.0, 1.0), [0.0, 1.0], atol=EXACT)


def test_straight_from_a_given_pose() -> None:
    path = Path.from_segments([Straight(7.5)], start=(1.0, 2.0), start_heading=math.pi / 6)
    assert path.length == 7.5
    expected = [1.0 + 7.5 * math.cos(math.pi / 6), 2.0 + 7.5 * math.sin(math.pi / 6)]
    np.testing.assert_allclose(path.position(7.5), expected, atol=EXACT)
    assert path.curvature_at(3.0) == 0.0
    assert path.heading_at(3.0) == pytest.approx(math.pi / 6, abs=EXACT)


@pytest.mark.parametrize(
    ("length", "c0", "c1", "heading"),
    [
        (20.0, 0.05, -0.3, 0.3),
        (10.0, 0.0, 0.2, 0.0),
        (100.0, 0.0, 0.5, -1.0),  # 25 rad of turning: many quadrature pieces
        (3.0, -2.0, 1.0, 2.0),
    ],
)
def test_clothoid_end_pose_matches_quadrature(
    length: float, c0: float, c1: float, heading: float
) -> None:
    path = Path.from_segments([Clothoid(length, c0, c1)], start_heading=heading)
    x, y, theta = clothoid_end_by_quad(length, c0, c1, heading)
    np.testing.assert_allclose(path.position(length), [x, y], atol=EXACT)
    assert angle_gap(path.heading_at(length), theta) <= EXACT
    assert path.curvature_at(length) == pytest.approx(c1, abs=EXACT)
    assert path.curvature_at(0.0) == pytest.approx(c0, abs=EXACT)


def test_clothoid_with_equal_curvatures_is_an_arc() -> None:
    clothoid = Path.from_segments([Clothoid(5.0, 0.2, 0.2)])
    arc = Path.from_segments([Arc(5.0, 1.0)])
    np.testing.assert_allclose(clothoid.position(5.0), arc.position(5.0), atol=EXACT)


def test_positions_are_continuous_at_segment_boundaries() -> None:
    path = Path.from_segments(
        [Straight(5.0), Clothoid(10.0, 0.0, 0.3), Arc(1 / 0.3, 2.0), Clothoid(7.0, 0.3, -0.2)],
        start=(1000.0, -500.0),
    )
    for span in path.segments[1:]:
        below = np.nextafter(span.start, -math.inf)
        gap = np.abs(path.position(span.start) - path.position(below)).max()
        assert gap <= 1e-12 * 1000.0
        assert abs(path.heading_at(span.start) - path.heading_at(below)) <= 1e-12


def test_heading_is_wrapped_and_curvature_sign_is_left_positive() -> None:
    path = Path.from_segments([Arc(5.0, 3.0 * math.pi)])
    heading = path.heading_at(np.linspace(0.0, path.length, 1001))
    assert np.all(heading > -math.pi)
    assert np.all(heading <= math.pi)
    assert path.heading_at(path.length) == pytest.approx(math.pi, abs=EXACT)
    assert path.heading_at(5.0 * 1.5 * math.pi) == pytest.approx(-math.pi / 2, abs=EXACT)


# ----------------------------------------------------------------------------------------------
# Vectorised evaluation and simple queries
# ----------------------------------------------------------------------------------------------


def test_shapes_of_scalar_and_array_queries() -> None:
    path = Path.from_segments([Straight(3.0), Arc(4.0, 1.0)])
    assert path.position(1.0).shape == (2,)
    assert path.position(np.array([1.0, 2.0, 5.0])).shape == (3, 2)
    assert path.position([1.0, 2.0], [0.5, -0.5]).shape == (2, 2)
    assert isinstance(path.heading_at(1.0), float)
    assert isinstance(path.curvature_at(1.0), float)
    assert path.heading_at(np.zeros(4)).shape == (4,)
    assert path.curvature_at(np.zeros((2, 3))).shape == (2, 3)


def test_lateral_offset_is_along_the_left_normal() -> None:
    path = Path.from_segments([Straight(10.0)], start_heading=math.pi / 2)  # heading north
    np.testing.assert_allclose(path.position(2.0, 1.5), [-1.5, 2.0], atol=EXACT)


def test_segment_names_kinds_and_lookup() -> None:
    path = Path.from_segments([Straight(2.0), Arc(5.0, 0.5, name="turn"), Clothoid(1.0, 0.2, 0.0)])
    assert path.segments == (
        SegmentSpan("S1", "straight", 0.0, 2.0),
        SegmentSpan("turn", "arc", 2.0, 4.5),
        SegmentSpan("S3", "clothoid", 4.5, 5.5),
    )
    assert path.segment_at(1.0) == "S1"
    assert path.segment_at(2.0) == "turn"  # boundaries belong to the segment starting there
    assert path.segment_at(5.5) == "S3"
    assert path.segment_at(-3.0) == "S1"
    assert path.segment_at(9.0) == "S3"
    assert path.max_abs_curvature == pytest.approx(0.2, abs=EXACT)


def test_transitions_of_line_arc_line_are_the_two_boundaries() -> None:
    path = Path.from_segments([Straight(10.0), Arc(8.0, 1.0), Straight(5.0)])
    assert path.transitions == pytest.approx((10.0, 18.0), abs=EXACT)


def test_transitions_include_slope_changes_and_skip_smooth_joins() -> None:
    path = Path.from_segments(
        [
            Straight(5.0),
            Straight(5.0),  # smooth join: no transition
            Clothoid(4.0, 0.0, 0.2),  # curvature continuous, slope jumps: transition at 10
            Arc(5.0, 1.0),  # slope jumps back to 0: transition at 14
            Arc(5.0, 1.0),  # same arc: no transition
        ]
    )
    assert path.transitions == pytest.approx((10.0, 14.0), abs=EXACT)


def test_sample_covers_the_path_with_at_most_the_spacing() -> None:
    path = Path.from_segments([Straight(1.0), Arc(2.0, 1.0)])
    samples = path.sample(0.07)
    assert samples.s[0] == 0.0
    assert samples.s[-1] == path.length
    assert np.diff(samples.s).max() <= 0.07 + EXACT
    np.testing.assert_allclose(
        np.column_stack((samples.x, samples.y)), path.position(samples.s), atol=EXACT
    )
    np.testing.assert_allclose(samples.curvature, path.curvature_at(samples.s), atol=EXACT)


# ----------------------------------------------------------------------------------------------
# Projection
# ----------------------------------------------------------------------------------------------


segment_strategy = st.one_of(
    st.builds(Straight, st.floats(0.5, 20.0)),
    st.builds(
        Arc,
        st.one_of(st.floats(2.0, 50.0), st.floats(-50.0, -2.0)),
        st.floats(0.1, 2.0),
    ),
    st.builds(Clothoid, st.floats(1.0, 20.0), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)),
)


@settings(max_examples=60, deadline=None)
@given(
    segments=st.lists(segment_strategy, min_size=1, max_size=4),
    heading=st.floats(-math.pi, math.pi),
    fraction=st.floats(0.0, 1.0),
    side=st.floats(-1.0, 1.0),
    hint_offset=st.floats(-1.0, 1.0),
)
def test_project_inverts_position(
    segments: list, heading: float, fraction: float, side: float, hint_offset: float
) -> None:
    path = Path.from_segments(segments, start=(3.0, -7.0), start_heading=heading)
    s = fraction * path.length
    max_offset = min(1.0, 0.4 / path.max_abs_curvature) if path.max_abs_curvature else 1.0
    d = side * max_offset
    found = path.project(path.position(s, d), s_hint=s + hint_offset)
    assert isinstance(found, FrenetPoint)
    assert found.s == pytest.approx(s, abs=EXACT)
    assert found.d == pytest.approx(d, abs=EXACT)
    s_many, d_many = path.project_many(path.position([s], [d]), s_hint=[s + hint_offset])
    assert s_many[0] == pytest.approx(s, abs=EXACT)
    assert d_many[0] == pytest.approx(d, abs=EXACT)


def test_project_many_matches_project_with_and_without_hints(rng: np.random.Generator) -> None:
    path = Path.from_segments([Straight(5.0), Clothoid(10.0, 0.0, 0.2), Arc(5.0, 1.0)])
    s = rng.uniform(-2.0, path.length + 2.0, 300)
    d = rng.uniform(-1.0, 1.0, 300)
    points = path.position(s, d)
    for hint in (None, s + 0.3):
        s_many, d_many = path.project_many(points, s_hint=hint)
        np.testing.assert_allclose(s_many, s, atol=EXACT)
        np.testing.assert_allclose(d_many, d, atol=EXACT)
        for index in range(0, 300, 37):
            single = path.project(points[index], None if hint is None else hint[index])
            assert single.s == pytest.approx(s_many[index], abs=EXACT)
            assert single.d == pytest.approx(d_many[index], abs=EXACT)


def test_robot_behind_the_start_gets_negative_abscissa() -> None:
    path = Path.from_segments([Straight(10.0), Arc(5.0, math.pi / 2)])
    for hint in (None, 0.0):
        found = path.project((-2.0, 0.3), s_hint=hint)
        assert found.s == pytest.approx(-2.0, abs=EXACT)
        assert found.d == pytest.approx(0.3, abs=EXACT)
    np.testing.assert_allclose(path.position(-2.0, 0.3), [-2.0, 0.3], atol=EXACT)
    assert path.heading_at(-2.0) == 0.0
    assert path.curvature_at(-2.0) == 0.0


def test_point_past_the_end_extends_the_end_tangent() -> None:
    path = Path.from_segments([Straight(10.0), Arc(5.0, math.pi / 2)])
    end = path.position(path.length)
    np.testing.assert_allclose(end, [15.0, 5.0], atol=EXACT)
    point = end + np.array([-0.4, 3.0])  # 3 m further north, 0.4 m to the left (west)
    for hint in (None, path.length):
        found = path.project(point, s_hint=hint)
        assert found.s == pytest.approx(path.length + 3.0, abs=EXACT)
        assert found.d == pytest.approx(0.4, abs=EXACT)
    np.testing.assert_allclose(path.position(path.length + 3.0, 0.4), point, atol=EXACT)
    assert path.heading_at(path.length + 3.0) == pytest.approx(math.pi / 2, abs=EXACT)
    assert path.curvature_at(path.length + 3.0) == 0.0
    assert path.curvature_at(path.length) == pytest.approx(0.2, abs=EXACT)


def test_u_turn_projects_to_the_branch_of_the_hint() -> None:
    path = u_turn(radius=2.5, spacing=1.0)
    back = path.segments[-1]
    np.testing.assert_allclose(path.position(back.start), [20.0, 1.0], atol=EXACT)
    assert angle_gap(path.heading_at(back.start), math.pi) <= EXACT
    assert back.start - 20.0 > 2.0 * 5.0  # the turn is longer than the search window
    for x in (2.0, 10.0, 18.0):
        s_out = x
        s_back = back.start + (20.0 - x)
        # On the return row, 0.1 m towards the outbound one (to the left of travel there).
        point = np.array([x, 0.9])
        on_back = path.project(point, s_hint=s_back + 0.5)
        assert on_back.s == pytest.approx(s_back, abs=EXACT)
        assert on_back.d == pytest.approx(0.1, abs=EXACT)
        on_out = path.project(point, s_hint=s_out - 0.5)
        assert on_out.s == pytest.approx(s_out, abs=EXACT)
        assert on_out.d == pytest.approx(0.9, abs=EXACT)
        assert path.project(point).s == pytest.approx(s_back, abs=EXACT)  # global: closest
        s_many, _ = path.project_many(np.array([point, point]), s_hint=[s_back, s_out])
        np.testing.assert_allclose(s_many, [s_back, s_out], atol=EXACT)


def test_project_outside_the_window_stops_at_the_window_bound() -> None:
    path = Path.from_segments([Straight(100.0)])
    found = path.project((50.0, 2.0), s_hint=10.0, window=5.0)
    assert found == (pytest.approx(15.0), pytest.approx(2.0))


def test_project_rejects_bad_window_and_hint() -> None:
    path = Path.from_segments([Straight(10.0)])
    with pytest.raises(ValueError, match="window"):
        path.project((1.0, 0.0), s_hint=1.0, window=0.0)
    with pytest.raises(ValueError, match="s_hint"):
        path.project((1.0, 0.0), s_hint=math.inf)
    with pytest.raises(ValueError, match="shape"):
        path.project_many(np.zeros(3))


# ----------------------------------------------------------------------------------------------
# Bad input
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Straight(0.0), r"Straight\.length must be > 0"),
        (lambda: Straight(-1.0), r"Straight\.length must be > 0"),
        (lambda: Straight(math.nan), r"Straight\.length must be finite"),
        (lambda: Straight("3"), r"Straight\.length must be a number"),
        (lambda: Arc(0.0, 1.0), r"Arc\.radius must be nonzero"),
        (lambda: Arc(math.inf, 1.0), r"Arc\.radius must be finite"),
        (lambda: Arc(5.0, 0.0), r"Arc\.angle must be > 0"),
        (lambda: Arc(5.0, -1.0), r"Arc\.angle must be > 0"),
        (lambda: Clothoid(0.0, 0.0, 0.1), r"Clothoid\.length must be > 0"),
        (lambda: Clothoid(1.0, math.nan, 0.1), r"Clothoid\.curvature_start must be finite"),
        (lambda: Straight(1.0, name=""), r"Straight\.name"),
    ],
)
def test_segment_validation(build, message: str) -> None:
    with pytest.raises(PathError, match=message):
        build()


def test_path_error_is_a_value_error() -> None:
    assert issubclass(PathError, ValueError)


def test_from_segments_errors() -> None:
    with pytest.raises(PathError, match="at least one segment"):
        Path.from_segments([])
    with pytest.raises(PathError, match="segment 2 must be a Straight, Arc or Clothoid"):
        Path.from_segments([Straight(1.0), 3.0])
    with pytest.raises(PathError, match="repeats the name 'a'"):
        Path.from_segments([Straight(1.0, name="a"), Straight(1.0, name="a")])
    with pytest.raises(PathError, match="start_heading must be finite"):
        Path.from_segments([Straight(1.0)], start_heading=math.nan)
    with pytest.raises(
        PathError,
        match=r"'S2' \(arc\) has curvature 0\.2 1/m at s = 3 m, sharper than "
        r"max_curvature = 0\.1 1/m",
    ):
        Path.from_segments([Straight(3.0), Arc(-5.0, 1.0)], max_curvature=0.1)
    with pytest.raises(PathError, match="max_curvature must be > 0"):
        Path.from_segments([Straight(1.0)], max_curvature=0.0)


def test_from_points_errors() -> None:
    with pytest.raises(PathError, match=r"at least 2 points.*got 1"):
        Path.from_points([[0.0, 0.0]])
    with pytest.raises(PathError, match=r"shape \(N, 2\).*\(3,\)"):
        Path.from_points([0.0, 1.0, 2.0])
    with pytest.raises(PathError, match=r"NaN or infinite values: row 2 = \(nan, 1\.0\)"):
        Path.from_points([[0.0, 0.0], [1.0, 0.0], [math.nan, 1.0]])
    with pytest.raises(PathError, match=r"row 1 = \(1\.0, inf\)"):
        Path.from_points([[0.0, 0.0], [1.0, math.inf], [2.0, 0.0]])
    with pytest.raises(PathError, match=r"repeats consecutive points: row 2 and row 3"):
        Path.from_points([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    with pytest.raises(PathError, match="zero total length"):
        Path.from_points([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]])
    with pytest.raises(PathError, match="smoothing must be finite and >= 0"):
        Path.from_points([[0.0, 0.0], [1.0, 0.0]], smoothing=-1.0)
    angles = np.linspace(0.0, math.pi, 40)
    arc = np.column_stack((4.0 * np.sin(angles), 4.0 - 4.0 * np.cos(angles)))
    with pytest.raises(
        PathError, match=r"curvature 0\.2\d* 1/m at s = [\d.]+ m, sharper than max_curvature = 0\.2"
    ):
        Path.from_points(arc, max_curvature=0.2)


# ----------------------------------------------------------------------------------------------
# Sampled paths
# ----------------------------------------------------------------------------------------------


def test_from_points_on_an_arc_recovers_its_curvature() -> None:
    radius = 10.0
    angles = np.arange(0.0, 2.0 * math.pi / 3, 0.5 / radius)  # a point every 0.5 m
    points = np.column_stack((radius * np.sin(angles), radius * (1.0 - np.cos(angles))))
    path = Path.from_points(points)
    assert path.segments == (SegmentSpan("S1", "sampled", 0.0, path.length),)
    assert path.length == pytest.approx(radius * angles[-1], rel=1e-3)
    s = np.linspace(2.0, path.length - 2.0, 200)
    np.testing.assert_allclose(path.curvature_at(s), 1.0 / radius, rtol=SAMPLED_CURVATURE_RTOL)
    xy = path.position(np.linspace(0.0, path.length, 300))
    np.testing.assert_allclose(np.hypot(xy[:, 0], xy[:, 1] - radius), radius, atol=DISCRETE)
    assert path.transitions == ()


def test_from_points_without_smoothing_interpolates() -> None:
    angles = np.linspace(0.0, 1.5, 16)
    points = np.column_stack((5.0 * np.sin(angles), 5.0 - 5.0 * np.cos(angles)))
    path = Path.from_points(points, smoothing=0.0)
    _, d = path.project_many(points)
    np.testing.assert_allclose(d, 0.0, atol=EXACT)


def test_from_points_on_a_noisy_line_is_straight(rng: np.random.Generator) -> None:
    x = np.arange(0.0, 40.0, 0.5)
    direction = math.atan2(1.0, 2.0)
    line = np.column_stack((x * math.cos(direction), x * math.sin(direction)))
    path = Path.from_points(line + rng.normal(0.0, NOISE, line.shape))
    samples = path.sample(0.1)
    assert np.abs(samples.curvature).max() < 0.05
    assert np.abs(samples.heading - direction).max() < 0.05
    distance_to_line = samples.y * math.cos(direction) - samples.x * math.sin(direction)
    assert np.abs(distance_to_line).max() < 3.0 * NOISE
    assert path.transitions == ()


def test_from_points_finds_the_transitions_of_a_sampled_line_arc_line() -> None:
    exact = Path.from_segments([Straight(20.0), Arc(5.0, math.pi / 2), Straight(20.0)])
    samples = exact.sample(0.25)
    path = Path.from_points(np.column_stack((samples.x, samples.y)))
    assert path.transitions == pytest.approx(exact.transitions, abs=0.1)
    assert path.length == pytest.approx(exact.length, abs=0.05)


def test_from_points_with_two_points_is_a_straight_line() -> None:
    path = Path.from_points([[1.0, 1.0], [4.0, 5.0]], name="row")
    assert path.length == pytest.approx(5.0, abs=EXACT)
    assert path.segment_at(2.0) == "row"
    assert path.max_abs_curvature == pytest.approx(0.0, abs=EXACT)
    found = path.project((4.0, 1.0))
    assert found.s == pytest.approx(3.0 * 0.6, abs=EXACT)
    assert found.d == pytest.approx(-3.0 * 0.8, abs=EXACT)


def test_from_points_keeps_precision_far_from_the_origin() -> None:
    angles = np.arange(0.0, 1.5, 0.05)
    local = np.column_stack((10.0 * np.sin(angles), 10.0 - 10.0 * np.cos(angles)))
    offset = np.array([500_000.0, 5_000_000.0])
    near = Path.from_points(local)
    far = Path.from_points(local + offset)
    s = np.linspace(0.0, 0.999 * near.length, 50)
    np.testing.assert_allclose(far.position(s) - offset, near.position(s), atol=1e-6)
    np.testing.assert_allclose(far.curvature_at(s), near.curvature_at(s), atol=1e-6)
