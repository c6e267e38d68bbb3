"""Public contract checkers, in the spirit of Gymnasium's ``check_env``.

Each checker takes an object, exercises it through its public API only, and raises
``AssertionError`` with a message naming the violated invariant and where it fails. The
checkers are independent functions; use them in your own tests when you implement or
subclass one of hitchtrack's interfaces.

* :func:`check_path` — the :class:`hitchtrack.paths.Path` contract.
* :func:`check_controller` — the controller contract (``reset()`` / ``step() -> Command``).
* :func:`check_sideslip_estimator` — the sideslip-estimator contract (``reset()`` /
  ``update() -> (β_R, β_F)``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hitchtrack.types import Command, Observation

__all__ = ["check_controller", "check_path", "check_sideslip_estimator"]

#: Step of the finite differences used on paths [m].
PATH_FD_STEP = 1e-3
#: Tolerance on finite-difference comparisons of unit tangents and headings [rad or 1].
PATH_TANGENT_TOL = 1e-5
#: Absolute part of the curvature tolerance [1/m] (finite differences of heading).
PATH_CURVATURE_TOL = 1e-4
#: Relative part of the curvature tolerance, times the path's max |curvature|.
PATH_CURVATURE_RTOL = 1e-3
#: Largest sampling step of the heading-continuity scan [m].
PATH_SCAN_STEP = 0.01
#: Largest number of samples of the heading-continuity scan.
PATH_SCAN_MAX = 200_001
#: Segment kinds a path may report.
PATH_SEGMENT_KINDS = ("straight", "arc", "clothoid", "sampled")


def _fail(invariant: str, detail: str, path: Any) -> None:
    raise AssertionError(f"check_path: {invariant} violated for {path!r}: {detail}")


def _angle_diff(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    return np.angle(np.exp(1j * (np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


def _path_structure(path: Any, atol: float) -> None:
    length = path.length
    if not (isinstance(length, float) and math.isfinite(length) and length > 0.0):
        _fail("length", f"length must be a finite float > 0, got {length!r}", path)
    spans = path.segments
    if not isinstance(spans, tuple) or not spans:
        _fail("segments", f"segments must be a non-empty tuple, got {spans!r}", path)
    if abs(spans[0].start) > atol or abs(spans[-1].end - length) > atol:
        _fail(
            "segments cover [0, length]",
            f"first start {spans[0].start!r}, last end {spans[-1].end!r}, length {length!r}",
            path,
        )
    names = [span.name for span in spans]
    if len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
        _fail("segment names", f"names must be unique non-empty strings, got {names}", path)
    for index, span in enumerate(spans):
        if span.kind not in PATH_SEGMENT_KINDS:
            _fail("segment kind", f"{span.name!r} has kind {span.kind!r}", path)
        if not span.end > span.start:
            _fail("segment extent", f"{span.name!r} spans [{span.start}, {span.end}]", path)
        if index and abs(span.start - spans[index - 1].end) > atol:
            _fail(
                "contiguous segments",
                f"{spans[index - 1].name!r} ends at {spans[index - 1].end} but "
                f"{span.name!r} starts at {span.start}",
                path,
            )
        middle = 0.5 * (span.start + span.end)
        if path.segment_at(middle) != span.name:
            _fail(
                "segment_at",
                f"segment_at({middle}) = {path.segment_at(middle)!r}, expected {span.name!r}",
                path,
            )
    transitions = path.transitions
    values = np.asarray(transitions, dtype=float)
    if values.size and (
        np.any(np.diff(values) <= 0.0) or values[0] <= 0.0 or values[-1] >= length
    ):
        _fail("transitions", f"must increase strictly inside (0, length), got {transitions}", path)
    if not (math.isfinite(path.max_abs_curvature) and path.max_abs_curvature >= 0.0):
        _fail("max_abs_curvature", f"got {path.max_abs_curvature!r}", path)


def _path_vectorised(path: Any, s: np.ndarray, d: np.ndarray, atol: float) -> None:
    many = path.position(s, d)
    if np.shape(many) != (s.size, 2):
        _fail("position shape", f"position of {s.size} abscissae has shape {np.shape(many)}", path)
    single = np.array([path.position(float(si), float(di)) for si, di in zip(s, d, strict=True)])
    if np.shape(path.position(float(s[0]))) != (2,):
        _fail("position shape", "position(scalar) must have shape (2,)", path)
    worst = int(np.argmax(np.abs(many - single).max(axis=1)))
    if np.abs(many - single).max() > atol:
        _fail(
            "vectorised position",
            f"position(array) and position(scalar) differ at s = {s[worst]}: "
            f"{many[worst]} vs {single[worst]}",
            path,
        )
    for name in ("heading_at", "curvature_at"):
        method = getattr(path, name)
        many_values = np.asarray(method(s), dtype=float)
        single_values = np.array([method(float(si)) for si in s])
        error = np.abs(_angle_diff(many_values, single_values)) if name == "heading_at" else (
            np.abs(many_values - single_values)
        )
        if many_values.shape != s.shape or error.max() > atol:
            worst = int(np.argmax(error))
            _fail(f"vectorised {name}", f"array and scalar results differ at s = {s[worst]}", path)


def _path_round_trip(
    path: Any, s: np.ndarray, d: np.ndarray, hint: np.ndarray, atol: float
) -> None:
    points = path.position(s, d)
    s_many, d_many = path.project_many(points, s_hint=hint)
    s, d, hint = s.tolist(), d.tolist(), hint.tolist()
    s_many, d_many = np.asarray(s_many, dtype=float).tolist(), np.asarray(d_many).tolist()
    for index in range(len(s)):
        found = path.project(points[index], s_hint=float(hint[index]))
        error = max(abs(found.s - s[index]), abs(found.d - d[index]))
        if not error <= atol:
            _fail(
                "round trip project(position(s, d)) == (s, d)",
                f"s = {s[index]!r}, d = {d[index]!r}, s_hint = {hint[index]!r}: project "
                f"returned (s, d) = ({found.s!r}, {found.d!r}), error {error:.3g} > {atol:g}",
                path,
            )
        error = max(abs(s_many[index] - found.s), abs(d_many[index] - found.d))
        if not error <= atol:
            _fail(
                "project_many agrees with project",
                f"at s = {s[index]!r}, d = {d[index]!r}: project_many gave "
                f"({s_many[index]!r}, {d_many[index]!r}), project ({found.s!r}, {found.d!r})",
                path,
            )


def _path_heading_continuity(path: Any) -> None:
    length = path.length
    count = int(min(PATH_SCAN_MAX, max(2001, math.ceil(length / PATH_SCAN_STEP) + 1)))
    s = np.linspace(0.0, length, count)
    heading = np.asarray(path.heading_at(s), dtype=float)
    if np.any(heading <= -math.pi) or np.any(heading > math.pi):
        worst = int(np.argmax(np.abs(heading)))
        _fail("heading wrapped to (-pi, pi]", f"heading_at({s[worst]}) = {heading[worst]}", path)
    step = s[1] - s[0]
    jumps = np.abs(_angle_diff(heading[1:], heading[:-1]))
    bound = path.max_abs_curvature * step * (1.0 + 1e-6) + PATH_TANGENT_TOL
    if jumps.max() > bound:
        worst = int(np.argmax(jumps))
        _fail(
            "heading continuity",
            f"heading changes by {jumps[worst]:.6g} rad between s = {s[worst]:.6g} and "
            f"{s[worst + 1]:.6g} m (max |curvature| {path.max_abs_curvature:.6g} 1/m allows "
            f"{bound:.3g} rad)",
            path,
        )


def _away_from_joins(path: Any, s: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep the (s, d) whose finite differences straddle no end, boundary or transition."""
    joins = np.array(
        [0.0, path.length]
        + [span.start for span in path.segments[1:]]
        + list(path.transitions),
        dtype=float,
    )
    keep = np.min(np.abs(s[:, None] - joins[None, :]), axis=1) > 2.0 * PATH_FD_STEP
    return s[keep], d[keep]


