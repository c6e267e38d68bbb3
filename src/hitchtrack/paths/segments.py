"""Segment specifications (straight line, circular arc, clothoid) and their exact geometry.

A segment is a frozen description of a piece of path in its own frame: it knows its length
[m] and its curvature profile c(u) [1/m] as a function of the arc length u from its start. The
curvature of every segment kind is affine in u, c(u) = c0 + a·u, so the heading is quadratic,
θ(u) = θ0 + c0·u + a·u²/2, and the position is the integral of exp(iθ):

* straight and arc (a = 0): closed form, written with the chord (numerically stable for any
  curvature, including tiny ones);
* clothoid (a ≠ 0): Gauss–Legendre quadrature of exp(iθ(u)) on sub-pieces short enough that
  the phase varies by at most :data:`MAX_PIECE_PHASE` rad along each, which makes the rule
  accurate to round-off (about 1e-15 relative).

The evaluation kernels below work on "pieces" (a start pose plus c0, a, a length and a
quadrature order); :class:`hitchtrack.paths.Path` chains them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import poly_sin, poly_sincos
from hitchtrack.laws._numeric import kernel

__all__ = ["Arc", "Clothoid", "PathError", "Segment", "Straight"]


class PathError(ValueError):
    """A path or segment could not be built from the given data; the message says why."""


def _require_finite(owner: str, name: str, value: object, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise PathError(f"{owner}.{name} must be a number [{unit}], got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise PathError(f"{owner}.{name} must be finite [{unit}], got {value!r}")
    return value


def _require_positive(owner: str, name: str, value: object, unit: str) -> float:
    value = _require_finite(owner, name, value, unit)
    if value <= 0.0:
        raise PathError(f"{owner}.{name} must be > 0 [{unit}], got {value!r}")
    return value


def _require_name(owner: str, name: object) -> None:
    if name is not None and (not isinstance(name, str) or not name):
        raise PathError(f"{owner}.name must be a non-empty string or None, got {name!r}")


@dataclass(frozen=True)
class Straight:
    """A straight line segment.

    Parameters
    ----------
    length : float
        Length of the segment [m], > 0.
    name : str or None
        Name reported by :meth:`Path.segment_at`; ``None`` lets the path name it ``"S<i>"``.
    """

    length: float
    name: str | None = None

    def __post_init__(self) -> None:
        length = _require_positive("Straight", "length", self.length, "m")
        object.__setattr__(self, "length", length)
        _require_name("Straight", self.name)

    @property
    def kind(self) -> str:
        """Segment kind, ``"straight"``."""
        return "straight"

    @property
    def curvature_start(self) -> float:
        """Curvature at the start of the segment [1/m] (0)."""
        return 0.0

    @property
    def curvature_end(self) -> float:
        """Curvature at the end of the segment [1/m] (0)."""
        return 0.0


@dataclass(frozen=True)
class Arc:
    """A circular arc.

    Parameters
    ----------
    radius : float
        Signed radius [m], nonzero: > 0 turns left (curvature +1/radius), < 0 turns right.
    angle : float
        Swept angle [rad], > 0 (may exceed 2π).
    name : str or None
        Name reported by :meth:`Path.segment_at`; ``None`` lets the path name it ``"S<i>"``.

    Notes
    -----
    The length is ``abs(radius) * angle`` [m].
    """

    radius: float
    angle: float
    name: str | None = None

    def __post_init__(self) -> None:
        radius = _require_finite("Arc", "radius", self.radius, "m")
        if radius == 0.0:
            raise PathError("Arc.radius must be nonzero [m] (> 0 turns left, < 0 right), got 0")
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "angle", _require_positive("Arc", "angle", self.angle, "rad"))
        _require_name("Arc", self.name)
        if not math.isfinite(self.length) or self.length <= 0.0:
            raise PathError(
                f"Arc length |radius|*angle = {self.length!r} m must be finite and > 0"
            )

    @property
    def kind(self) -> str:
        """Segment kind, ``"arc"``."""
        return "arc"

    @property
    def length(self) -> float:
        """Arc length ``abs(radius) * angle`` [m]."""
        return abs(self.radius) * self.angle

    @property
    def curvature(self) -> float:
        """Signed curvature 1/radius [1/m], + left."""
        return 1.0 / self.radius

    @property
    def curvature_start(self) -> float:
        """Curvature at the start of the segment [1/m]."""
        return 1.0 / self.radius

    @property
    def curvature_end(self) -> float:
        """Curvature at the end of the segment [1/m]."""
        return 1.0 / self.radius


@dataclass(frozen=True)
class Clothoid:
    """A clothoid (Euler spiral): curvature varying linearly with arc length.

    Parameters
    ----------
    length : float
        Length of the segment [m], > 0.
    curvature_start : float
        Curvature at the start [1/m], + left.
    curvature_end : float
        Curvature at the end [1/m], + left. Equal to ``curvature_start`` gives an arc (or a
        straight line when both are 0).
    name : str or None
        Name reported by :meth:`Path.segment_at`; ``None`` lets the path name it ``"S<i>"``.
    """

    length: float
    curvature_start: float
    curvature_end: float
    name: str | None = None

    def __post_init__(self) -> None:
        length = _require_positive("Clothoid", "length", self.length, "m")
        object.__setattr__(self, "length", length)
        for field_name in ("curvature_start", "curvature_end"):
            value = _require_finite("Clothoid", field_name, getattr(self, field_name), "1/m")
            object.__setattr__(self, field_name, value)
        _require_name("Clothoid", self.name)

    @property
    def kind(self) -> str:
        """Segment kind, ``"clothoid"``."""
        return "clothoid"

    @property
    def sharpness(self) -> float:
        """Rate of change of curvature along the segment [1/m²]."""
        return (self.curvature_end - self.curvature_start) / self.length


#: Any segment specification accepted by :meth:`hitchtrack.paths.Path.from_segments`.
Segment = Straight | Arc | Clothoid


# ----------------------------------------------------------------------------------------------
# Evaluation kernels on pieces (start pose, c0, a, quadrature order). Private to the package.
# ----------------------------------------------------------------------------------------------

#: Largest phase variation max|c|·h + |a|·h² [rad] allowed along one quadrature piece.
MAX_PIECE_PHASE = 1.0

#: Gauss–Legendre orders used for clothoid pieces, with the largest piece phase [rad] each one
#: integrates to round-off (checked against adaptive quadrature in the unit tests).
_GL_ORDERS = ((0.02, 4), (0.4, 6), (MAX_PIECE_PHASE, 8))


#: Clothoid points :func:`advance_many` integrates at once (bounds its memory).
_ADVANCE_BLOCK = 1 << 16


def _gauss_legendre_01(order: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    nodes, weights = np.polynomial.legendre.leggauss(order)
    return tuple(float(v) for v in 0.5 * (nodes + 1.0)), tuple(float(v) for v in 0.5 * weights)


#: Gauss–Legendre nodes and weights on [0, 1], by order.
GAUSS_01 = {order: _gauss_legendre_01(order) for _, order in _GL_ORDERS}
#: The same as arrays for compiled code: row ``order`` holds that order's nodes (weights),
#: padded with zeros.
GAUSS_NODES = np.zeros((max(GAUSS_01) + 1, max(GAUSS_01)))
GAUSS_WEIGHTS = np.zeros_like(GAUSS_NODES)
for _order, (_nodes, _weights) in GAUSS_01.items():
    GAUSS_NODES[_order, :_order] = _nodes
    GAUSS_WEIGHTS[_order, :_order] = _weights


def quadrature_order(phase: float) -> int:
    """Gauss–Legendre order for a clothoid piece whose phase varies by ``phase`` [rad]."""
    for limit, order in _GL_ORDERS:
        if phase <= limit:
            return order
    raise ValueError(f"piece phase {phase} rad exceeds {MAX_PIECE_PHASE} rad; split the piece")


def piece_phase(c0: float, a: float, length: float) -> float:
    """Phase variation max|c|·h + |a|·h² [rad] of a piece of length ``length`` [m]."""
    return max(abs(c0), abs(c0 + a * length)) * length + abs(a) * length * length


def quadrature_orders(c0: np.ndarray, a: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Vectorised :func:`quadrature_order` of :func:`piece_phase`; 0 where ``a == 0``.

    Parameters
    ----------
    c0, a, length : ndarray, shape (P,)
        Start curvature [1/m], curvature rate [1/m²] and length [m] of each piece.

    Returns
    -------
    ndarray of int64, shape (P,)
        The Gauss–Legendre order of each piece.
    """
    curved = a != 0.0
    phase = (np.maximum(np.abs(c0), np.abs(c0 + a * length)) * length
             + np.abs(a) * length * length)
    limits = np.array([limit for limit, _ in _GL_ORDERS])
    orders = np.array([order for _, order in _GL_ORDERS] + [0], dtype=np.int64)
    slot = np.searchsorted(limits, phase, side="left")
    beyond = np.flatnonzero(curved & (slot == limits.size))
    if beyond.size:
        quadrature_order(float(phase[beyond[0]]))  # raises the ValueError
    return np.where(curved, orders[slot], 0)


