"""Projection of world points on a path: the one engine behind :meth:`Path.project`.

The path's pieces, its coarse lookup table and its end poses are packed into plain arrays
(:class:`PathGeometry`), and the projection is a scalar kernel over them: the closest table
entry within the search window, refined by Newton iterations on
f(s) = (xy − p(s))·τ(s), f'(s) = c(s)·d − 1, plus the straight extensions beyond the ends in
closed form. :meth:`Path.project`, :meth:`Path.project_many`, the scalar simulator and the
batch engine (:mod:`hitchtrack.simulation.batch`) all run this kernel, compiled by numba.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._compiled import compiled
from hitchtrack.laws._numeric import kernel
from hitchtrack.paths.segments import advance_kernel

__all__ = [
    "MATCH_WINDOW", "PathGeometry", "evaluate_path", "frenet_pose", "observe_one", "observe_pose",
    "pose_of", "project_point", "project_points"]

#: Half-width of the arc-length window searched around the previous match [m], the default of
#: the simulator and of :class:`hitchtrack.runtime.Tracker`. Wide enough for anything the robot
#: can travel between two ticks, narrow enough never to reach another branch of a path that
#: comes back close to itself. A match on its bound means the point left it: the tracker then
#: searches the whole path.
MATCH_WINDOW = 3.0

#: Newton iterations of the projection stop once the step is below this [m].
NEWTON_STEP_TOL = 1e-8
NEWTON_MAX_ITER = 16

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
    index = _piece_index(pieces, s)
    u = s - pieces[_START, index]
    c0 = pieces[_C0, index]
    if pieces[_A, index] != 0.0:
        order = int(pieces[_ORDER, index])
        px, py, th, c = advance_kernel(pieces[_X0, index], pieces[_Y0, index],
                                       pieces[_TH0, index], c0, pieces[_A, index], u,
                                       nodes[order], weights[order], order)
        return px, py, math.cos(th), math.sin(th), c
    half = 0.5 * c0 * u
    sin_half = math.sin(half)
    if -1e-4 < half < 1e-4:
        chord = u * (1.0 - half * half / 6.0)
    else:
        chord = u * sin_half / half
    mid = pieces[_TH0, index] + half
    cos_mid = math.cos(mid)
    sin_mid = math.sin(mid)
    cos_half = math.cos(half)  # an arc is one piece: |half| may exceed π/2
    return (pieces[_X0, index] + chord * cos_mid, pieces[_Y0, index] + chord * sin_mid,
            cos_mid * cos_half - sin_mid * sin_half, sin_mid * cos_half + cos_mid * sin_half,
            c0)


@kernel
def _newton(pieces: Any, poses: Any, length: float, nodes: Any, weights: Any, x: float,
            y: float, s: float, low: float, high: float) -> tuple[float, float, float]:
    """Root of f(s) = (xy − p(s))·τ(s) in [low, high] from ``s``: returns (s, d, dist²)."""
    d = 0.0
    dist2 = math.inf
    for _ in range(NEWTON_MAX_ITER):
        px, py, cos_th, sin_th, c = evaluate_frame(pieces, poses, length, nodes, weights, s)
        dx = x - px
        dy = y - py
        f = dx * cos_th + dy * sin_th
        d = dy * cos_th - dx * sin_th
        slope = c * d - 1.0
        if slope > -1e-3:  # beyond the centre of curvature: fall back to a gradient step
            slope = -1.0
        target = s - f / slope
        if target < low:
            target = low
        elif target > high:
            target = high
        step = target - s
        s = target
        # Squared distance at the new s: d² plus the along-track residual (0 unless the
        # step was clamped), from the linear model f(s + step) ≈ f + f'·step.
        residual = f + slope * step
        dist2 = d * d + residual * residual
        if -NEWTON_STEP_TOL < step < NEWTON_STEP_TOL:
            break
    return s, d, dist2


@kernel
def project_point(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
                  nodes: Any, weights: Any, x: float, y: float, hint: float, has_hint: bool,
                  window: float) -> tuple[float, float]:
    """Frenet coordinates (s [m], d [m]) of (x, y) [m]; see :meth:`Path.project`.

    With ``has_hint`` only abscissae in [hint − window, hint + window] are searched.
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
        best_s, best_d, best_dist2 = _newton(
            pieces, poses, length, nodes, weights, x, y, index * table_step,
            max(low, (index - 1) * table_step), min(high, (index + 1) * table_step))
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
                 window: float, preview: float) -> tuple[float, float, float, float, float]:
    """The Frenet observation of O at the pose (x, y [m], heading [rad]), matched near ``hint``.

    The one place a pose becomes the controller's view of the path (the scalar simulator and
    the batch engine call it): O's match within ``window`` [m] of ``hint`` [m], the heading
    error against the tangent there and the curvature under O and ``preview`` [m] ahead.

    Returns
    -------
    tuple of float
        (s_R [m], y [m], ψ̃ [rad], c(s_R), c(s_R + preview) [1/m]).
    """
    rear_s, rear_d = project_point(pieces, poses, table, length, table_step, nodes, weights,
                                   x, y, hint, True, window)
    _, _, path_heading, curvature = evaluate_path(pieces, poses, length, nodes, weights,
                                                  rear_s)
    curvature_ahead = evaluate_path(pieces, poses, length, nodes, weights, rear_s + preview)[3]
    return (rear_s, rear_d, wrap_angle(heading - wrap_angle(path_heading)), curvature,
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
_compiled_observe = compiled(observe_pose)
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


def observe_one(geometry: PathGeometry, x: float, y: float, heading: float, hint: float,
                window: float, preview: float) -> tuple[float, float, float, float, float]:
    """:func:`observe_pose` on ``geometry`` (compiled)."""
    return _compiled_observe(geometry.pieces, geometry.poses, geometry.table, geometry.length,
                             geometry.table_step, geometry.nodes, geometry.weights, x, y,
                             heading, hint, window, preview)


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