def _path_tangent_and_normal(path: Any, s: np.ndarray, d: np.ndarray, atol: float) -> None:
    h = PATH_FD_STEP
    s, d = _away_from_joins(path, s, d)
    if s.size == 0:
        return
    ahead = path.position(s + h)
    behind = path.position(s - h)
    derivative = (ahead - behind) / (2.0 * h)
    speed = np.hypot(derivative[:, 0], derivative[:, 1])
    worst = int(np.argmax(np.abs(speed - 1.0)))
    # Truncation of the central difference: the chord of a curve of curvature <= c_max over
    # 2h is shorter than 2h by at most (c_max·h)²/6 and turns from the tangent by c_max·h/2.
    c_max = path.max_abs_curvature
    if abs(speed[worst] - 1.0) > PATH_TANGENT_TOL + (c_max * h) ** 2:
        _fail(
            "s is arc length (|dp/ds| = 1)",
            f"|dp/ds| = {speed[worst]:.9g} at s = {s[worst]:.6g} m",
            path,
        )
    heading = np.asarray(path.heading_at(s), dtype=float)
    error = np.abs(_angle_diff(np.arctan2(derivative[:, 1], derivative[:, 0]), heading))
    worst = int(np.argmax(error))
    if error[worst] > PATH_TANGENT_TOL + 0.5 * c_max * h:
        _fail(
            "heading is the direction of dp/ds",
            f"at s = {s[worst]:.6g} m heading_at = {heading[worst]:.9g} rad but dp/ds points "
            f"at {math.atan2(derivative[worst, 1], derivative[worst, 0]):.9g} rad",
            path,
        )
    normal = np.column_stack((-np.sin(heading), np.cos(heading)))
    offset = path.position(s, d) - path.position(s) - d[:, None] * normal
    worst = int(np.argmax(np.abs(offset).max(axis=1)))
    if np.abs(offset[worst]).max() > atol:
        _fail(
            "position(s, d) = position(s) + d * left normal",
            f"at s = {s[worst]:.6g} m, d = {d[worst]:.6g} m the offset is off by {offset[worst]}",
            path,
        )


