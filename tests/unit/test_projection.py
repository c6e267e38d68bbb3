"""hitchtrack.paths.projection: Newton from the hint against the table scan it short-cuts.

With a hint, :func:`project_point` first runs Newton iterations from the hint and keeps their
root only when it is certified to be the closest point of the window; otherwise it scans.
These tests check that its result equals the scan's (:func:`scan_point`, called directly)
on every piece type, near and far from the path, at piece boundaries and path ends, and on
paths that come back close to themselves, and that the short cut is actually taken.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.io import read_path_csv, write_path_csv
from hitchtrack.paths import Arc, Clothoid, Path, Straight, evaluation_paths
from hitchtrack.paths.projection import (
    HINT_CURVATURE_RATIO,
    HINT_PIECES_PER_ENTRY,
    _hint_newton,
    project_one,
    project_point,
    scan_one,
    scan_point,
)

#: Newton from the hint and the scan must agree to this, in s and in d [m].
AGREEMENT = 1e-12
#: The simulator's and the preview controller's search windows [m].
WINDOWS = (3.0, 5.0)


def certified(path: Path, x: float, y: float, hint: float, window: float) -> bool:
    """Whether the Newton iterations from ``hint`` are trusted (plain Python kernel)."""
    g = path.geometry
    return _hint_newton(g.pieces, g.poses, g.length, g.nodes, g.weights, x, y, hint,
                        hint - window, hint + window)[0]


def assert_matches_scan(path: Path, x: float, y: float, hint: float, window: float) -> None:
    """The compiled projection with a hint, and the Newton root from the hint wherever it is
    certified (also on paths that :func:`project_point` always scans), equal the compiled
    scan to :data:`AGREEMENT`."""
    g = path.geometry
    scan = scan_one(g, x, y, hint, window)
    fast = project_one(g, x, y, hint, window)
    trusted, s, d = _hint_newton(g.pieces, g.poses, g.length, g.nodes, g.weights, x, y, hint,
                                 hint - window, hint + window)
    for found in (fast, (s, d)) if trusted else (fast,):
        assert abs(found[0] - scan[0]) <= AGREEMENT, (found, scan)
        assert abs(found[1] - scan[1]) <= AGREEMENT, (found, scan)


segments = st.one_of(
    st.builds(Straight, st.floats(0.2, 20.0)),
    st.builds(Arc, st.one_of(st.floats(1.0, 50.0), st.floats(-50.0, -1.0)),
              st.floats(0.05, 3.0)),
    st.builds(Clothoid, st.floats(0.5, 20.0), st.floats(-0.8, 0.8), st.floats(-0.8, 0.8)),
)


def boundaries(path: Path) -> list[float]:
    """Abscissae of the path's piece starts and of its end [m]."""
    return [*path.geometry.pieces[0].tolist(), path.length]


@st.composite
def abscissa(draw: st.DrawFn, path: Path) -> float:
    """Anywhere on the extended path, or at a piece boundary or end (± a hair)."""
    if draw(st.booleans()):
        return draw(st.floats(-4.0, path.length + 4.0))
    return draw(st.sampled_from(boundaries(path))) + draw(st.floats(-1e-6, 1e-6))


hint_offsets = st.one_of(st.floats(-0.05, 0.05), st.floats(-2.9, 2.9))


@settings(max_examples=300, deadline=None)
@given(data=st.data(), parts=st.lists(segments, min_size=1, max_size=5),
       heading=st.floats(-math.pi, math.pi), offset=st.floats(-3.0, 3.0),
       hint_offset=hint_offsets, window=st.sampled_from(WINDOWS))
@pytest.mark.slow
def test_newton_from_the_hint_equals_the_scan_on_segment_paths(
        data: st.DataObject, parts: list, heading: float, offset: float, hint_offset: float,
        window: float) -> None:
    path = Path.from_segments(parts, start=(3.0, -7.0), start_heading=heading)
    s = data.draw(abscissa(path))
    x, y = path.position(s, offset)
    assert_matches_scan(path, float(x), float(y), s + hint_offset, window)


@settings(max_examples=150, deadline=None)
@given(s=st.floats(-3.0, 75.0), offset=st.floats(-2.5, 2.5), hint=st.floats(-3.0, 75.0),
       window=st.sampled_from(WINDOWS))
def test_a_path_coming_back_close_to_itself_keeps_the_scans_branch(
        s: float, offset: float, hint: float, window: float) -> None:
    """Ω turn: straights 1 m apart, the bulb crossing the window; any point, any hint."""
    path = omega_turn()
    x, y = path.position(s, offset)
    assert_matches_scan(path, float(x), float(y), hint, window)


