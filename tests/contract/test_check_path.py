"""hitchtrack.testing.check_path: passes on real paths, fails on broken ones."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitchtrack.paths import Arc, Clothoid, FrenetPoint, Path, Straight
from hitchtrack.testing import check_path


def _sampled_turn(noise: float, seed: int) -> Path:
    exact = Path.from_segments([Straight(15.0), Arc(-6.0, math.pi / 2), Straight(10.0)])
    samples = exact.sample(0.3)
    points = np.column_stack((samples.x, samples.y))
    points += np.random.default_rng(seed).normal(0.0, noise, points.shape)
    return Path.from_points(points)


def _u_turn() -> Path:
    return Path.from_segments(
        [
            Straight(20.0),
            Arc(-2.5, 0.8),
            Arc(2.5, math.pi + 1.6),
            Arc(-2.5, 0.8),
            Straight(20.0),
        ]
    )


PATHS = {
    "line-arc-line": lambda: Path.from_segments([Straight(10.0), Arc(8.0, 1.2), Straight(5.0)]),
    "right arc": lambda: Path.from_segments([Arc(-4.0, 2.0)], start_heading=-2.0),
    "clothoids": lambda: Path.from_segments(
        [Clothoid(8.0, 0.0, 0.25), Arc(4.0, 0.7), Clothoid(8.0, 0.25, -0.2), Straight(3.0)]
    ),
    "full turns": lambda: Path.from_segments([Arc(6.0, 3.0 * math.pi)]),
    "u-turn": _u_turn,
    "far from origin": lambda: Path.from_segments(
        [Straight(30.0), Arc(10.0, 1.0)], start=(512_345.6, 5_123_456.7), start_heading=2.5
    ),
    "sampled": lambda: Path.from_points(
        np.column_stack((np.linspace(0.0, 30.0, 61), 3.0 * np.sin(np.linspace(0.0, 6.0, 61))))
    ),
    "sampled noisy turn": lambda: _sampled_turn(noise=0.01, seed=1),
    "two points": lambda: Path.from_points([[0.0, 0.0], [3.0, 4.0]]),
}


@pytest.mark.parametrize("name", sorted(PATHS))
def test_check_path_passes(name: str) -> None:
    check_path(PATHS[name](), seed=3)


def _wrap(angle):
    return math.pi - np.mod(math.pi - np.asarray(angle, dtype=float), 2.0 * math.pi)


def _scalar_or_array(value, like):
    return float(value) if np.ndim(like) == 0 else value


class OffsetHeading(Path):
    """Heading 0.01 rad off (properly wrapped): disagrees with the positions."""

    def heading_at(self, s):
        return _scalar_or_array(_wrap(np.asarray(super().heading_at(s)) + 0.01), s)


class FlippedCurvature(Path):
    """Curvature of the wrong sign (right-positive)."""

    def curvature_at(self, s):
        return _scalar_or_array(-np.asarray(super().curvature_at(s)), s)


class JumpingPosition(Path):
    """Positions shifted by 1 cm after the first segment boundary."""

    def position(self, s, d=0.0):
        boundary = self.segments[1].start
        shift = np.where(np.asarray(s, dtype=float)[..., None] >= boundary, 0.01, 0.0)
        return super().position(s, d) + shift


class MirroredOffset(Path):
    """Lateral offsets measured to the right."""

    def project(self, xy, s_hint=None, window=5.0):
        found = super().project(xy, s_hint, window)
        return FrenetPoint(found.s, -found.d)


class ClampedProjection(Path):
    """project never leaves [0, length] (no extensions)."""

    def project(self, xy, s_hint=None, window=5.0):
        found = super().project(xy, s_hint, window)
        return FrenetPoint(min(max(found.s, 0.0), self.length), found.d)


class ScaledAbscissa(Path):
    """Positions run 1 % too fast along s (s is not arc length)."""

    def position(self, s, d=0.0):
        return super().position(np.asarray(s, dtype=float) * 1.01, d)


class UnsortedTransitions(Path):
    """Transitions out of order."""

    @property
    def transitions(self):
        return tuple(reversed(super().transitions))


class CurvedExtension(Path):
    """Curvature reported beyond the end."""

    def curvature_at(self, s):
        value = np.asarray(super().curvature_at(s), dtype=float)
        value = np.where(np.asarray(s) > self.length, 0.1, value)
        return _scalar_or_array(value, s)


class ScalarOnlyMismatch(Path):
    """The vectorised heading disagrees with the scalar one."""

    def heading_at(self, s):
        value = super().heading_at(s)
        return value if np.ndim(s) == 0 else _wrap(np.asarray(value) + 1e-3)


BROKEN = {
    OffsetHeading: "heading is the direction of dp/ds",
    FlippedCurvature: r"curvature = d\(heading\)/ds",
    JumpingPosition: "round trip|position continuity",
    MirroredOffset: "round trip",
    ClampedProjection: "round trip on the extensions",
    ScaledAbscissa: "round trip|arc length",
    UnsortedTransitions: "transitions",
    CurvedExtension: "extension curvature",
    ScalarOnlyMismatch: "vectorised heading_at",
}


@pytest.mark.parametrize("broken", list(BROKEN), ids=lambda cls: cls.__name__)
def test_check_path_fails_on_a_broken_path(broken: type) -> None:
    good = PATHS["clothoids"]()
    path = broken.from_segments(
        [Clothoid(8.0, 0.0, 0.25), Arc(4.0, 0.7), Clothoid(8.0, 0.25, -0.2), Straight(3.0)]
    )
    check_path(good)
    with pytest.raises(AssertionError, match=f"check_path: ({BROKEN[broken]})"):
        check_path(path)