def _path_curvature(path: Any, s: np.ndarray) -> None:
    h = PATH_FD_STEP
    s, _ = _away_from_joins(path, s, s)
    if s.size == 0:
        return
    turn_rate = _angle_diff(path.heading_at(s + h), path.heading_at(s - h)) / (2.0 * h)
    # Mean curvature over [s − h, s + h] (trapezoid rule on 16 sub-steps); its error for a
    # curvature with kinks is bounded by a sixteenth of the curvature's spread there.
    stencil = s[:, None] + h * np.linspace(-1.0, 1.0, 17)[None, :]
    values = np.asarray(path.curvature_at(stencil.ravel()), dtype=float).reshape(stencil.shape)
    mean = 0.5 * (values[:, 1:] + values[:, :-1]).mean(axis=1)
    spread = values.max(axis=1) - values.min(axis=1)
    tolerance = (
        PATH_CURVATURE_TOL + PATH_CURVATURE_RTOL * path.max_abs_curvature + spread / 16.0
    )
    error = np.abs(turn_rate - mean)
    worst = int(np.argmax(error - tolerance))
    if error[worst] > tolerance[worst]:
        _fail(
            "curvature = d(heading)/ds",
            f"around s = {s[worst]:.6g} m curvature_at averages {mean[worst]:.6g} 1/m but the "
            f"heading turns at {turn_rate[worst]:.6g} rad/m (tolerance {tolerance[worst]:.3g})",
            path,
        )
    curvature = values.ravel()
    if np.abs(curvature).max() > path.max_abs_curvature * (1.0 + 1e-9) + 1e-12:
        _fail(
            "max_abs_curvature bounds |curvature|",
            f"|curvature| reaches {np.abs(curvature).max():.9g} 1/m > max_abs_curvature "
            f"{path.max_abs_curvature:.9g}",
            path,
        )


