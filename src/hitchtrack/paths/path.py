"""The :class:`Path` class: a planar reference path parametrised by arc length.

A path is a chain of pieces whose curvature is affine in arc length (see
:mod:`hitchtrack.paths.segments`), built either from exact segment specifications
(:meth:`Path.from_segments`) or from sampled points (:meth:`Path.from_points`). Every query
(position, heading, curvature, projection) evaluates that chain exactly, so that
``project(position(s, d))`` returns ``(s, d)`` to round-off.

Beyond its ends (s < 0 or s > length) the path is extended by straight lines along the end
tangents: positions and headings are extrapolated and the curvature is 0 there.
"""

from __future__ import annotations

import copy
import itertools
import math
from bisect import bisect_right
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from hitchtrack.geodesy import LocalFrame
from hitchtrack.paths.projection import PathGeometry, project_one, project_points
from hitchtrack.paths.segments import (
    GAUSS_NODES,
    GAUSS_WEIGHTS,
    MAX_PIECE_PHASE,
    Arc,
    Clothoid,
    PathError,
    PieceTable,
    Straight,
    advance,
    advance_many,
)

__all__ = ["FrenetPoint", "Path", "PathSamples", "SegmentSpan", "check_query_point",
           "transition_labels"]

#: Spacing of the coarse lookup table used by :meth:`Path.project` [m] (upper bound; it is
#: reduced on sharply curved paths so that it stays below a quarter of the smallest radius).
TABLE_SPACING = 0.05
#: Largest number of entries of the coarse lookup table.
_TABLE_MAX = 2_000_000
#: Curvature [1/m] and curvature-slope [1/m²] differences below which two adjoining segments
#: are considered to join smoothly (no transition between them).
TRANSITION_TOLERANCE = 1e-9
_TWO_PI = 2.0 * math.pi
#: Largest |coordinate| [m] and |abscissa| [m] :meth:`Path.project` accepts (a thousand times
#: the Earth's circumference: beyond it a point is a unit or overflow bug, and the projection's
#: squared distances would lose all precision or overflow).
MAX_COORDINATE = 1e10


class FrenetPoint(NamedTuple):
    """Frenet coordinates of a point relative to a path.

    Attributes
    ----------
    s : float
        Curvilinear abscissa of the matched path point [m] (may be < 0 or > length on the
        straight extensions).
    d : float
        Signed lateral offset along the left normal n(s) [m], + left.
    """

    s: float
    d: float


class SegmentSpan(NamedTuple):
    """Where one segment of a path lies along it.

    Attributes
    ----------
    name : str
        Segment name (``"S1"``, ``"S2"``, ... for unnamed segments).
    kind : str
        ``"straight"``, ``"arc"``, ``"clothoid"`` or ``"sampled"``.
    start : float
        Abscissa of the start of the segment [m].
    end : float
        Abscissa of the end of the segment [m].
    """

    name: str
    kind: str
    start: float
    end: float


@dataclass(frozen=True)
class PathSamples:
    """Regular samples of a path, for plots and export.

    Attributes
    ----------
    s : ndarray
        Abscissae, from 0 to the path length inclusive [m], shape (N,).
    x, y : ndarray
        World positions [m], shape (N,).
    heading : ndarray
        Tangent heading wrapped to (−π, π] [rad], shape (N,).
    curvature : ndarray
        Curvature [1/m], + left, shape (N,).
    """

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray


