"""Projection of world points on a path: the one engine behind :meth:`Path.project`.

The path's pieces, its coarse lookup table and its end poses are packed into plain arrays
(:class:`PathGeometry`), and the projection is a scalar kernel over them. With a hint (the
simulator's previous match), Newton iterations on the foot-point condition
f(s) = (xy − p(s))·τ(s) = 0, f'(s) = c(s)·d − 1, start from the hint itself; their root is
kept only when it is certified to be the closest point of the whole search window (see
:func:`_hint_newton`), which is the case for every point near the path. Otherwise (no hint,
far from the path, several competing foot points, a root outside the window) the window is
scanned: the closest table entry, refined by the same Newton iterations kept within one table
step, plus the straight extensions beyond the ends in closed form. :meth:`Path.project`,
:meth:`Path.project_many`, the scalar simulator and the batch engine
(:mod:`hitchtrack.simulation.batch`) all run this kernel, compiled by numba.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hitchtrack._angles import poly_sincos, wrap_angle
from hitchtrack._compiled import compiled
from hitchtrack.laws._numeric import kernel
from hitchtrack.paths.segments import advance_kernel

__all__ = [
    "MATCH_WINDOW", "PathGeometry", "evaluate_path", "frenet_observation", "frenet_pose",
    "observe_pose", "pose_of", "project_point", "project_points", "scan_point", "track_point"]

#: Half-width of the arc-length window searched around the previous match [m], the default of
#: the simulator and of :class:`hitchtrack.runtime.Tracker`. Wide enough for anything the robot
#: can travel between two ticks, narrow enough never to reach another branch of a path that
#: comes back close to itself. A match on its bound means the point left it: the tracker then
#: searches the whole path.
MATCH_WINDOW = 3.0

#: Newton iterations stop once the errors left in s and d are below this [m] (Taylor bound),
#: or the step is below it plus the round-off of the coordinates, :data:`ROUND_OFF`·(|x| + |y|).
NEWTON_TOL = 1e-13
#: Relative round-off allowance of the stopping step (dimensionless).
ROUND_OFF = 16.0 * 2.220446049250313e-16
#: Newton evaluations before giving up (the scan keeps its last iterate; the hint's
#: iterations fall back to the scan).
NEWTON_MAX_ITER = 16

#: The hint's root is trusted only while |d|·κ ≤ this, κ the largest |curvature| [1/m] over
#: the window (dimensionless): farther from the path, foot points may compete and the scan
#: decides. Below 0.6 the scan's closest table entry is also within one table step of the
#: root, so both agree.
HINT_CURVATURE_RATIO = 0.5
#: Newton from the hint is tried on paths with at most this many pieces per table entry
#: (dimensionless): the curvature bound walks the window's pieces, which costs about what
#: the scan's walk over the window's table entries does when pieces are as dense.
HINT_PIECES_PER_ENTRY = 0.25

# Rows of PathGeometry.pieces.
_START, _X0, _Y0, _TH0, _C0, _A, _ORDER = range(7)


class PathGeometry(NamedTuple):
    """A path as plain arrays, for the projection kernel and compiled code.

    Attributes
    ----------
    pieces : ndarray, shape (7, P)
        Rows: start abscissa [m], start x [m], start y [m], start heading [rad], start
        curvature [1/m], curvature rate [1/m²], Gauss–Legendre order of each piece.
    poses : ndarray, shape (2, 5)
        Start and end poses (x [m], y [m], heading [rad], cos, sin), for the straight
        extensions.
    table : ndarray, shape (2, N)
        x and y [m] of the coarse lookup table, at abscissae ``k · table_step``.
    length : float
        Path length [m].
    table_step : float
        Spacing of the table [m].
    nodes, weights : ndarray
        Gauss–Legendre nodes and weights on [0, 1], row = order.
    """

    pieces: np.ndarray
    poses: np.ndarray
    table: np.ndarray
    length: float
    table_step: float
    nodes: np.ndarray
    weights: np.ndarray


@kernel
def _piece_index(pieces: Any, s: float) -> int:
    """Index of the piece holding abscissa ``s`` [m]: ``bisect_right(starts, s) − 1``, ≥ 0."""
    low = 0
    high = pieces.shape[1]
    while low < high:
        middle = (low + high) // 2
        if s < pieces[_START, middle]:
            high = middle
        else:
            low = middle + 1
    return max(low - 1, 0)


@kernel
def evaluate_path(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any,
                  s: float) -> tuple[float, float, float, float]:
    """Position [m], unwrapped heading [rad] and curvature [1/m] at abscissa ``s`` [m]."""
    if s < 0.0:
        return poses[0, 0] + s * poses[0, 3], poses[0, 1] + s * poses[0, 4], poses[0, 2], 0.0
    if s > length:
        u = s - length
        return poses[1, 0] + u * poses[1, 3], poses[1, 1] + u * poses[1, 4], poses[1, 2], 0.0
    index = _piece_index(pieces, s)
    order = int(pieces[_ORDER, index])
    return advance_kernel(pieces[_X0, index], pieces[_Y0, index], pieces[_TH0, index],
                          pieces[_C0, index], pieces[_A, index], s - pieces[_START, index],
                          nodes[order], weights[order], order)


@kernel
def evaluate_frame(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any,
                   s: float) -> tuple[float, float, float, float, float]:
    """Position [m], cos and sin of the heading, and curvature [1/m] at abscissa ``s`` [m].

    On straights and arcs the heading's cosine and sine come from the chord's angle by the
    angle-addition formulas (one transcendental call fewer than :func:`evaluate_path`
    followed by cos and sin; equal to round-off).
    """
    if s < 0.0:
        return (poses[0, 0] + s * poses[0, 3], poses[0, 1] + s * poses[0, 4], poses[0, 3],
                poses[0, 4], 0.0)
    if s > length:
        u = s - length
        return (poses[1, 0] + u * poses[1, 3], poses[1, 1] + u * poses[1, 4], poses[1, 3],
                poses[1, 4], 0.0)
    return _piece_frame(pieces, nodes, weights, _piece_index(pieces, s), s)


@kernel
def _piece_frame(pieces: Any, nodes: Any, weights: Any, index: int,
                 s: float) -> tuple[float, float, float, float, float]:
    """:func:`evaluate_frame` on piece ``index`` at abscissa ``s`` [m] (within that piece)."""
    u = s - pieces[_START, index]
    c0 = pieces[_C0, index]
    if c0 == 0.0 and pieces[_A, index] == 0.0:  # a straight: the general formula, 2 trig
        sin_th, cos_th = poly_sincos(pieces[_TH0, index])
        return pieces[_X0, index] + u * cos_th, pieces[_Y0, index] + u * sin_th, cos_th, sin_th, c0
    if pieces[_A, index] != 0.0:
        order = int(pieces[_ORDER, index])
        px, py, th, c = advance_kernel(pieces[_X0, index], pieces[_Y0, index],
                                       pieces[_TH0, index], c0, pieces[_A, index], u,
                                       nodes[order], weights[order], order)
        sin_th, cos_th = poly_sincos(th)
        return px, py, cos_th, sin_th, c
    half = 0.5 * c0 * u
    sin_half, cos_half = poly_sincos(half)  # an arc is one piece: |half| may exceed π/2
    if -1e-4 < half < 1e-4:
        chord = u * (1.0 - half * half / 6.0)
    else:
        chord = u * sin_half / half
    mid = pieces[_TH0, index] + half
    sin_mid, cos_mid = poly_sincos(mid)
    return (pieces[_X0, index] + chord * cos_mid, pieces[_Y0, index] + chord * sin_mid,
            cos_mid * cos_half - sin_mid * sin_half, sin_mid * cos_half + cos_mid * sin_half,
            c0)


@kernel
def _frame_near(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any, s: float,
                index: int) -> tuple[float, float, float, float, float, float, float, float,
                                     int]:
    """:func:`evaluate_frame` at ``s`` [m], reusing piece ``index`` when ``s`` lies in it.

    Returns the frame (x, y, cos, sin, c), the curvature rate a [1/m²] and the abscissae
    [low, high] [m] over which c(s) stays affine (the piece, or the straight extension), and
    the index of the piece used (−1 on the extensions).
    """
    count = pieces.shape[1]
    if not 0.0 <= s <= length:
        px, py, cos_th, sin_th, c = evaluate_frame(pieces, poses, length, nodes, weights, s)
        if s < 0.0:
            return px, py, cos_th, sin_th, c, 0.0, -math.inf, 0.0, -1
        return px, py, cos_th, sin_th, c, 0.0, length, math.inf, -1
    if index < 0 or not pieces[_START, index] <= s < (
            pieces[_START, index + 1] if index + 1 < count else math.inf):
        index = _piece_index(pieces, s)
    px, py, cos_th, sin_th, c = _piece_frame(pieces, nodes, weights, index, s)
    high = pieces[_START, index + 1] if index + 1 < count else length
    return px, py, cos_th, sin_th, c, pieces[_A, index], pieces[_START, index], high, index


@kernel
def _step_is_last(s: float, step: float, f: float, d: float, c: float, sharpness: float,
                  slope: float, smooth_low: float, smooth_high: float) -> bool:
    """Whether the Newton step ``step`` [m] from ``s`` [m] leaves errors ≤ :data:`NEWTON_TOL`.

    True when the root is on the stretch [smooth_low, smooth_high] [m] where the curvature
    c(s) = c + a·(s − s₀) is affine and the Taylor bounds on the errors left are below the
    tolerance: |f''|·e²/(2|f'|) in s, with f'' = a·d − c²·f and |e| ≤ 2·|step|, and
    |c|·|f|·|e| in d (d, from the previous iterate, moves by d' = −c·f). One evaluation then
    suffices on a straight.
    """
    size = abs(step)
    if not smooth_low <= s - 2.0 * size or not s + 2.0 * size <= smooth_high:
        return False
    curvature = abs(c) + 2.0 * size * abs(sharpness)
    error_s = ((abs(sharpness) * (abs(d) + 2.0 * size) + curvature * curvature * abs(f))
               * 2.0 * size * size / abs(slope))
    return error_s <= NEWTON_TOL and curvature * abs(f) * 2.0 * size <= NEWTON_TOL


@kernel
def _newton(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any, x: float,
            y: float, s: float, low: float, high: float,
            clamp: bool) -> tuple[bool, float, float, float, int]:
    """Root of f(s) = (xy − p(s))·τ(s) in [low, high] [m] from ``s``.

    Returns (converged, s, d, dist², index of the last piece evaluated, −1 on the
    extensions). With ``clamp`` the iterates are kept in [low, high]
    (the scan); without, leaving it, or reaching the centre of curvature, stops with
    ``converged`` false (the hint's iterations). dist² [m²] is d² plus the along-track
    residual left by a clamp (from the linear model f(s + step) ≈ f + f'·step).
    """
    noise = NEWTON_TOL + ROUND_OFF * (abs(x) + abs(y))
    index = -1
    d = 0.0
    dist2 = math.inf
    for _ in range(NEWTON_MAX_ITER):
        px, py, cos_th, sin_th, c, sharpness, smooth_low, smooth_high, index = _frame_near(
            pieces, poses, length, nodes, weights, s, index)
        dx = x - px
        dy = y - py
        f = dx * cos_th + dy * sin_th
        d = dy * cos_th - dx * sin_th
        slope = c * d - 1.0
        newton = slope <= -1e-3
        if not newton:  # beyond the centre of curvature
            if not clamp:
                return False, s, d, dist2, index
            slope = -1.0  # a gradient step
        free = s - f / slope
        target = min(max(free, low), high)
        if target != free and not clamp:
            return False, free, d, dist2, index
        step = target - s
        last = abs(step) <= noise or (newton and target == free and _step_is_last(
            s, step, f, d, c, sharpness, slope, smooth_low, smooth_high))
        s = target
        residual = f + slope * step
        dist2 = d * d + residual * residual
        if last:
            return True, s, d, dist2, index
    return False, s, d, dist2, index


@kernel
def _window_curvature(pieces: Any, length: float, low: float, high: float) -> float:
    """Largest |c(s)| [1/m] over the pieces meeting [low, high] [m] (0 on the extensions).

    c is affine on each piece, so the largest |c| of a piece is at one of its ends.
    """
    if high < 0.0 or low > length:
        return 0.0
    count = pieces.shape[1]
    index = _piece_index(pieces, max(low, 0.0))
    start = pieces[_START, index]
    largest = 0.0
    while True:
        end = pieces[_START, index + 1] if index + 1 < count else length
        c0 = pieces[_C0, index]
        c1 = c0 + pieces[_A, index] * (end - start)
        largest = max(largest, abs(c0), abs(c1))
        index += 1
        if index == count or end > high:
            return largest
        start = end


@kernel
def _hint_newton(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any, x: float,
                 y: float, hint: float, low: float, high: float) -> tuple[bool, float, float]:
    """Newton from ``hint`` [m] on f(s) = (xy − p(s))·τ(s); returns (certified, s, d).

    ``certified`` is true only when the root s is the unique closest point to (x, y) of the
    extended path over the whole window [low, high] [m], which is what the scan finds:

    * the iterations (:func:`_newton`) converged to :data:`NEWTON_TOL` without leaving the
      window or reaching a centre of curvature;
    * with κ ≥ |c| over the window, κ·|d| ≤ :data:`HINT_CURVATURE_RATIO` and
      κ·max(s − low, high − s) ≤ π·(1 − κ·|d|/2).

    Why the second condition suffices: the heading is κ-Lipschitz (the pieces join with a
    continuous tangent), so at arc distance u ≤ π/κ from the root the along-track
    displacement is w(u) ≥ sin(κu)/κ and, for κu ≤ π/2, the normal one |h(u)| ≤ (1 − cos κu)/κ.
    Hence for κu ≤ π/2 the path stays outside the disk of radius 1/κ tangent at the root on
    the side of the point, which contains the disk of radius |d| about the point; and for
    π/2 ≤ κu ≤ π − asin(κ|d|) its distance to the point is ≥ w(u) > |d|. asin(r) ≤ π·r/2
    gives the bound used. Everywhere else (no convergence, beyond the centre of curvature,
    far from the path, a loop within the window) the caller scans.
    """
    converged, s, d, _, _ = _newton(pieces, poses, length, nodes, weights, x, y, hint, low,
                                    high, False)
    if not converged:
        return False, s, d
    curvature = _window_curvature(pieces, length, low, high)
    ratio = curvature * abs(d)
    reach = curvature * max(s - low, high - s)
    return ratio <= HINT_CURVATURE_RATIO and reach <= math.pi * (1.0 - 0.5 * ratio), s, d


@kernel
def project_point(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
                  nodes: Any, weights: Any, x: float, y: float, hint: float, has_hint: bool,
                  window: float) -> tuple[float, float]:
    """Frenet coordinates (s [m], d [m]) of (x, y) [m]; see :meth:`Path.project`.

    With ``has_hint`` only abscissae in [hint − window, hint + window] are searched: Newton
    from the hint (:func:`_hint_newton`) when its root is certified to be the window's
    closest point, else the scan (:func:`scan_point`), whose result it equals to round-off.
    Paths with more than :data:`HINT_PIECES_PER_ENTRY` pieces per table entry (sampled
    paths) are always scanned: bounding their curvature over the window costs as much as the
    scan.
    """
    if has_hint:
        return track_point(pieces, poses, table, length, table_step, nodes, weights, x, y,
                           hint, hint, window)
    return scan_point(pieces, poses, table, length, table_step, nodes, weights, x, y, hint,
                      False, window)


@kernel
def track_point(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
                nodes: Any, weights: Any, x: float, y: float, hint: float, start: float,
                window: float) -> tuple[float, float]:
    """:func:`project_point` with a hint, its Newton iterations started at ``start`` [m].

    The window is [hint − window, hint + window] [m] as in :func:`project_point`, and so is
    the result (the certified closest point, else the scan's); only the iterations start
    elsewhere. A point that moves smoothly along the path (the simulated implement) starts
    from its match extrapolated from the last two, ``2 s − s_prev``: one evaluation then
    meets the tolerance where two or three are needed from ``s`` on a curve.
    """
    if pieces.shape[1] <= HINT_PIECES_PER_ENTRY * table.shape[1]:
        certified, s, d = _hint_newton(pieces, poses, length, nodes, weights, x, y, start,
                                       hint - window, hint + window)
        if certified:
            return s, d
    return scan_point(pieces, poses, table, length, table_step, nodes, weights, x, y, hint,
                      True, window)


@kernel
def scan_point(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
               nodes: Any, weights: Any, x: float, y: float, hint: float, has_hint: bool,
               window: float) -> tuple[float, float]:
    """:func:`project_point` by a scan of the table over the window (or the whole path).

    The closest table entry within [hint − window, hint + window] (everywhere without
    ``has_hint``), refined by Newton iterations kept within one table step of it, and the
    straight extensions in closed form.
    """
    count = table.shape[1]
    if not has_hint:
        low = -math.inf
        high = math.inf
        first = 0
        stop = count
    else:
        low = hint - window
        high = hint + window
        first = max(0, math.ceil(low / table_step)) if low > 0.0 else 0
        stop = min(count, math.floor(high / table_step) + 1) if high >= 0.0 else 0
    best_s = math.nan
    best_d = math.nan
    best_dist2 = math.inf
    if first < stop:
        index = first
        nearest = math.inf
        for k in range(first, stop):
            dx = table[0, k] - x
            dy = table[1, k] - y
            dist2 = dx * dx + dy * dy
            if dist2 < nearest:
                nearest = dist2
                index = k
        _, best_s, best_d, best_dist2, _ = _newton(
            pieces, poses, length, nodes, weights, x, y, index * table_step,
            max(low, (index - 1) * table_step), min(high, (index + 1) * table_step), True)
    elif low < length and high > 0.0:  # a window narrower than the table step: no entry
        low_in = max(low, 0.0)
        high_in = min(high, length)
        _, best_s, best_d, best_dist2, _ = _newton(pieces, poses, length, nodes, weights, x, y,
                                                0.5 * (low_in + high_in), low_in, high_in,
                                                True)
    if low < 0.0:  # straight extension before the start
        along = (x - poses[0, 0]) * poses[0, 3] + (y - poses[0, 1]) * poses[0, 4]
        foot = min(max(along, low), min(high, 0.0))
        across = (y - poses[0, 1]) * poses[0, 3] - (x - poses[0, 0]) * poses[0, 4]
        dist2 = (along - foot) ** 2 + across * across
        if (along < 0.0 or high < 0.0) and dist2 < best_dist2:
            best_s = foot
            best_d = across
            best_dist2 = dist2
    if high > length:  # straight extension after the end
        along = (x - poses[1, 0]) * poses[1, 3] + (y - poses[1, 1]) * poses[1, 4]
        foot = min(max(along, low - length, 0.0), high - length)
        across = (y - poses[1, 1]) * poses[1, 3] - (x - poses[1, 0]) * poses[1, 4]
        dist2 = (along - foot) ** 2 + across * across
        if (along > 0.0 or low > length) and dist2 < best_dist2:
            best_s = length + foot
            best_d = across
            best_dist2 = dist2
    return best_s, best_d


@kernel
def frenet_pose(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any, s: float,
                lateral: float, heading_error: float) -> tuple[float, float, float]:
    """World pose (x [m], y [m], heading [rad]) of a point from its Frenet coordinates.

    The point is ``lateral`` [m] left of the path at abscissa ``s`` [m] and heads
    ``heading_error`` [rad] off the tangent there (the inverse of :func:`observe_pose`).
    """
    x, y, heading, _ = evaluate_path(pieces, poses, length, nodes, weights, s)
    return (x - lateral * math.sin(heading), y + lateral * math.cos(heading),
            wrap_angle(heading) + heading_error)


@kernel
def observe_pose(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
                 nodes: Any, weights: Any, x: float, y: float, heading: float, hint: float,
                 has_hint: bool, window: float, preview: float
                 ) -> tuple[float, float, float, float, float]:
    """The Frenet observation of O at the pose (x, y [m], heading [rad]), matched near ``hint``.

    The one place a pose becomes the controller's view of the path (the simulation step and
    the runtime tracker call it): O's match within ``window`` [m] of ``hint`` [m] (the whole
    path and its extensions without ``has_hint``), then :func:`frenet_observation` there.

    Returns
    -------
    tuple of float
        (s_R [m], y [m], ψ̃ [rad], c(s_R), c(s_R + preview) [1/m]).
    """
    rear_s, rear_d = project_point(pieces, poses, table, length, table_step, nodes, weights,
                                   x, y, hint, has_hint, window)
    return frenet_observation(pieces, poses, length, nodes, weights, rear_s, rear_d, heading,
                              preview)


@kernel
def frenet_observation(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any,
                       s: float, lateral: float, heading: float, preview: float
                       ) -> tuple[float, float, float, float, float]:
    """(s [m], y [m], ψ̃ [rad], c(s), c(s + preview) [1/m]) of a point matched at ``s``.

    ``lateral`` is its signed distance [m]; ψ̃ is ``heading`` [rad] minus the tangent's
    heading at ``s``, wrapped.
    """
    _, _, path_heading, curvature = evaluate_path(pieces, poses, length, nodes, weights, s)
    curvature_ahead = evaluate_path(pieces, poses, length, nodes, weights, s + preview)[3]
    return (s, lateral, wrap_angle(heading - wrap_angle(path_heading)), curvature,
            curvature_ahead)


def _project_points(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
                    nodes: Any, weights: Any, xy: Any, hints: Any, has_hint: bool,
                    window: float) -> Any:
    """:func:`project_point` for every row of ``xy`` (shape (N, 2)); returns (N, 2) (s, d)."""
    out = np.empty((xy.shape[0], 2))
    for row in range(xy.shape[0]):
        s, d = project_point(pieces, poses, table, length, table_step, nodes, weights,
                             xy[row, 0], xy[row, 1], hints[row], has_hint, window)
        out[row, 0] = s
        out[row, 1] = d
    return out


_compiled_point = compiled(project_point)
_compiled_frenet_pose = compiled(frenet_pose)
_compiled_points = compiled(_project_points)


def project_points(geometry: PathGeometry, xy: np.ndarray, hints: np.ndarray | None,
                   window: float) -> np.ndarray:
    """Project many points (compiled loop); returns an (N, 2) array of (s, d)."""
    points = np.ascontiguousarray(xy, dtype=float)
    has_hint = hints is not None
    hint_array = (np.zeros(points.shape[0]) if hints is None
                  else np.ascontiguousarray(hints, dtype=float))
    return _compiled_points(geometry.pieces, geometry.poses, geometry.table, geometry.length,
                            geometry.table_step, geometry.nodes, geometry.weights, points,
                            hint_array, has_hint, float(window))


def pose_of(geometry: PathGeometry, s: float, lateral: float, heading_error: float
            ) -> tuple[float, float, float]:
    """:func:`frenet_pose` on ``geometry`` (compiled)."""
    return _compiled_frenet_pose(geometry.pieces, geometry.poses, geometry.length,
                                 geometry.nodes, geometry.weights, s, lateral, heading_error)


def project_one(geometry: PathGeometry, x: float, y: float, hint: float | None,
                window: float) -> tuple[float, float]:
    """Project one point (compiled); returns (s, d)."""
    return _compiled_point(geometry.pieces, geometry.poses, geometry.table, geometry.length,
                           geometry.table_step, geometry.nodes, geometry.weights, x, y,
                           0.0 if hint is None else hint, hint is not None, window)


_compiled_scan: Any = None


def scan_one(geometry: PathGeometry, x: float, y: float, hint: float | None,
             window: float) -> tuple[float, float]:
    """:func:`project_one` by the scan alone (:func:`scan_point`, compiled on first use).

    The reference the Newton iterations from the hint are checked against; returns (s, d).
    """
    global _compiled_scan
    if _compiled_scan is None:
        _compiled_scan = compiled(scan_point)
    return _compiled_scan(geometry.pieces, geometry.poses, geometry.table, geometry.length,
                          geometry.table_step, geometry.nodes, geometry.weights, x, y,
                          0.0 if hint is None else hint, hint is not None, window)