def _path_chord(path: Any, atol: float) -> None:
    chord = float(np.hypot(*(path.position(path.length) - path.position(0.0))))
    if path.length < chord - atol:
        _fail("length >= chord", f"length {path.length!r} m < end-to-end chord {chord!r} m", path)


def _path_boundary_continuity(path: Any, atol: float) -> None:
    epsilon = 1e-9 * max(1.0, path.length)
    for span in path.segments[1:]:
        gap = float(np.hypot(*(path.position(span.start + epsilon) -
                               path.position(span.start - epsilon))))
        if gap > 2.0 * epsilon + atol:
            _fail(
                "position continuity at segment boundaries",
                f"position jumps by {gap:.6g} m at the start of {span.name!r} "
                f"(s = {span.start!r} m)",
                path,
            )


def _path_extensions(path: Any, atol: float) -> None:
    length = path.length
    for end, sign in ((0.0, -1.0), (length, 1.0)):
        tangent = np.array((math.cos(path.heading_at(end)), math.sin(path.heading_at(end))))
        for distance in (0.5, 2.0):
            s = end + sign * distance
            expected = path.position(end) + sign * distance * tangent
            actual = path.position(s)
            if np.abs(actual - expected).max() > atol:
                _fail(
                    "straight extension beyond the ends",
                    f"position({s!r}) = {actual}, expected {expected} on the end tangent",
                    path,
                )
            if abs(_angle_diff(path.heading_at(s), path.heading_at(end))) > atol:
                _fail("extension heading", f"heading_at({s!r}) differs from the end's", path)
            if path.curvature_at(s) != 0.0:
                _fail("extension curvature", f"curvature_at({s!r}) must be 0", path)
            offset = 0.3 * sign
            found = path.project(path.position(s, offset), s_hint=s)
            if max(abs(found.s - s), abs(found.d - offset)) > atol:
                _fail(
                    "round trip on the extensions",
                    f"project(position({s!r}, {offset!r}), s_hint={s!r}) returned {found}",
                    path,
                )


def check_path(path: Any, *, n_samples: int = 200, seed: int = 0, atol: float = 1e-6) -> None:
    """Check that ``path`` honours the :class:`hitchtrack.paths.Path` contract.

    Parameters
    ----------
    path : Path or path-like
        Anything with the public API of :class:`hitchtrack.paths.Path`.
    n_samples : int
        Number of random abscissae drawn for the pointwise checks.
    seed : int
        Seed of the random draws (the check is deterministic for a given seed).
    atol : float
        Tolerance of exact identities (round trip, offsets, vectorisation) [m or rad].

    Raises
    ------
    AssertionError
        Naming the first violated invariant and where it fails.

    Notes
    -----
    Invariants checked, each in one place:

    * structure: finite positive ``length``; ``segments`` tile [0, length] with unique names,
      known kinds and matching ``segment_at``; ``transitions`` increase strictly inside
      (0, length); finite ``max_abs_curvature`` bounding |curvature|;
    * vectorised ``position``/``heading_at``/``curvature_at`` agree with the scalar calls;
    * round trip: ``project(position(s, d), s_hint)`` returns (s, d) within ``atol`` for
      random s in [0, length], |d| < min(1, 0.5 / max|curvature|) and hints within 0.5 m of
      s, and ``project_many`` agrees with ``project``;
    * heading wrapped to (−π, π] and continuous (no jump but 2π wraps between samples
      0.01 m apart);
    * s is arc length and the heading is the direction of dp/ds (central differences,
      step :data:`PATH_FD_STEP`); ``position(s, d)`` is offset along the left normal;
    * curvature equals dθ/ds: the heading's central difference over ±:data:`PATH_FD_STEP`
      matches the mean of ``curvature_at`` over the same interval (away from the ends,
      segment boundaries and transitions; tolerance :data:`PATH_CURVATURE_TOL` +
      :data:`PATH_CURVATURE_RTOL` · max|curvature| + a sixteenth of the curvature's spread
      over the interval), and max_abs_curvature bounds |curvature|;
    * length >= the chord between the end points;
    * position continuity at segment boundaries;
    * straight extensions beyond both ends (position, heading, zero curvature, round trip).

    The round trip assumes that no other part of the path comes within 2·|d| of the point
    inside the search window (±5 m around the hint): a path that loops back on itself that
    tightly (e.g. a near-full circle of radius < 1 m) legitimately fails it.
    """
    rng = np.random.default_rng(seed)
    _path_structure(path, atol)
    length = path.length
    max_curvature = path.max_abs_curvature
    d_max = 1.0 if max_curvature == 0.0 else min(1.0, 0.5 / max_curvature)
    s = rng.uniform(0.0, length, n_samples)
    d = rng.uniform(-d_max, d_max, n_samples)
    hint = s + rng.uniform(-0.5, 0.5, n_samples)
    _path_vectorised(path, s, d, atol)
    _path_round_trip(path, s, d, hint, atol)
    _path_heading_continuity(path)
    _path_tangent_and_normal(path, s, d, atol)
    _path_curvature(path, s)
    _path_chord(path, atol)
    _path_boundary_continuity(path, atol)
    _path_extensions(path, atol)