def _wrap(angle: float) -> float:
    wrapped = math.remainder(angle, _TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped


def _wrap_many(angle: np.ndarray) -> np.ndarray:
    wrapped = math.pi - np.mod(math.pi - angle, _TWO_PI)
    # np.mod rounds a tiny negative argument (angle just above π) up to 2π, giving −π.
    return np.where(wrapped <= -math.pi, math.pi, wrapped)


def _finite(name: str, value: object, unit: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise PathError(f"{name} must be a number [{unit}], got {value!r}") from None
    if not math.isfinite(number):
        raise PathError(f"{name} must be finite [{unit}], got {value!r}")
    return number


def _query_abscissa(s: ArrayLike, method: str) -> float | np.ndarray:
    """``s`` as a float (scalar) or float array, ``ValueError`` if any value is not finite."""
    if np.ndim(s) == 0:
        try:
            value = float(s)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(f"Path.{method}: s must be a number [m], got {s!r}") from None
        if not math.isfinite(value):
            raise ValueError(f"Path.{method}: s must be finite [m], got {value!r}")
        return value
    array = np.asarray(s, dtype=float)
    bad = ~np.isfinite(array)
    if bad.any():
        where = np.argwhere(bad)[0]
        raise ValueError(f"Path.{method}: s must be finite [m], got {array[tuple(where)]!r} at "
                         f"index {tuple(int(i) for i in where)}")
    return array


def check_query_point(value: object, name: str, unit: str = "m") -> float:
    """A coordinate or hint given to :meth:`Path.project` [m], as a float.

    Raises
    ------
    ValueError
        Naming ``Path.project`` and ``name``, when ``value`` is not a number, not finite, or
        larger in magnitude than :data:`MAX_COORDINATE`.
    """
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"Path.project: {name} must be a number [{unit}], got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"Path.project: {name} must be finite [{unit}], got {number!r}")
    if abs(number) > MAX_COORDINATE:
        raise ValueError(f"Path.project: |{name}| = {abs(number):.3g} {unit} exceeds "
                         f"{MAX_COORDINATE:.0e} {unit}; check the units and the inputs")
    return number


def _check_max_curvature(max_curvature: float | None) -> float | None:
    if max_curvature is None:
        return None
    limit = _finite("max_curvature", max_curvature, "1/m")
    if limit <= 0.0:
        raise PathError(f"max_curvature must be > 0 [1/m], got {max_curvature!r}")
    return limit


class Path:
    """A planar reference path, parametrised by its arc length s [m].

    Build paths with :meth:`from_segments` (exact straight/arc/clothoid geometry) or
    :meth:`from_points` (a smoothing spline through sampled points); the constructor is
    internal.

    Notes
    -----
    * s runs from 0 to :attr:`length`; outside that range the path continues straight along
      its end tangents (curvature 0), so every point of the plane has Frenet coordinates.
    * Headings are returned wrapped to (−π, π]; internally the heading is continuous.
    * The Frenet frame at s is the unit tangent τ(s) and the left normal n(s) = τ rotated by
      +90°; ``position(s, d) = p(s) + d·n(s)``.
    * Paths are immutable and picklable.

    Parameters
    ----------
    pieces : PieceTable
        Internal: the chained pieces (curvature affine in s on each).
    spans : sequence of SegmentSpan
        Internal: the named segments, tiling [0, length].
    transitions : sequence of float
        Internal: abscissae of abrupt curvature changes [m].
    """

    def __init__(
        self,
        pieces: PieceTable,
        spans: Sequence[SegmentSpan],
        transitions: Sequence[float],
    ) -> None:
        self._pieces = pieces
        self._spans = tuple(spans)
        self._span_starts = [span.start for span in self._spans]
        self._transitions = tuple(float(v) for v in transitions)
        self._length = float(self._spans[-1].end)
        # Scalar access: a tuple of Python numbers per piece (cheaper to use than numpy
        # scalars), made when the piece is first evaluated: made for all pieces at once, they
        # would hold about 300 bytes per piece (150 MB for a 25 km sampled path).
        self._piece_starts = pieces.start.tolist()
        self._piece_rows: dict[int, tuple[float, float, float, float, float, float, int]] = {}
        end_c = pieces.c0 + pieces.a * pieces.length
        self._max_abs_curvature = float(max(np.max(np.abs(pieces.c0)), np.max(np.abs(end_c))))
        self._smallest_radius = (1.0 / self._max_abs_curvature if self._max_abs_curvature > 0.0
                                 else math.inf)
        # End poses, for the straight extensions.
        x_start, y_start, th_start = float(pieces.x0[0]), float(pieces.y0[0]), float(pieces.th0[0])
        s0, x0, y0, th0, c0, a, order = self._piece_row(len(self._piece_starts) - 1)
        x_end, y_end, th_end, _ = advance(x0, y0, th0, c0, a, order, self._length - s0)
        self._start_pose = (x_start, y_start, th_start, math.cos(th_start), math.sin(th_start))
        self._end_pose = (x_end, y_end, th_end, math.cos(th_end), math.sin(th_end))
        self._build_table()
        self._frame: LocalFrame | None = None

    def with_frame(self, frame: LocalFrame | None) -> Path:
        """A copy of the path tagged with the geodetic frame its coordinates are in.

        The geometry is shared, not copied. Readers of latitude/longitude files call it so that
        the tracker and the log evaluation convert GNSS fixes into the same frame.

        Parameters
        ----------
        frame : LocalFrame or None
            The local east-north frame of x, y (:class:`hitchtrack.geodesy.LocalFrame`), or
            ``None`` for a path in a plain metric frame.
        """
        if frame is not None and not isinstance(frame, LocalFrame):
            raise TypeError(f"frame must be a LocalFrame or None, got {type(frame).__name__}")
        tagged = copy.copy(self)
        tagged._frame = frame
        return tagged

    @property
    def frame(self) -> LocalFrame | None:
        """The geodetic frame of the coordinates, or ``None`` (see :meth:`with_frame`)."""
        return self._frame

    # ------------------------------------------------------------------------------------------
    # Construction
    # ------------------------------------------------------------------------------------------

    @classmethod
    def from_segments(
        cls,
        segments: Iterable[Straight | Arc | Clothoid],
        *,
        start: tuple[float, float] = (0.0, 0.0),
        start_heading: float = 0.0,
        max_curvature: float | None = None,
    ) -> Path:
        """Chain exact segments end to end.

        Parameters
        ----------
        segments : iterable of Straight, Arc or Clothoid
            The segments, in the direction of travel (at least one). Unnamed segments are
            called ``"S<i>"`` with i their 1-based position; names must be unique.
        start : tuple of float
            World position of the path start (x, y) [m].
        start_heading : float
            Heading of the path at its start [rad].
        max_curvature : float or None
            If given, largest allowed |curvature| [1/m]; a sharper segment raises
            :class:`PathError` naming it, its curvature, where it occurs and the limit.

        Returns
        -------
        Path
            The path; position, heading and curvature are continuous at segment boundaries
            (positions to round-off), curvature may jump there.

        Raises
        ------
        PathError
            If ``segments`` is empty, holds something other than a segment, repeats a name,
            a start value is not finite, or a segment is sharper than ``max_curvature``.
        """
        segments = list(segments)
        if not segments:
            raise PathError("from_segments needs at least one segment, got none")
        x_start = _finite("start[0]", start[0], "m")
        y_start = _finite("start[1]", start[1], "m")
        heading = _finite("start_heading", start_heading, "rad")
        limit = _check_max_curvature(max_curvature)

        spans: list[SegmentSpan] = []
        piece_start: list[np.ndarray] = []
        piece_length: list[np.ndarray] = []
        piece_c0: list[np.ndarray] = []
        piece_a: list[np.ndarray] = []
        slopes: list[tuple[float, float, float]] = []  # (c_start, c_end, slope) per segment
        seen: set[str] = set()
        s = 0.0
        for index, segment in enumerate(segments, start=1):
            if not isinstance(segment, (Straight, Arc, Clothoid)):
                raise PathError(
                    f"segment {index} must be a Straight, Arc or Clothoid, got {segment!r}"
                )
            name = segment.name if segment.name is not None else f"S{index}"
            if name in seen:
                raise PathError(f"segment {index} repeats the name {name!r}; names must be unique")
            seen.add(name)
            length = segment.length
            c_start, c_end = segment.curvature_start, segment.curvature_end
            if limit is not None:
                sharpest = max(abs(c_start), abs(c_end))
                if sharpest > limit:
                    where = s if abs(c_start) >= abs(c_end) else s + length
                    raise PathError(
                        f"segment {name!r} ({segment.kind}) has curvature {sharpest:.6g} 1/m "
                        f"at s = {where:.6g} m, sharper than max_curvature = {limit:.6g} 1/m"
                    )
            slope = (c_end - c_start) / length
            if slope == 0.0:
                count = 1
            else:
                phase = max(abs(c_start), abs(c_end)) * length + abs(slope) * length * length
                count = max(1, math.ceil(phase / MAX_PIECE_PHASE))
            fractions = np.arange(count) / count
            piece_start.append(s + length * fractions)
            piece_length.append(np.full(count, length / count))
            piece_c0.append(c_start + slope * length * fractions)
            piece_a.append(np.full(count, slope))
            spans.append(SegmentSpan(name, segment.kind, s, s + length))
            slopes.append((c_start, c_end, slope))
            s += length

        transitions = [
            spans[k].start
            for k in range(1, len(spans))
            if abs(slopes[k - 1][1] - slopes[k][0]) > TRANSITION_TOLERANCE
            or abs(slopes[k - 1][2] - slopes[k][2]) > TRANSITION_TOLERANCE
        ]
        pieces = PieceTable.chain(
            (x_start, y_start),
            heading,
            np.concatenate(piece_length),
            np.concatenate(piece_c0),
            np.concatenate(piece_a),
            start=np.concatenate(piece_start),
        )
        return cls(pieces, spans, transitions)

    @classmethod
    def from_points(
        cls,
        xy: ArrayLike,
        *,
        smoothing: float = 0.5,
        max_curvature: float | None = None,
        name: str | None = None,
        transition_threshold: float = 0.02,
        transition_length: float = 2.0,
        split_at_transitions: bool = False,
    ) -> Path:
        """Build a smooth path through sampled points.

        The points are fitted by a cubic smoothing spline of x(t) and y(t) over the chord
        length t, which is then reparametrised by its true arc length s and stored as a chain
        of short clothoid pieces (curvature linear in s, pieces of at most 0.05 m) matching the
        spline's heading exactly at every piece boundary; see :mod:`hitchtrack.paths.sampled`.

        Parameters
        ----------
        xy : array_like, shape (N, 2)
            Points in the direction of travel [m], N >= 2, no two consecutive ones equal.
        smoothing : float
            Smoothing length ℓ [m], >= 0. The spline minimises
            ``∑ w_i |r(t_i) − r_i|² + ℓ⁶ ∫ |r⁽³⁾(t)|² dt`` with w_i the spacing around point
            i, so that ℓ does not depend on the sampling density: the fit is a low-pass filter
            of gain 1/(1 + (ℓ·ω)⁶) on wiggles of angular wavenumber ω [rad/m]. Wiggles much
            shorter than 2π·ℓ are removed; arcs of radius R ≫ ℓ keep their curvature (the
            third-derivative penalty leaves circles and straight lines nearly untouched, also
            at the ends of the path); a curvature step (line → arc) is blurred over about
            ±2ℓ, with an overshoot of about 6 %. Noise of standard deviation σ [m] on points
            spaced by Δ [m] leaves a curvature noise of about σ·√(Δ/(5π))·ℓ^(−5/2) [1/m] rms.
            The default 0.5 m suits RTK-GPS recordings of field paths (centimetre noise,
            headland radii of 2.5 m or more: about 1.5 cm deviation in a 2.5 m turn). 0
            interpolates the points exactly (not-a-knot cubic spline), as happens whatever
            ``smoothing`` is with fewer than 5 points. The fit does not depend on the unit of
            the coordinates; ℓ is used within [0.05 × the median point spacing, the chord
            length of the points] (beyond those bounds it changes nothing the fit can show).
        max_curvature : float or None
            If given, largest allowed |curvature| [1/m] of the fitted path; a sharper fit
            raises :class:`PathError` giving the curvature, where it occurs and the limit.
        name : str or None
            Name of the single ``"sampled"`` segment; ``"S1"`` by default (see
            ``split_at_transitions``).
        transition_threshold : float
            Smallest curvature change [1/m] reported in :attr:`transitions` (see Notes), > 0.
        transition_length : float
            Length ℓ_t [m] within which a curvature change must happen to count as abrupt, > 0.
        split_at_transitions : bool
            Make the segments end at the transitions found: ``S1``, ``S2`` … (``NAME.1``,
            ``NAME.2`` … with ``name``), all of kind ``"sampled"``, so that the transitions
            are labelled ``S1→S2`` … and per-segment statistics have a row per stretch, as
            for the path the points were taken from. The path readers of
            :mod:`hitchtrack.io` do so.

        Returns
        -------
        Path
            A path with one segment of kind ``"sampled"`` (or one per stretch between
            transitions, with ``split_at_transitions``).

        Raises
        ------
        PathError
            If ``xy`` is not (N, 2), has fewer than 2 rows, a NaN or infinite value (the
            message names the row, 0-based), repeated consecutive points (naming the rows),
            zero total length, a chord length above 500 km (a unit error, usually), a
            degenerate fit (cusp, naming the abscissa), or a fitted curvature sharper than
            ``max_curvature``. No other exception escapes for numeric input.

        Notes
        -----
        Transitions are detected on the fitted heading θ(s):
        J(s) = (θ(s + ℓ_t) − 2θ(s) + θ(s − ℓ_t)) / ℓ_t is the mean curvature over the next
        ℓ_t minus the mean curvature over the previous ℓ_t, a tent of height Δ centred on a
        curvature step of height Δ. A transition is a local maximum of |J| that reaches
        ``transition_threshold`` (raised to 6 robust standard deviations of J on noisy data),
        stands at least half that above |J| one ℓ_t before and after (so gradual curvature
        ramps such as clothoids are not reported), and is more than ℓ_t from any larger one
        and from the path ends. Its position is refined to a fraction of the 0.05 m grid.
        """
        from hitchtrack.paths.sampled import fit_points

        limit = _check_max_curvature(max_curvature)
        if name is not None and (not isinstance(name, str) or not name):
            raise PathError(f"name must be a non-empty string or None, got {name!r}")
        if not isinstance(split_at_transitions, bool):
            raise PathError(f"split_at_transitions must be True or False, got "
                            f"{split_at_transitions!r}")
        fitted = fit_points(
            xy,
            smoothing=smoothing,
            transition_threshold=transition_threshold,
            transition_length=transition_length,
        )
        pieces = fitted.pieces
        if split_at_transitions and fitted.transitions:
            ends = (0.0, *fitted.transitions, fitted.length)
            spans = [SegmentSpan(f"{name}.{index}" if name else f"S{index}", "sampled",
                                 start, end)
                     for index, (start, end) in enumerate(itertools.pairwise(ends), start=1)]
        else:
            spans = [SegmentSpan(name or "S1", "sampled", 0.0, fitted.length)]
        path = cls(pieces, spans, fitted.transitions)
        path._smallest_radius = max(fitted.smallest_radius, path._smallest_radius)
        if limit is not None and path.max_abs_curvature > limit:
            curvature = np.concatenate(
                (pieces.c0, [pieces.c0[-1] + pieces.a[-1] * pieces.length[-1]])
            )
            where = np.concatenate((pieces.start, [fitted.length]))
            worst = int(np.argmax(np.abs(curvature)))
            raise PathError(
                f"the fitted path has curvature {curvature[worst]:.6g} 1/m at s = "
                f"{where[worst]:.6g} m, sharper than max_curvature = {limit:.6g} 1/m "
                "(increase smoothing or check the points there)"
            )
        return path

    # ------------------------------------------------------------------------------------------
    # Properties
    # ------------------------------------------------------------------------------------------

    @property
    def length(self) -> float:
        """Total arc length of the path [m]."""
        return self._length

    @property
    def segments(self) -> tuple[SegmentSpan, ...]:
        """The segments in order, with their names, kinds and extents [m]."""
        return self._spans

    @property
    def transitions(self) -> tuple[float, ...]:
        """Interior abscissae [m] where the curvature changes abruptly, increasing.

        For segment paths: the boundaries between adjoining segments whose curvature or
        curvature slope differ by more than :data:`TRANSITION_TOLERANCE`. For sampled paths:
        see :meth:`from_points`. The path ends (0 and length) are never listed.
        """
        return self._transitions

    @property
    def max_abs_curvature(self) -> float:
        """Largest |curvature| along the path [1/m] (the extensions, of curvature 0, aside)."""
        return self._max_abs_curvature

    @property
    def smallest_radius(self) -> float:
        """Smallest radius of curvature the path stands for [m]; ``inf`` for a straight path.

        1 / :attr:`max_abs_curvature` for a path of segments. For a path fitted to points
        (:meth:`from_points`), the fit overshoots each curvature step by about 6 % (an 8 m arc
        between two straights peaks at 1/7.58 1/m); this is the radius of the sampled curve
        without that overshoot (:func:`hitchtrack.paths.sampled.smallest_radius`): the points
        of an arc of radius R give R within 0.5 % (``tests/unit/test_path_inputs.py``).
        """
        return self._smallest_radius

    def __repr__(self) -> str:
        names = ", ".join(f"{span.name}:{span.kind}" for span in self._spans)
        return f"Path(length={self._length:.6g} m, segments=[{names}])"

    # ------------------------------------------------------------------------------------------
    # Evaluation
    # ------------------------------------------------------------------------------------------

    def _eval(self, s: float) -> tuple[float, float, float, float]:
        """Position [m], unwrapped heading [rad] and curvature [1/m] at scalar s [m]."""
        if s < 0.0:
            x, y, th, cos_th, sin_th = self._start_pose
            return x + s * cos_th, y + s * sin_th, th, 0.0
        if s > self._length:
            x, y, th, cos_th, sin_th = self._end_pose
            u = s - self._length
            return x + u * cos_th, y + u * sin_th, th, 0.0
        index = bisect_right(self._piece_starts, s) - 1
        row = self._piece_rows.get(index)
        if row is None:
            row = self._piece_row(index)
        s0, x0, y0, th0, c0, a, order = row
        return advance(x0, y0, th0, c0, a, order, s - s0)

    def _piece_row(self, index: int) -> tuple[float, float, float, float, float, float, int]:
        """Piece ``index`` as Python numbers (s0, x0, y0, θ0, c0, a, order), kept for reuse."""
        p = self._pieces
        row = (self._piece_starts[index], float(p.x0[index]), float(p.y0[index]),
               float(p.th0[index]), float(p.c0[index]), float(p.a[index]), int(p.order[index]))
        self._piece_rows[index] = row
        return row

    def _eval_many(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`_eval` on a 1-D array of abscissae [m]."""
        p = self._pieces
        index = np.clip(np.searchsorted(p.start, s, side="right") - 1, 0, p.start.size - 1)
        x, y, th, c = advance_many(
            p.x0[index], p.y0[index], p.th0[index], p.c0[index], p.a[index], p.order[index],
            s - p.start[index],
        )
        for mask, pose, offset in (
            (s < 0.0, self._start_pose, 0.0),
            (s > self._length, self._end_pose, self._length),
        ):
            if mask.any():
                x0, y0, th0, cos_th, sin_th = pose
                u = s[mask] - offset
                x[mask] = x0 + u * cos_th
                y[mask] = y0 + u * sin_th
                th[mask] = th0
                c[mask] = 0.0
        return x, y, th, c

    def position(self, s: ArrayLike, d: ArrayLike = 0.0) -> np.ndarray:
        """World position of the point at abscissa ``s`` and lateral offset ``d``.

        Parameters
        ----------
        s : float or array_like
            Abscissa(e) [m]; values outside [0, length] lie on the straight extensions.
        d : float or array_like
            Lateral offset(s) along the left normal [m], + left; broadcast against ``s``.

        Returns
        -------
        ndarray
            Shape (2,) for scalar ``s`` and ``d``, otherwise ``broadcast(s, d).shape + (2,)``
            (so (N, 2) for s of shape (N,)) [m].

        Raises
        ------
        ValueError
            If a value of ``s`` or ``d`` is NaN or infinite.
        """
        checked = _query_abscissa(s, "position")
        if np.ndim(s) == 0 and np.ndim(d) == 0:
            x, y, th, _ = self._eval(float(checked))
            offset = float(d)  # type: ignore[arg-type]
            if not math.isfinite(offset):
                raise ValueError(f"Path.position: d must be finite [m], got {offset!r}")
            return np.array((x - offset * math.sin(th), y + offset * math.cos(th)))
        s_arr, d_arr = np.broadcast_arrays(np.asarray(checked, dtype=float),
                                           np.asarray(d, dtype=float))
        if not np.all(np.isfinite(d_arr)):
            raise ValueError("Path.position: d must be finite [m]")
        xs, ys, headings, _ = self._eval_many(s_arr.ravel())
        offsets = d_arr.ravel()
        out = np.stack((xs - offsets * np.sin(headings), ys + offsets * np.cos(headings)), axis=-1)
        return out.reshape((*s_arr.shape, 2))

    def heading_at(self, s: ArrayLike) -> float | np.ndarray:
        """Heading of the tangent τ(s), wrapped to (−π, π] [rad].

        Parameters
        ----------
        s : float or array_like
            Abscissa(e) [m]; outside [0, length] the end headings are returned.

        Returns
        -------
        float or ndarray
            Float for scalar ``s``, else an array of the shape of ``s`` [rad].

        Raises
        ------
        ValueError
            If a value of ``s`` is NaN or infinite.
        """
        checked = _query_abscissa(s, "heading_at")
        if isinstance(checked, float):
            return _wrap(self._eval(checked)[2])
        s_arr = checked
        return _wrap_many(self._eval_many(s_arr.ravel())[2]).reshape(s_arr.shape)

    def curvature_at(self, s: ArrayLike) -> float | np.ndarray:
        """Signed curvature c(s) = dθ/ds [1/m], + for a left turn.

        Parameters
        ----------
        s : float or array_like
            Abscissa(e) [m]; 0 is returned outside [0, length]. At a segment boundary the
            curvature of the segment that starts there is returned.

        Returns
        -------
        float or ndarray
            Float for scalar ``s``, else an array of the shape of ``s`` [1/m].

        Raises
        ------
        ValueError
            If a value of ``s`` is NaN or infinite (rather than returning 0 for NaN).
        """
        checked = _query_abscissa(s, "curvature_at")
        if isinstance(checked, float):
            return self._eval(checked)[3]
        s_arr = checked
        return self._eval_many(s_arr.ravel())[3].reshape(s_arr.shape)

    def segment_at(self, s: float) -> str:
        """Name of the segment containing abscissa ``s`` [m].

        Segments are half-open [start, end) except the last, which includes the path end.
        Before the start the first segment's name is returned, after the end the last one's.
        ``ValueError`` for a NaN or infinite ``s``.
        """
        index = bisect_right(self._span_starts, float(_query_abscissa(s, "segment_at"))) - 1
        return self._spans[max(index, 0)].name

    def sample(self, spacing: float = 0.1) -> PathSamples:
        """Sample the path at regular abscissae from 0 to its length, both included.

        Parameters
        ----------
        spacing : float
            Largest distance between consecutive samples [m], > 0; the actual spacing is
            ``length / ceil(length / spacing)``.

        Returns
        -------
        PathSamples
            Arrays ``s``, ``x``, ``y``, ``heading`` (wrapped to (−π, π]) and ``curvature``.
        """
        spacing = _finite("spacing", spacing, "m")
        if spacing <= 0.0:
            raise PathError(f"spacing must be > 0 [m], got {spacing!r}")
        count = max(1, math.ceil(self._length / spacing - 1e-9)) + 1
        s = np.linspace(0.0, self._length, count)
        x, y, th, c = self._eval_many(s)
        return PathSamples(s=s, x=x, y=y, heading=_wrap_many(th), curvature=c)

    # ------------------------------------------------------------------------------------------
    # Projection
    # ------------------------------------------------------------------------------------------

    def _build_table(self) -> None:
        spacing = TABLE_SPACING
        if self._max_abs_curvature > 0.0:
            spacing = min(spacing, 0.25 / self._max_abs_curvature)
        count = int(min(_TABLE_MAX, max(2, math.ceil(self._length / spacing) + 1)))
        s = np.linspace(0.0, self._length, count)
        x, y, _, _ = self._eval_many(s)
        self._table_count = count
        self._table_step = self._length / (count - 1)
        p = self._pieces
        self._geometry = PathGeometry(
            pieces=np.ascontiguousarray(np.vstack((p.start, p.x0, p.y0, p.th0, p.c0, p.a,
                                                   p.order.astype(float)))),
            poses=np.array((self._start_pose, self._end_pose), dtype=float),
            table=np.ascontiguousarray(np.vstack((x, y))),
            length=self._length,
            table_step=self._table_step,
            nodes=GAUSS_NODES,
            weights=GAUSS_WEIGHTS,
        )

    @property
    def geometry(self) -> PathGeometry:
        """The path as plain arrays, for compiled code (:mod:`hitchtrack.paths.projection`)."""
        return self._geometry

    def project(
        self, xy: Sequence[float] | np.ndarray, s_hint: float | None = None, window: float = 5.0
    ) -> FrenetPoint:
        """Frenet coordinates (s, d) of the closest point of the (extended) path to ``xy``.

        Parameters
        ----------
        xy : array_like, shape (2,)
            World point (x, y) [m].
        s_hint : float or None
            Expected abscissa [m] (e.g. the previous match). When given, only abscissae in
            ``[s_hint − window, s_hint + window]`` are searched, so that a path passing close
            to itself (U-turn, neighbouring rows) never snaps to the wrong branch. ``None``
            searches the whole path, including its straight extensions.
        window : float
            Half-width of the search interval around ``s_hint`` [m], > 0.

        Returns
        -------
        FrenetPoint
            ``(s, d)`` with ``position(s, d) == xy`` to round-off whenever the closest point
            is interior to the searched interval and |d| is below the local radius of
            curvature. If the constrained minimum lies on a bound of the window, ``s`` is
            that bound and ``d`` the component of ``xy − p(s)`` along n(s).

        Raises
        ------
        ValueError
            If ``window`` is not > 0, or a coordinate of ``xy`` or ``s_hint`` is NaN,
            infinite or larger in magnitude than :data:`MAX_COORDINATE` (1e10 m).

        Notes
        -----
        The window is an interval of abscissa on the extended path: it may reach below 0 or
        beyond the length, where the straight extensions are searched (in closed form). With a
        hint, Newton iterations on f(s) = (xy − p(s))·τ(s), f'(s) = c(s)·d − 1 start from it,
        and their root is kept when a curvature bound proves it the window's unique closest
        point (:func:`hitchtrack.paths.projection.project_point`); otherwise, and on sampled
        paths, the closest entry of a precomputed table (spacing ≤ 0.05 m, and ≤ a quarter of
        the smallest radius) is found and refined the same way. All evaluations are exact; a
        global search scans the whole table. ``benchmarks/bench_paths.py`` prints the cost.
        """
        x = check_query_point(xy[0], "x")
        y = check_query_point(xy[1], "y")
        hint = None
        if s_hint is not None:
            if not window > 0.0:
                raise ValueError(f"window must be > 0 [m], got {window!r}")
            hint = check_query_point(s_hint, "s_hint")
            window = min(float(window), MAX_COORDINATE)
        s, d = project_one(self._geometry, x, y, hint, float(window))
        return FrenetPoint(s, d)

    def project_many(
        self, xy: ArrayLike, s_hint: ArrayLike | None = None, window: float = 5.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`project` of many points.

        Parameters
        ----------
        xy : array_like, shape (N, 2)
            World points [m].
        s_hint : float, array_like of shape (N,), or None
            Expected abscissa of each point [m] (a scalar applies to all), or ``None`` for a
            global search.
        window : float
            Half-width of the search interval around each hint [m], > 0.

        Returns
        -------
        s : ndarray, shape (N,)
            Abscissae of the matched points [m].
        d : ndarray, shape (N,)
            Lateral offsets along the left normal [m], + left.
        """
        points = np.asarray(xy, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"xy must have shape (N, 2), got {points.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(points) & (np.abs(points) <= MAX_COORDINATE),
                                     axis=1))
        if bad.size:
            raise ValueError(f"Path.project_many: xy row {int(bad[0])} = "
                             f"{tuple(points[bad[0]].tolist())} is not finite or exceeds "
                             f"{MAX_COORDINATE:.0e} m")
        hints = None
        if s_hint is not None:
            if not window > 0.0:
                raise ValueError(f"window must be > 0 [m], got {window!r}")
            window = min(float(window), MAX_COORDINATE)
            hints = np.broadcast_to(np.asarray(s_hint, dtype=float), (points.shape[0],))
            if not np.all(np.isfinite(hints) & (np.abs(hints) <= MAX_COORDINATE)):
                raise ValueError(f"s_hint must be finite and within ±{MAX_COORDINATE:.0e} m "
                                 "(or None)")
        out = project_points(self._geometry, points, hints, float(window))
        return out[:, 0].copy(), out[:, 1].copy()


def transition_labels(path: Path) -> list[str]:
    """Names of the path's curvature transitions, e.g. ``["L1→C1", "C1→L2", …]``."""
    return [
        f"{path.segment_at(where - 1e-6)}→{path.segment_at(where + 1e-6)}"
        for where in path.transitions
    ]
