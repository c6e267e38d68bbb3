"""Where the robot and its implement are on the path: one compiled call per tracker tick.

:func:`localise` observes the rear-axle centre O on the path as the simulation step does
(:func:`hitchtrack.paths.projection.observe_pose`: the match warm-started around the previous
one, the heading error, the curvature under O and at the controller's preview distance) and
projects the implement point I, in one compiled call. It chains the path's own kernels (the
engine behind :meth:`Path.project`), so the numbers are those of ``Path.project``,
``heading_at`` and ``curvature_at``.

The projection runs on the path and its straight extensions (a robot approaching the start
along the first tangent is matched before it, at a negative abscissa). Far from the path a
point is often nearer to an extension than to the path itself; the call then also gives the
point's nearest point on the path proper (abscissa in [0, length]) and its true distance, which
the tracker's ``"off-path"`` check uses.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from hitchtrack._compiled import compiled
from hitchtrack.laws._numeric import kernel
from hitchtrack.paths import Path
from hitchtrack.paths.projection import (
    evaluate_path,
    frenet_observation,
    observe_pose,
    project_point,
)

__all__ = ["END_TOLERANCE", "Localisation", "localise"]

#: A point matched on a straight extension of the path is kept there when its nearest point on
#: the path itself is within this of that extension's end [m]; otherwise the extension is a
#: shortcut and the nearest path point is the match.
END_TOLERANCE = 1e-6



class Localisation(NamedTuple):
    """O and I on the path at one tick.

    Attributes
    ----------
    rear_abscissa : float
        s_R, abscissa of O's matched point [m].
    lateral_error : float
        y, signed distance of O from the path along n(s_R) [m], + left.
    heading_error : float
        ψ̃, heading of O minus the tangent's at s_R, wrapped [rad].
    curvature : float
        c(s_R) [1/m].
    curvature_ahead : float
        c(s_R + preview) [1/m].
    implement_abscissa : float
        Abscissa of I's matched point [m].
    implement_error : float
        Signed distance of I from the path [m], + left.
    rear_on_bound : bool
        Whether O's warm-started match sits on a bound of its search window (the warm start
        failed: the robot left the window, re-localise globally).
    rear_proper_abscissa, implement_proper_abscissa : float
        Abscissa of O's, I's nearest point on the path proper, in [0, length] [m]: equal to
        ``rear_abscissa``, ``implement_abscissa`` when those are in [0, length].
    rear_distance, implement_distance : float
        Signed distance of O, I from that nearest point [m], + left of the path (+ when the
        point lies on the path's normal line through an end): equal to ``lateral_error``,
        ``implement_error`` when the matches are in [0, length], larger in magnitude when they
        are on an extension.
    """

    rear_abscissa: float
    lateral_error: float
    heading_error: float
    curvature: float
    curvature_ahead: float
    implement_abscissa: float
    implement_error: float
    rear_on_bound: bool
    rear_proper_abscissa: float
    rear_distance: float
    implement_proper_abscissa: float
    implement_distance: float


@kernel
def _proper(pieces: Any, poses: Any, table: Any, length: float, table_step: float, nodes: Any,
            weights: Any, x: float, y: float, s: float, d: float) -> tuple[float, float]:
    """(abscissa in [0, length] [m], signed distance [m]) of (x, y)'s nearest path point.

    ``(s, d)`` is the projection on the extended path; kept when ``s`` is in [0, length].
    """
    if 0.0 <= s <= length:
        return s, d
    half = 0.5 * length
    s, _ = project_point(pieces, poses, table, length, table_step, nodes, weights, x, y,
                         half, True, half)
    px, py, heading, _ = evaluate_path(pieces, poses, length, nodes, weights, s)
    dx = x - px
    dy = y - py
    distance = math.sqrt(dx * dx + dy * dy)
    if dy * math.cos(heading) - dx * math.sin(heading) < 0.0:
        distance = -distance
    return s, distance


@kernel
def _spurious(s: float, proper: float, length: float) -> bool:
    """Whether a match ``s`` [m] on an extension is not next to the point's nearest path point.

    ``proper`` is the abscissa of that nearest point, in [0, length] [m].
    """
    if s < 0.0:
        return proper > END_TOLERANCE
    if s > length:
        return proper < length - END_TOLERANCE
    return False


def _localise(pieces: Any, poses: Any, table: Any, length: float, table_step: float,
              nodes: Any, weights: Any, rear_x: float, rear_y: float, rear_heading: float,
              rear_hint: float, implement_x: float, implement_y: float,
              implement_hint: float, has_hint: bool, window: float, preview: float
              ) -> tuple[float, float, float, float, float, float, float, bool, float, float,
                         float, float]:
    """Kernel of :func:`localise` (compiled)."""
    rear_s, rear_d, heading_error, curvature, curvature_ahead = observe_pose(
        pieces, poses, table, length, table_step, nodes, weights, rear_x, rear_y,
        rear_heading, rear_hint, has_hint, window, preview)
    on_bound = has_hint and abs(rear_s - rear_hint) >= window * (1.0 - 1e-9)
    if not has_hint:
        implement_hint = 0.0
    implement_s, implement_d = project_point(pieces, poses, table, length, table_step, nodes,
                                             weights, implement_x, implement_y, implement_hint,
                                             has_hint, window)
    rear_proper, rear_distance = _proper(pieces, poses, table, length, table_step, nodes,
                                         weights, rear_x, rear_y, rear_s, rear_d)
    implement_proper, implement_distance = _proper(pieces, poses, table, length, table_step,
                                                   nodes, weights, implement_x, implement_y,
                                                   implement_s, implement_d)
    # A match on an extension whose point's nearest path point is not that extension's end
    # is a shortcut across the plane (a point far off the middle of a curved path can be
    # nearer to the straight extensions than to the path): match the path itself instead.
    if _spurious(rear_s, rear_proper, length):
        rear_s, rear_d, heading_error, curvature, curvature_ahead = frenet_observation(
            pieces, poses, length, nodes, weights, rear_proper, rear_distance, rear_heading,
            preview)
    if _spurious(implement_s, implement_proper, length):
        implement_s, implement_d = implement_proper, implement_distance
    return (rear_s, rear_d, heading_error, curvature, curvature_ahead, implement_s,
            implement_d, on_bound, rear_proper, rear_distance, implement_proper,
            implement_distance)


_compiled = compiled(_localise)


def localise(path: Path, rear_x: float, rear_y: float, implement_x: float, implement_y: float,
             *, rear_hint: float | None, implement_hint: float | None, window: float,
             preview: float, heading: float = 0.0) -> Localisation:
    """Observe O on ``path`` (the Frenet observation), project I, read the path ahead of O.

    Parameters
    ----------
    path : Path
        The reference path.
    rear_x, rear_y : float
        World position of the rear-axle centre O [m], finite, within
        :data:`hitchtrack.paths.path.MAX_COORDINATE`.
    implement_x, implement_y : float
        World position of the implement point I [m].
    rear_hint, implement_hint : float or None
        Previous matches of O and I [m]. Both ``None``: global search of the whole path (and
        its straight extensions) for both points. When only ``implement_hint`` is ``None``,
        I's search is centred on ``rear_hint``.
    window : float
        Half-width of the warm-started search interval [m], > 0.
    preview : float
        Distance ahead of O's match where ``curvature_ahead`` is read [m].
    heading : float
        Heading of O [rad], for the heading error.

    Returns
    -------
    Localisation
        The matches, the tangent heading and the two curvatures.

    Examples
    --------
    >>> from hitchtrack.paths import Path, Straight
    >>> line = Path.from_segments([Straight(10.0)])
    >>> found = localise(line, 2.0, 0.5, 4.0, 0.0, rear_hint=None, implement_hint=None,
    ...                  window=3.0, preview=1.0)
    >>> found.rear_abscissa, found.lateral_error, found.implement_abscissa
    (2.0, 0.5, 4.0)
    """
    geometry = path.geometry
    has_hint = rear_hint is not None
    hint = 0.0 if rear_hint is None else rear_hint
    other = hint if implement_hint is None else implement_hint
    found = _compiled(geometry.pieces, geometry.poses, geometry.table, geometry.length,
                      geometry.table_step, geometry.nodes, geometry.weights, rear_x, rear_y,
                      heading, hint, implement_x, implement_y, other, has_hint, window,
                      preview)
    return Localisation(*found)