def _straight_stretch(path: Any, before: float, after: float) -> float | None:
    """Abscissa [m] on ``path`` with zero curvature from ``before`` behind to ``after`` ahead."""
    for span in path.segments:
        if span.kind == "straight" and span.end - span.start >= before + after:
            return float(span.start + before)
    return None


def _random_observations(controller: Any, count: int, seed: int) -> list[Observation]:
    """Finite observations over the ranges a robot can meet, H5 respected.

    For a controller with a ``path`` attribute the curvatures and ``arc_length`` are those of
    its path, so that the observation is consistent with the geometry it reads.
    """
    rng = np.random.default_rng(seed)
    lever = float(np.hypot(controller.implement.forward, controller.implement.left))
    max_curvature = min(controller.vehicle.max_curvature, 0.95 / lever if lever > 0 else 1.0)
    path = getattr(controller, "path", None)
    observations = []
    for _ in range(count):
        if path is not None:
            arc_length = float(rng.uniform(0.0, path.length))
            curvature = float(path.curvature_at(arc_length))
            ahead = float(path.curvature_at(arc_length + controller.preview_distance))
        else:
            arc_length = None
            curvature = float(rng.uniform(-max_curvature, max_curvature))
            ahead = float(rng.uniform(-max_curvature, max_curvature))
        observations.append(Observation(
            lateral_error=float(rng.choice([rng.normal(0.0, 0.5), rng.uniform(-5.0, 5.0)])),
            heading_error=float(rng.uniform(-1.2, 1.2)),
            curvature=curvature,
            curvature_ahead=ahead,
            speed=float(rng.uniform(0.1, 3.0)),
            steering=float(rng.uniform(-controller.vehicle.max_steering,
                                       controller.vehicle.max_steering)),
            sideslip_rear=float(rng.normal(0.0, 0.05)),
            sideslip_front=float(rng.normal(0.0, 0.05)),
            yaw_rate=float(rng.normal(0.0, 0.3)),
            arc_length=arc_length,
        ))
    return observations