def omega_turn() -> Path:
    """Out east at y = 0, a bulb of radius 2.5 m, back west at y = 1 m (as in test_paths)."""
    radius = 2.5
    angle = math.acos(1.0 - (2.0 * radius - 1.0) / (4.0 * radius))
    return Path.from_segments([Straight(20.0), Arc(-radius, angle),
                               Arc(radius, math.pi + 2.0 * angle), Arc(-radius, angle),
                               Straight(20.0)])


def test_the_omega_turn_is_built_as_intended() -> None:
    path = omega_turn()
    np.testing.assert_allclose(path.position(path.length), [0.0, 1.0], atol=AGREEMENT * 1e3)


def test_between_the_branches_each_hint_keeps_its_own_branch() -> None:
    path = omega_turn()
    back = path.length - 20.0
    for x in (2.0, 10.0, 18.0):
        s_out, s_back = x, back + (20.0 - x)
        for hint, expected, offset in ((s_out + 0.01, s_out, 0.4), (s_back - 0.01, s_back, 0.6)):
            assert certified(path, x, 0.4, hint, 3.0)
            found = project_one(path.geometry, x, 0.4, hint, 3.0)
            assert found == (pytest.approx(expected, abs=AGREEMENT),
                             pytest.approx(offset, abs=AGREEMENT))
            assert_matches_scan(path, x, 0.4, hint, 3.0)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), radius=st.floats(3.0, 30.0),
       offset=st.floats(-1.5, 1.5), hint_offset=hint_offsets, window=st.sampled_from(WINDOWS))
def test_newton_from_the_hint_equals_the_scan_on_sampled_paths(
        seed: int, radius: float, offset: float, hint_offset: float, window: float) -> None:
    rng = np.random.default_rng(seed)
    reference = Path.from_segments([Straight(8.0), Arc(radius, 1.5), Clothoid(8.0, 0.1, -0.1)])
    samples = reference.sample(0.5)
    noise = rng.normal(0.0, 0.01, (samples.s.size, 2))
    path = Path.from_points(np.column_stack((samples.x, samples.y)) + noise)
    for s in (*rng.uniform(-2.0, path.length + 2.0, 4), *rng.choice(boundaries(path), 2)):
        x, y = path.position(float(s), offset)
        assert_matches_scan(path, float(x), float(y), float(s) + hint_offset, window)


def test_newton_from_the_hint_equals_the_scan_on_a_path_read_from_a_file(
        tmp_path, rng: np.random.Generator) -> None:
    source = evaluation_paths()["E09-validation"]
    file = tmp_path / "path.csv"
    write_path_csv(source, file, spacing=0.5)
    path = read_path_csv(file)
    s = rng.uniform(-2.0, path.length + 2.0, 200)
    offsets = rng.uniform(-2.0, 2.0, 200)
    hints = s + rng.uniform(-0.05, 0.05, 200)
    xy = path.position(s, offsets)
    taken = 0
    for row in range(200):
        x, y = float(xy[row, 0]), float(xy[row, 1])
        assert_matches_scan(path, x, y, float(hints[row]), 3.0)
        taken += certified(path, x, y, float(hints[row]), 3.0)
    assert taken >= 150  # the short cut is the common case


def test_sampled_paths_are_scanned(rng: np.random.Generator) -> None:
    """Pieces as dense as the table: bounding the curvature would cost what the scan does."""
    path = evaluation_paths()["E15-sine-row"]
    g = path.geometry
    assert g.pieces.shape[1] > HINT_PIECES_PER_ENTRY * g.table.shape[1]
    s = rng.uniform(0.0, path.length, 20)
    xy = path.position(s, rng.uniform(-1.0, 1.0, 20))
    for row in range(20):
        x, y, hint = float(xy[row, 0]), float(xy[row, 1]), float(s[row]) + 0.02
        assert project_one(g, x, y, hint, 3.0) == scan_one(g, x, y, hint, 3.0)


@pytest.mark.parametrize("name", sorted(evaluation_paths()))
def test_near_the_path_the_newton_root_is_taken(name: str, rng: np.random.Generator) -> None:
    """On the evaluation paths, within 0.3 m and a step's hint, Newton's root is used."""
    path = evaluation_paths()[name]
    s = rng.uniform(0.0, path.length, 100)
    offsets = rng.uniform(-0.3, 0.3, 100)
    xy = path.position(s, offsets)
    for row in range(100):
        x, y = float(xy[row, 0]), float(xy[row, 1])
        hint = float(s[row]) + 0.02
        assert certified(path, x, y, hint, 3.0), (s[row], offsets[row])
        g = path.geometry
        found = _hint_newton(g.pieces, g.poses, g.length, g.nodes, g.weights, x, y, hint,
                             hint - 3.0, hint + 3.0)[1:]
        assert found == (pytest.approx(s[row], abs=1e-9), pytest.approx(offsets[row], abs=1e-9))
        assert_matches_scan(path, x, y, hint, 3.0)