def advance(
    x0: float, y0: float, th0: float, c0: float, a: float, order: int, u: float
) -> tuple[float, float, float, float]:
    """Pose and curvature at arc length ``u`` [m] along a piece (scalar, allocation-free).

    Parameters
    ----------
    x0, y0 : float
        Start position of the piece [m].
    th0 : float
        Start heading of the piece [rad] (unwrapped).
    c0 : float
        Curvature at the start of the piece [1/m].
    a : float
        Rate of change of curvature [1/m²]; 0 for straights and arcs.
    order : int
        Gauss–Legendre order (ignored when ``a == 0``).
    u : float
        Arc length from the start of the piece [m].

    Returns
    -------
    x, y : float
        Position [m].
    heading : float
        Unwrapped heading [rad].
    curvature : float
        Curvature [1/m].
    """
    if a == 0.0:
        return advance_kernel(x0, y0, th0, c0, a, u, (), (), 0)
    nodes, weights = GAUSS_01[order]
    return advance_kernel(x0, y0, th0, c0, a, u, nodes, weights, order)


@kernel
def advance_kernel(x0: float, y0: float, th0: float, c0: float, a: float, u: float,
                   nodes: Any, weights: Any, count: int) -> tuple[float, float, float, float]:
    """Scalar kernel of :func:`advance`.

    The first ``count`` Gauss–Legendre ``nodes`` and ``weights`` on [0, 1] integrate a
    clothoid piece (unused when ``a == 0``).
    """
    if a == 0.0:
        half = 0.5 * c0 * u
        if -1e-4 < half < 1e-4:
            chord = u * (1.0 - half * half / 6.0)
        else:
            chord = u * poly_sin(half) / half
        sin_mid, cos_mid = poly_sincos(th0 + half)
        return x0 + chord * cos_mid, y0 + chord * sin_mid, th0 + 2.0 * half, c0
    sx = 0.0
    sy = 0.0
    half_a = 0.5 * a
    for index in range(count):
        v = u * nodes[index]
        phase = th0 + v * (c0 + half_a * v)
        sin_phase, cos_phase = poly_sincos(phase)
        sx += weights[index] * cos_phase
        sy += weights[index] * sin_phase
    return x0 + u * sx, y0 + u * sy, th0 + u * (c0 + half_a * u), c0 + a * u