def check_controller(controller: Any, *, samples: int = 200, seed: int = 0,
                     atol: float = 1e-9) -> None:
    """Check that ``controller`` honours the hitchtrack controller contract.

    Like Gymnasium's ``check_env``: run it on any controller, yours included, before using it.
    It checks that

    * it has ``preview_distance`` (finite), ``implement``, ``vehicle``, ``reset()`` and
      ``step(observation)`` returning a :class:`~hitchtrack.types.Command`;
    * with the implement exactly on a straight path and the robot aligned (y = −I_y, ψ̃ = 0,
      c = 0, δ = 0, no slip) it commands straight wheels (|δ| ≤ ``atol``). A controller with a
      ``path`` attribute (it reads the geometry itself) is checked on the first straight
      segment of its path long enough for its look-ahead;
    * every command for random finite observations is finite and within ±``max_steering``;
    * after ``reset()`` the same observations give the same commands;
    * a non-finite observation raises ``ValueError``.

    Parameters
    ----------
    controller : Controller
        The object to check. It is reset at the end.
    samples : int
        Number of random observations.
    seed : int
        Seed of the random observations.
    atol : float
        Tolerance of the straight-line check [rad].

    Raises
    ------
    AssertionError
        With a message naming the broken invariant.
    """
    name = type(controller).__name__
    for attribute in ("preview_distance", "implement", "vehicle", "reset", "step"):
        assert hasattr(controller, attribute), f"{name} has no attribute {attribute!r}"
    preview = controller.preview_distance
    assert isinstance(preview, (int, float)) and math.isfinite(preview), (
        f"{name}.preview_distance must be a finite length [m], got {preview!r}")
    limit = controller.vehicle.max_steering

    path = getattr(controller, "path", None)
    arc_length = None
    if path is not None:
        reach = abs(controller.implement.forward) + controller.vehicle.wheelbase
        # A controller that integrates the geometry around it says how far it reaches.
        influence = float(getattr(controller, "path_influence", 0.0))
        arc_length = _straight_stretch(path, 1.0 + influence,
                                       reach + abs(preview) + 10.0 + influence)
        assert arc_length is not None, (
            f"{name}: its path has no straight segment long enough to check straight driving")
    controller.reset()
    on_path = Observation(lateral_error=-controller.implement.left, heading_error=0.0,
                          curvature=0.0, curvature_ahead=0.0, speed=1.0, steering=0.0,
                          yaw_rate=0.0, arc_length=arc_length)
    command = controller.step(on_path)
    assert isinstance(command, Command), f"{name}.step must return a Command, got {command!r}"
    assert abs(command.steering) <= atol, (
        f"{name}: implement on a straight path and robot aligned, yet steering "
        f"{command.steering!r} rad instead of 0")
    assert command.status == "ok", (
        f"{name}: implement on a straight path and robot aligned, yet status "
        f"{command.status!r} instead of 'ok'")

    observations = _random_observations(controller, samples, seed)
    controller.reset()
    first = []
    for observation in observations:
        command = controller.step(observation)
        assert isinstance(command, Command), f"{name}.step must return a Command"
        steering = command.steering
        assert isinstance(steering, float) and math.isfinite(steering), (
            f"{name}: non-finite steering {steering!r} for {observation}")
        assert abs(steering) <= limit + 1e-12, (
            f"{name}: steering {steering} rad outside ±{limit} rad for {observation}")
        first.append(steering)
    controller.reset()
    second = [controller.step(observation).steering for observation in observations]
    for index, (a, b) in enumerate(zip(first, second)):
        assert a == b, (f"{name}: after reset() observation {index} gave {b} instead of {a}; "
                        "reset() must make runs identical")

    bad = Observation(lateral_error=math.nan, heading_error=0.0, curvature=0.0, speed=1.0,
                      steering=0.0)
    controller.reset()
    try:
        controller.step(bad)
    except ValueError:
        pass
    else:
        raise AssertionError(f"{name}.step accepted a NaN lateral error instead of raising "
                             "ValueError")
    controller.reset()