def test_newton_matches_the_closed_form_projection_on_an_arc() -> None:
    radius = 10.0
    path = Path.from_segments([Arc(radius, 2.0)])  # centre (0, 10), start at the origin
    for angle, across in ((0.3, 0.5), (1.0, -2.0), (1.7, 3.0)):
        distance = radius - across
        point = (distance * math.sin(angle), radius - distance * math.cos(angle))
        assert certified(path, *point, radius * angle + 0.05, 3.0)
        s, d = project_one(path.geometry, *point, radius * angle + 0.05, 3.0)
        assert s == pytest.approx(radius * angle, abs=AGREEMENT * 10)
        assert d == pytest.approx(across, abs=AGREEMENT * 10)


def test_far_from_the_path_the_scan_decides() -> None:
    """Near the centre of curvature (|d|·κ above the ratio) the Newton root is not trusted."""
    radius = 2.0
    path = Path.from_segments([Straight(5.0), Arc(radius, math.pi), Straight(5.0)])
    centre = (5.0, radius)
    across = HINT_CURVATURE_RATIO * radius * 1.2
    for angle in (0.5, 1.5, 2.5):
        point = (centre[0] + (radius - across) * math.sin(angle),
                 centre[1] - (radius - across) * math.cos(angle))
        hint = 5.0 + radius * angle
        assert not certified(path, *point, hint, 3.0)
        assert project_one(path.geometry, *point, hint, 3.0) == scan_one(path.geometry, *point,
                                                                           hint, 3.0)
    assert not certified(path, *centre, 5.0 + radius, 3.0)  # every arc point is a foot


def test_beyond_the_ends_newton_follows_the_straight_extensions() -> None:
    path = Path.from_segments([Straight(10.0), Arc(5.0, math.pi / 2)])
    assert certified(path, -2.0, 0.3, 0.0, 3.0)
    assert project_one(path.geometry, -2.0, 0.3, 0.0, 3.0) == (pytest.approx(-2.0, abs=1e-15),
                                                               pytest.approx(0.3, abs=1e-15))
    end = path.position(path.length)
    x, y = float(end[0]) - 0.4, float(end[1]) + 2.0
    assert certified(path, x, y, path.length, 3.0)
    found = project_one(path.geometry, x, y, path.length, 3.0)
    assert found == (pytest.approx(path.length + 2.0, abs=AGREEMENT),
                     pytest.approx(0.4, abs=AGREEMENT))
    assert_matches_scan(path, x, y, path.length, 3.0)


def test_a_root_outside_the_window_falls_back_to_the_window_bound() -> None:
    path = Path.from_segments([Straight(100.0)])
    assert not certified(path, 50.0, 2.0, 10.0, 5.0)
    assert project_one(path.geometry, 50.0, 2.0, 10.0, 5.0) == (15.0, 2.0)


def test_a_window_narrower_than_the_table_step_still_projects() -> None:
    path = Path.from_segments([Straight(10.0)])  # table every 0.05 m
    for function in (project_one, scan_one):
        assert function(path.geometry, 5.02, 0.3, 5.02, 0.001) == (
            pytest.approx(5.02, abs=AGREEMENT), pytest.approx(0.3, abs=AGREEMENT))
        assert function(path.geometry, 5.03, 0.3, 5.02, 0.001)[0] == pytest.approx(5.021)


def test_the_plain_python_kernels_agree(rng: np.random.Generator) -> None:
    """Without numba the same kernels run as Python: Newton from the hint equals the scan."""
    path = Path.from_segments([Straight(4.0), Clothoid(6.0, 0.0, 0.3), Arc(3.0, 1.0)])
    g = path.geometry
    arrays = (g.pieces, g.poses, g.table, g.length, g.table_step, g.nodes, g.weights)
    s = rng.uniform(-2.0, path.length + 2.0, 40)
    xy = path.position(s, rng.uniform(-1.0, 1.0, 40))
    for row in range(40):
        x, y, hint = float(xy[row, 0]), float(xy[row, 1]), float(s[row]) + 0.03
        fast = project_point(*arrays, x, y, hint, True, 3.0)
        scan = scan_point(*arrays, x, y, hint, True, 3.0)
        np.testing.assert_allclose(fast, scan, rtol=0.0, atol=AGREEMENT)
        np.testing.assert_allclose(fast, project_one(g, x, y, hint, 3.0), rtol=0.0,
                                   atol=AGREEMENT)
