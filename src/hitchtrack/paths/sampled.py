"""Building a path from sampled points (used by :meth:`hitchtrack.paths.Path.from_points`).

Pipeline:

1. :func:`validate_points` checks the samples (shape, count, finiteness, repeats, length).
2. x(t) and y(t) are fitted over the chord length t by a cubic smoothing spline with a
   third-derivative penalty set by the smoothing length ℓ [m] (:func:`smoothing_spline`), or
   interpolated by a not-a-knot cubic spline when ℓ = 0 or there are fewer than 5 points.
   The points are shifted to start at the origin first, so large (e.g. UTM) coordinates do
   not cost precision.
3. Every interval between samples is split into sub-intervals of at most
   :data:`PIECE_SPACING` in t. At their ends (the nodes) the true arc length s (Gauss–Legendre
   quadrature of |r'(t)|), the heading θ and the curvature κ of the spline are computed.
4. Each sub-interval becomes a clothoid piece whose curvature goes linearly from (about) κ_j to
   κ_{j+1} and whose heading change is exactly θ_{j+1} − θ_j, so headings never drift from
   the spline's; positions are the exact integral of the headings (continuous by
   construction) and stay within micrometres of the spline. The curvature may jump by a
   negligible O(h²·κ'') between pieces.
5. :func:`detect_transitions` finds abrupt curvature changes, and :func:`smallest_radius` the
   smallest radius without the fit's ringing at them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline, CubicSpline
from scipy.linalg import solveh_banded

from hitchtrack.paths.segments import (
    MAX_PIECE_PHASE,
    PathError,
    PieceTable,
)

__all__ = ["PIECE_SPACING", "FittedPoints", "detect_transitions", "fit_points", "smallest_radius",
           "validate_points"]

#: Largest length of a piece of a sampled path, in chord-length parameter [m].
PIECE_SPACING = 0.05
#: Consecutive points closer than this are "repeated" [m].
MIN_POINT_SPACING = 1e-9
#: Smallest spline speed |dr/dt| (dimensionless, 1 along the chords) accepted before the fit is
#: declared degenerate (a cusp).
_MIN_SPEED = 1e-3
#: Gauss–Legendre rule for the arc length of one sub-interval.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(6)
#: The fit rings within RINGING_TRANSITIONS transition lengths, or RINGING_SMOOTHING smoothing
#: lengths, of a curvature step (see :func:`smallest_radius`); measured: ringing below 0.1 %
#: of the step beyond 8 smoothing lengths.
RINGING_TRANSITIONS = 2.0
RINGING_SMOOTHING = 8.0
#: Sub-intervals whose arc length is integrated at once (bounds the quadrature's memory).
_QUADRATURE_BLOCK = 1 << 16
#: Transitions must exceed this many robust standard deviations of J (see detect_transitions).
NOISE_FACTOR = 6.0
_MAD_TO_STD = 1.4826
#: Spacing of the uniform grid on which transitions are searched [m] (upper bound).
_TRANSITION_GRID = 0.05
#: Most pieces a sampled path may have (500 km at :data:`PIECE_SPACING`); longer point sets
#: are refused (usually a unit error) rather than exhausting memory.
MAX_PIECES = 10_000_000
#: The smoothing length is used within [SMOOTHING_FLOOR · median spacing, chord length]
#: (see :func:`smoothing_spline`).
SMOOTHING_FLOOR = 0.05


@dataclass(frozen=True)
class FittedPoints:
    """Result of :func:`fit_points`.

    Attributes
    ----------
    pieces : PieceTable
        The chained clothoid pieces.
    length : float
        Arc length of the fitted curve [m].
    transitions : tuple of float
        Abscissae of abrupt curvature changes [m].
    smallest_radius : float
        The smallest radius of the sampled curve, without the fit's ringing at the
        transitions (:func:`smallest_radius`) [m]; ``inf`` for a straight line.
    """

    pieces: PieceTable
    length: float
    transitions: tuple[float, ...]
    smallest_radius: float = math.inf


def _row_label(index: int) -> str:
    return f"row {index}"


def _format_point(point: np.ndarray) -> str:
    return f"({float(point[0])!r}, {float(point[1])!r})"


def validate_points(
    xy: ArrayLike, *, label: Callable[[int], str] = _row_label, what: str = "xy"
) -> np.ndarray:
    """Check sampled points and return them as a float array of shape (N, 2).

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Points [m].
    label : callable
        Maps a 0-based row index to the text naming it in messages (``"row 3"`` by default;
        a file reader passes ``"line 5"``).
    what : str
        Name of the data in messages.

    Returns
    -------
    ndarray, shape (N, 2)
        The points [m].

    Raises
    ------
    PathError
        If ``xy`` is not numeric of shape (N, 2), has fewer than 2 points, holds NaN or
        infinite values, has zero total length, or repeats a point consecutively (closer than
        :data:`MIN_POINT_SPACING`).
    """
    try:
        points = np.array(xy, dtype=float)
    except (TypeError, ValueError) as error:
        raise PathError(f"{what} must be numeric with shape (N, 2): {error}") from None
    if points.ndim != 2 or points.shape[1] != 2:
        raise PathError(f"{what} must have shape (N, 2) [m], got shape {points.shape}")
    count = points.shape[0]
    if count < 2:
        raise PathError(f"{what} needs at least 2 points to make a path, got {count}")
    bad = np.flatnonzero(~np.all(np.isfinite(points), axis=1))
    if bad.size:
        shown = ", ".join(f"{label(int(i))} = {_format_point(points[i])}" for i in bad[:5])
        more = f" and {bad.size - 5} more" if bad.size > 5 else ""
        raise PathError(f"{what} has NaN or infinite values: {shown}{more}")
    gaps = np.hypot(*np.diff(points, axis=0).T)
    if np.all(points == points[0]):
        raise PathError(
            f"{what} has zero total length: all {count} points are {_format_point(points[0])}"
        )
    repeated = np.flatnonzero(gaps <= MIN_POINT_SPACING)
    if repeated.size:
        shown = "; ".join(
            f"{label(int(i))} and {label(int(i) + 1)} are both {_format_point(points[i + 1])}"
            for i in repeated[:5]
        )
        more = f" (and {repeated.size - 5} more pairs)" if repeated.size > 5 else ""
        raise PathError(
            f"{what} repeats consecutive points: {shown}{more}; remove the duplicates"
        )
    return points


def _trapezoid_weights(t: np.ndarray) -> np.ndarray:
    gaps = np.diff(t)
    return 0.5 * (np.concatenate(([0.0], gaps)) + np.concatenate((gaps, [0.0])))


def _third_difference_gram(intervals: int) -> np.ndarray:
    """Upper banded form (4, intervals + 3) of DᵀD, D the third-difference matrix."""
    stencil = (-1.0, 3.0, -3.0, 1.0)
    banded = np.zeros((4, intervals + 3))
    for offset in range(4):
        for lag in range(4 - offset):
            # Window j couples coefficients j + lag and j + lag + offset.
            banded[3 - offset, offset + lag : offset + lag + intervals] += (
                stencil[lag] * stencil[lag + offset]
            )
    return banded


def smoothing_spline(t: np.ndarray, values: np.ndarray, smoothing: float) -> BSpline:
    """Cubic spline r(t) minimising ∑ w_i |r(t_i) − r_i|² + ℓ⁶ ∫ |r⁽³⁾(t)|² dt.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Increasing parameter values (chord length from the first point) [m], ``t[0] == 0``.
    values : ndarray, shape (N, 2)
        Points [m].
    smoothing : float
        ℓ [m], > 0.

    Returns
    -------
    BSpline
        Vector-valued cubic spline on [0, t[-1]].

    Notes
    -----
    w_i are trapezoid weights (the spacing around each point), so the data term approximates
    ∫ |r − r_data|² dt and the fit acts as the low-pass filter 1/(1 + (ℓ·ω)⁶). Penalising the
    third derivative (rather than the second, as classical smoothing splines do) leaves
    quadratics, hence circles of radius R ≫ ℓ, nearly untouched and does not force the
    curvature to zero at the ends. The knots are uniform, spaced by ℓ/2 (but at least a
    quarter of the median sample spacing and at most a quarter of t[-1]); for uniform cubic
    B-splines r⁽³⁾ is constant on each knot interval and equal to the third difference of the
    coefficients over h³, so the penalty is exact and the normal equations are banded.

    The fit is scale-free: it is computed in units of the chord length t[-1] and scaled back,
    so that the result does not depend on the unit of the coordinates (1e-6 m or 1e200 m
    alike). ℓ is used within [:data:`SMOOTHING_FLOOR` × the median spacing, t[-1]]: a smaller
    ℓ filters nothing the samples can resolve but leaves knot intervals without data (a
    singular system), and a larger one makes the penalty swamp the data (the fit is then the
    best quadratic already, to 1e-4).

    Raises
    ------
    PathError
        If the normal equations are still not positive definite.
    """
    scale = float(t[-1])
    t = t / scale
    values = values / scale
    spacing = float(np.median(np.diff(t)))
    smoothing = min(max(smoothing / scale, SMOOTHING_FLOOR * spacing), 1.0)
    total = 1.0
    step = min(max(0.5 * smoothing, 0.25 * spacing), 0.25 * total)
    intervals = max(4, math.ceil(total / step))
    step = total / intervals
    knots = step * np.arange(-3, intervals + 4, dtype=float)
    sites = np.clip(t, 0.0, knots[intervals + 3])
    design = BSpline.design_matrix(sites, knots, 3).tocsr()
    weights = _trapezoid_weights(t)
    gram = (design.T @ design.multiply(weights[:, None]).tocsr()).tocsr()
    banded = (smoothing**6 / step**5) * _third_difference_gram(intervals)
    for offset in range(4):
        banded[3 - offset, offset:] += gram.diagonal(offset)
    rhs = design.T @ (weights[:, None] * values)
    try:
        coefficients = solveh_banded(banded, rhs)
    except np.linalg.LinAlgError as error:
        raise PathError(f"the smoothing spline could not be fitted ({error}); try another "
                        "smoothing length or check the points") from None
    return BSpline(knots * scale, coefficients * scale, 3)


def _fit_spline(t: np.ndarray, local: np.ndarray, smoothing: float) -> BSpline | CubicSpline:
    """Spline r(t) through or near ``local`` over ``t`` (see the module notes)."""
    if smoothing == 0.0 or t.size < 5:
        return CubicSpline(t, local, axis=0)
    return smoothing_spline(t, local, smoothing)


def fit_points(
    xy: ArrayLike,
    *,
    smoothing: float,
    transition_threshold: float,
    transition_length: float,
) -> FittedPoints:
    """Fit a smooth, arc-length parametrised chain of clothoid pieces to sampled points.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Points in the direction of travel [m].
    smoothing : float
        Smoothing length ℓ [m], >= 0 (see :meth:`hitchtrack.paths.Path.from_points`).
    transition_threshold : float
        Smallest curvature change reported as a transition [1/m], > 0.
    transition_length : float
        Length within which the change must happen [m], > 0.

    Returns
    -------
    FittedPoints
        Pieces, length and transitions.

    Raises
    ------
    PathError
        On bad points (see :func:`validate_points`), bad parameters, or a degenerate fit
        (a cusp, or curvature too sharp for the piece spacing).
    """
    for name, value, unit, allow_zero in (
        ("smoothing", smoothing, "m", True),
        ("transition_threshold", transition_threshold, "1/m", False),
        ("transition_length", transition_length, "m", False),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            raise PathError(f"{name} must be a number [{unit}], got {value!r}")
        if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
            relation = ">= 0" if allow_zero else "> 0"
            raise PathError(f"{name} must be finite and {relation} [{unit}], got {value!r}")
    points = validate_points(xy)
    origin = points[0].copy()
    local = points - origin
    t = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(local, axis=0).T))))
    spline = _fit_spline(t, local, float(smoothing))
    first = spline.derivative(1)
    second = spline.derivative(2)

    # Nodes: every sample interval split into pieces of at most PIECE_SPACING.
    gaps = np.diff(t)
    if float(t[-1]) / PIECE_SPACING > MAX_PIECES - gaps.size:
        raise PathError(
            f"the points span {float(t[-1]):.6g} m of chord length: more than {MAX_PIECES} "
            f"pieces of {PIECE_SPACING} m ({MAX_PIECES * PIECE_SPACING / 1000:.0f} km); "
            "check the units (coordinates are in metres)"
        )
    splits = np.maximum(1, np.ceil(gaps / PIECE_SPACING).astype(np.int64))
    owner = np.repeat(np.arange(gaps.size), splits)
    within = np.arange(owner.size) - np.repeat(np.cumsum(splits) - splits, splits)
    nodes = np.concatenate((t[owner] + gaps[owner] * within / splits[owner], [t[-1]]))
    del owner, within

    # Arc length of each sub-interval by Gauss–Legendre quadrature of the speed |r'(t)|,
    # :data:`_QUADRATURE_BLOCK` sub-intervals at a time (all at once, the quadrature points
    # of a long path would take hundreds of megabytes).
    half = 0.5 * np.diff(nodes)
    centre = 0.5 * (nodes[:-1] + nodes[1:])
    piece_length = np.empty_like(half)
    slowest = math.inf
    for low in range(0, half.size, _QUADRATURE_BLOCK):
        high = min(low + _QUADRATURE_BLOCK, half.size)
        quad_t = centre[low:high, None] + half[low:high, None] * _GL_NODES[None, :]
        quad_speed = np.linalg.norm(first(quad_t.ravel()), axis=1).reshape(quad_t.shape)
        piece_length[low:high] = half[low:high] * (quad_speed @ _GL_WEIGHTS)
        slowest = min(slowest, float(quad_speed.min()))
    s = np.concatenate(([0.0], np.cumsum(piece_length)))
    del half, centre

    velocity = first(nodes)
    acceleration = second(nodes)
    speed = np.linalg.norm(velocity, axis=1)
    slowest = min(float(speed.min()), slowest)
    if slowest < _MIN_SPEED:
        where = float(s[int(np.argmin(speed))])
        raise PathError(
            f"the fitted curve has a cusp near s = {where:.6g} m (|dr/dt| = {slowest:.3g}); "
            "increase smoothing or check the points there"
        )
    theta = np.unwrap(np.arctan2(velocity[:, 1], velocity[:, 0]))
    kappa = (velocity[:, 0] * acceleration[:, 1] - velocity[:, 1] * acceleration[:, 0]) / speed**3

    slope = np.diff(kappa) / piece_length
    c0 = np.diff(theta) / piece_length - 0.5 * slope * piece_length
    h = piece_length
    phase = np.maximum(np.abs(c0), np.abs(c0 + slope * h)) * h + np.abs(slope) * h * h
    if phase.size and phase.max() > MAX_PIECE_PHASE:
        worst = int(np.argmax(phase))
        raise PathError(
            f"the fitted curve turns too sharply near s = {s[worst]:.6g} m (curvature "
            f"{kappa[worst]:.6g} 1/m); increase smoothing or check the points there"
        )
    start = origin + spline(0.0)
    pieces = PieceTable.chain(
        (float(start[0]), float(start[1])),
        float(theta[0]),
        piece_length,
        c0,
        slope,
        start=s[:-1],
    )
    length = float(s[-1])
    transitions = detect_transitions(
        s, theta, threshold=float(transition_threshold), length=float(transition_length)
    )
    radius = smallest_radius(s, kappa, transitions,
                             margin=max(RINGING_TRANSITIONS * float(transition_length),
                                        RINGING_SMOOTHING * float(smoothing)))
    return FittedPoints(pieces=pieces, length=length, transitions=transitions,
                        smallest_radius=radius)


def smallest_radius(s: np.ndarray, kappa: np.ndarray, transitions: tuple[float, ...], *,
                    margin: float) -> float:
    """Smallest radius of a fitted curve [m], its ringing at curvature steps left out.

    Parameters
    ----------
    s, kappa : ndarray, shape (M,)
        Abscissae [m] and curvatures [1/m] of the fitted curve.
    transitions : tuple of float
        The detected curvature steps [m].
    margin : float
        How far from a step the fit rings [m].

    Returns
    -------
    float
        1 / max|κ| over the points farther than ``margin`` from every transition, and over
        every stretch between transitions (or the ends) shorter than 2 ``margin``; ``inf`` if
        that is 0.

    Notes
    -----
    A smoothing spline (like any cubic fit) overshoots a curvature step (line → arc) by about
    6 % within a few smoothing lengths of it, so 1 / max|κ| reports an 8 m arc as 7.58 m.
    Farther from the steps the fit keeps the curvature of an arc (to 0.1 %). A stretch too
    short to have points that far keeps its overshoot: its radius is then underestimated (on
    the safe side: by about 5 % smoothed, 12 % interpolated with ``smoothing=0``), never
    overestimated.
    """
    steps = np.asarray(transitions, dtype=float)
    curvature = np.abs(kappa)
    if steps.size:
        ends = np.concatenate(([float(s[0])], steps, [float(s[-1])]))
        stretch = np.clip(np.searchsorted(steps, s), 0, steps.size)  # stretch of each point
        distance = np.minimum(np.abs(s - ends[stretch]), np.abs(s - ends[stretch + 1]))
        at_step = np.zeros(ends.size, dtype=bool)
        at_step[1:-1] = True
        # Distance to the nearest transition (an end of the path is not one).
        distance = np.minimum(np.where(at_step[stretch], np.abs(s - ends[stretch]), np.inf),
                              np.where(at_step[stretch + 1], np.abs(s - ends[stretch + 1]),
                                       np.inf))
        short = np.diff(ends) <= 2.0 * margin
        curvature = curvature[(distance > margin) | short[stretch]]
    largest = float(curvature.max()) if curvature.size else 0.0
    return 1.0 / largest if largest > 0.0 else math.inf


def detect_transitions(
    s: np.ndarray, theta: np.ndarray, *, threshold: float, length: float
) -> tuple[float, ...]:
    """Abscissae where the curvature of a sampled heading profile changes abruptly.

    Parameters
    ----------
    s : ndarray, shape (M,)
        Increasing abscissae [m].
    theta : ndarray, shape (M,)
        Unwrapped heading at ``s`` [rad].
    threshold : float
        Smallest curvature change to report [1/m].
    length : float
        ℓ, the length within which the change must happen [m].

    Returns
    -------
    tuple of float
        Increasing abscissae [m].

    Notes
    -----
    J(s) = (θ(s + ℓ) − 2θ(s) + θ(s − ℓ)) / ℓ is the mean curvature over [s, s + ℓ] minus the
    mean curvature over [s − ℓ, s]. A curvature step of height Δ at s* makes |J| a tent of
    height |Δ| and half-width ℓ centred on s*; a gradual ramp makes a plateau. A transition is
    a local maximum of |J| of height >= ``threshold`` that exceeds |J| one ℓ before and after
    by at least ``threshold / 2``, with peaks closer than ℓ merged, located to sub-grid
    accuracy by a parabola through the three grid values around the maximum. Only s in
    [ℓ, L − ℓ] are examined.
    """
    total = float(s[-1])
    if total < 2.0 * length:
        return ()
    step = min(_TRANSITION_GRID, length / 10.0)
    count = math.floor((total - 2.0 * length) / step) + 1
    grid = length + step * np.arange(count)
    jump = (
        np.interp(grid + length, s, theta)
        - 2.0 * np.interp(grid, s, theta)
        + np.interp(grid - length, s, theta)
    ) / length
    size = np.abs(jump)
    noise = _MAD_TO_STD * float(np.median(np.abs(jump - np.median(jump))))
    threshold = max(threshold, NOISE_FACTOR * noise)
    lag = max(1, round(length / step))
    interior = np.arange(1, count - 1)
    is_peak = (size[interior] >= size[interior - 1]) & (size[interior] > size[interior + 1])
    candidates = interior[is_peak & (size[interior] >= threshold)]
    peaks: list[int] = []
    for peak in candidates[np.argsort(-size[candidates], kind="stable")]:
        if all(abs(int(peak) - kept) >= lag for kept in peaks):
            peaks.append(int(peak))
    peaks.sort()
    found = []
    for peak in peaks:
        before = size[peak - lag] if peak - lag >= 0 else 0.0
        after = size[peak + lag] if peak + lag < count else 0.0
        if size[peak] - max(before, after) < 0.5 * threshold:
            continue
        offset = 0.0
        if 0 < peak < count - 1:
            left, mid, right = size[peak - 1], size[peak], size[peak + 1]
            curvature = left - 2.0 * mid + right
            if curvature < 0.0:
                offset = 0.5 * (left - right) / curvature
        found.append(float(grid[peak] + offset * step))
    return tuple(found)