def _sideslip_observations(count: int, seed: int) -> list[Observation]:
    """A finite observation sequence a sideslip estimator may meet, with hard corners.

    Mostly a smooth random walk (what a robot produces), with jumps, speeds below 0.2 m/s and
    at zero, heading errors at and near ±π/2, and abscissae from negative to large.
    """
    rng = np.random.default_rng(seed)
    lateral, heading, curvature, speed, steering = 0.0, 0.0, 0.0, 1.0, 0.0
    observations = []
    for index in range(count):
        kind = rng.uniform()
        if kind < 0.05:  # a jump
            lateral = float(rng.uniform(-5.0, 5.0))
            heading = float(rng.uniform(-math.pi, math.pi))
        elif kind < 0.08:  # the singular heading errors of the linear-tangent inversion
            heading = float(rng.choice([1.0, -1.0]) * (0.5 * math.pi - rng.choice([0.0, 1e-9])))
        elif kind < 0.11:  # stopped or crawling
            speed = float(rng.choice([0.0, 0.05, 0.199, -0.5]))
        else:
            lateral = float(np.clip(lateral + rng.normal(0.0, 0.05), -5.0, 5.0))
            heading = math.remainder(heading + float(rng.normal(0.0, 0.03)), 2.0 * math.pi)
            speed = float(np.clip(abs(speed) + rng.normal(0.0, 0.1), 0.0, 4.0))
        curvature = float(np.clip(curvature + rng.normal(0.0, 0.02), -0.45, 0.45))
        steering = float(np.clip(steering + rng.normal(0.0, 0.05), -0.73, 0.73))
        observations.append(Observation(
            lateral_error=lateral,
            heading_error=heading,
            curvature=curvature,
            speed=speed,
            steering=steering,
            curvature_ahead=curvature,
            yaw_rate=float(rng.normal(0.0, 0.3)),
            arc_length=float(index) - 10.0 if rng.uniform() < 0.9 else None,
        ))
    return observations


def check_sideslip_estimator(estimator: Any, *, samples: int = 200, seed: int = 0) -> None:
    """Check that ``estimator`` honours the sideslip-estimator contract.

    The contract is :class:`~hitchtrack.observers.SideslipEstimator`; this checks that

    * ``name`` is a non-empty ``str`` and ``reset()`` / ``update(observation, dt,
      true_sideslip)`` exist;
    * on a random finite observation sequence (a smooth random walk with jumps, stops and
      speeds below 0.2 m/s, heading errors at and near ±π/2), every ``update`` returns a
      ``tuple`` of two finite ``float`` [rad], at the tick periods dt = 0.1 s and 0.01 s;
    * no ``update`` raises on that (valid) sequence;
    * after ``reset()`` the same sequence gives the same outputs, exactly.

    The plant's "true" sideslip passed along is a random small pair, so an oracle passes too.

    Parameters
    ----------
    estimator : SideslipEstimator
        The object to check. It is reset at the end.
    samples : int
        Length of the observation sequence, ≥ 1.
    seed : int
        Seed of the sequence.

    Raises
    ------
    AssertionError
        With a message naming the broken invariant.
    """
    label = type(estimator).__name__
    for attribute in ("name", "reset", "update"):
        assert hasattr(estimator, attribute), f"{label} has no attribute {attribute!r}"
    name = estimator.name
    assert isinstance(name, str) and name, f"{label}.name must be a non-empty str, got {name!r}"
    assert samples >= 1, f"check_sideslip_estimator needs samples >= 1, got {samples}"
    observations = _sideslip_observations(samples, seed)
    rng = np.random.default_rng(seed + 1)
    truth = [(float(a), float(b)) for a, b in rng.normal(0.0, 0.03, (samples, 2))]
    for dt in (0.1, 0.01):
        runs = []
        for _ in range(2):
            estimator.reset()
            outputs = []
            for index, (observation, true_sideslip) in enumerate(zip(observations, truth)):
                try:
                    result = estimator.update(observation, dt, true_sideslip)
                except Exception as error:
                    raise AssertionError(
                        f"{label}.update raised {error!r} at observation {index} (dt = {dt} s): "
                        f"{observation}") from error
                assert isinstance(result, tuple) and len(result) == 2, (
                    f"{label}.update must return a tuple (β_R, β_F), got {result!r} at "
                    f"observation {index} (dt = {dt} s)")
                for which, value in zip(("β_R", "β_F"), result):
                    assert isinstance(value, float) and math.isfinite(value), (
                        f"{label}: non-finite or non-float {which} {value!r} at observation "
                        f"{index} (dt = {dt} s): {observation}")
                outputs.append(result)
            runs.append(outputs)
        for index, (first, second) in enumerate(zip(*runs)):
            assert first == second, (
                f"{label}: after reset() observation {index} (dt = {dt} s) gave {second} "
                f"instead of {first}; reset() must make runs identical")
    estimator.reset()