def advance_many(
    x0: np.ndarray,
    y0: np.ndarray,
    th0: np.ndarray,
    c0: np.ndarray,
    a: np.ndarray,
    order: np.ndarray,
    u: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`advance`: every argument is an array of the same shape (N,)."""
    theta = th0 + u * (c0 + 0.5 * a * u)
    curvature = c0 + a * u
    half = 0.5 * c0 * u
    small = np.abs(half) < 1e-4
    safe = np.where(small, 1.0, half)
    ratio = np.where(small, 1.0 - half * half / 6.0, np.sin(safe) / safe)
    chord = u * ratio
    mid = th0 + half
    x = x0 + chord * np.cos(mid)
    y = y0 + chord * np.sin(mid)
    for value in np.unique(order[a != 0.0]):
        nodes, weights = GAUSS_01[int(value)]
        w = np.asarray(weights)
        chosen = np.flatnonzero((order == value) & (a != 0.0))
        # A block at a time: the (points × nodes) phases of 10⁶ points would take 100s of MB.
        for low in range(0, chosen.size, _ADVANCE_BLOCK):
            index = chosen[low:low + _ADVANCE_BLOCK]
            v = u[index][:, None] * np.asarray(nodes)[None, :]
            phase = th0[index][:, None] + v * (c0[index][:, None] + 0.5 * a[index][:, None] * v)
            x[index] = x0[index] + u[index] * (np.cos(phase) @ w)
            y[index] = y0[index] + u[index] * (np.sin(phase) @ w)
    return x, y, theta, curvature


@dataclass(frozen=True)
class PieceTable:
    """Chained pieces of a path, as parallel arrays of shape (P,) (internal representation).

    Attributes
    ----------
    start : ndarray
        Abscissa of the start of each piece [m]; ``start[0] == 0``, increasing.
    length : ndarray
        Length of each piece [m].
    x0, y0 : ndarray
        Start position of each piece [m].
    th0 : ndarray
        Start heading of each piece, unwrapped [rad].
    c0 : ndarray
        Curvature at the start of each piece [1/m].
    a : ndarray
        Rate of change of curvature along each piece [1/m²].
    order : ndarray
        Gauss–Legendre order of each piece (0 for closed-form pieces, ``a == 0``).
    """

    start: np.ndarray
    length: np.ndarray
    x0: np.ndarray
    y0: np.ndarray
    th0: np.ndarray
    c0: np.ndarray
    a: np.ndarray
    order: np.ndarray

    @classmethod
    def chain(
        cls,
        start_xy: tuple[float, float],
        start_heading: float,
        length: np.ndarray,
        c0: np.ndarray,
        a: np.ndarray,
        *,
        start: np.ndarray | None = None,
    ) -> PieceTable:
        """Chain pieces end to end from a start pose.

        Parameters
        ----------
        start_xy : tuple of float
            Position of the start of the first piece [m].
        start_heading : float
            Heading at the start of the first piece [rad].
        length : ndarray
            Piece lengths [m], > 0.
        c0 : ndarray
            Curvature at the start of each piece [1/m].
        a : ndarray
            Rate of change of curvature along each piece [1/m²]; each piece's phase
            (:func:`piece_phase`) must not exceed :data:`MAX_PIECE_PHASE` when ``a != 0``.
        start : ndarray or None
            Abscissae of the piece starts [m]; the cumulative sum of ``length`` by default.

        Returns
        -------
        PieceTable
            The pieces, each starting exactly where the previous one ends.
        """
        length = np.asarray(length, dtype=float)
        c0 = np.asarray(c0, dtype=float)
        a = np.asarray(a, dtype=float)
        order = quadrature_orders(c0, a, length)
        turn = length * (c0 + 0.5 * a * length)
        th0 = start_heading + np.concatenate(([0.0], np.cumsum(turn[:-1])))
        zeros = np.zeros_like(length)
        dx, dy, _, _ = advance_many(zeros, zeros, th0, c0, a, order, length)
        x0 = start_xy[0] + np.concatenate(([0.0], np.cumsum(dx[:-1])))
        y0 = start_xy[1] + np.concatenate(([0.0], np.cumsum(dy[:-1])))
        if start is None:
            start = np.concatenate(([0.0], np.cumsum(length[:-1])))
        return cls(np.asarray(start, dtype=float), length, x0, y0, th0, c0, a, order)
