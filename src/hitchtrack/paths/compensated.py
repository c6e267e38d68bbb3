"""The robot's own reference: where the rear-axle centre must be to hold the implement on the path.

For a rigid implement I = (I_s, I_y) in the robot frame, no slip, and the implement exactly on
the path at abscissa σ with tangent angle φ(σ), the robot heading θ(σ) obeys
(``docs/preview.md`` derives it)

    dθ/dσ = sin(φ − θ) / I_s,

independent of I_y. Written for ε = θ − φ it is a first-order relaxation,
dε/dσ = −sin ε / I_s − κ(σ), with relaxation length |I_s|: stable integrated forward along
the path for a front implement (I_s > 0) and backward for a rear one (I_s < 0). Given ε(σ),
the rear-axle centre sits at O(σ) = P(σ) − R(θ)·(I_s, I_y), advances by
ds_O/dσ = cos ε + I_y dθ/dσ per metre of implement progress, and follows the curvature
κ_O = (dθ/dσ) / (ds_O/dσ). On an arc of radius R (left turn) the steady state is
sin ε = −I_s / R and O runs on an arc of radius R_O with (R_O − I_y)² + I_s² = R².

At I_s = 0 the relation degenerates to the quasi-static limit ε = 0, dθ/dσ = κ: the robot path
is the path offset by −I_y (curvature jumps and all). The integration is implicit Euler in the
stable direction, which is exact in that limit and never oscillates for |I_s| below the step.

:func:`robot_reference` tabulates ε, κ_O, dκ_O/ds_O and ds_O/dσ on a regular grid of σ; the
preview controller (:class:`hitchtrack.controllers.Preview`) reads them at the implement's
matched abscissa, and :func:`hitchtrack.experiments.feasibility.check_path` reads where the
robot cannot follow them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hitchtrack.laws._numeric import kernel
from hitchtrack.models.frames import body_point
from hitchtrack.paths.path import Path
from hitchtrack.paths.segments import PathError

__all__ = ["REFERENCE_CHANNELS", "RobotReference", "reference_at", "robot_reference"]

#: Grid spacing of the tabulated reference [m].
DEFAULT_SPACING = 0.05
#: Length of straight extension integrated beyond each end, in relaxation lengths |I_s|
#: (at least 1 m): the relaxation has decayed to e^−6 of any start error there.
END_MARGIN_RELAXATIONS = 6.0
#: Largest |ε| the integration may reach [rad]: beyond it the implement cannot be held on the
#: path (it would have to move sideways); the stretch is reported infeasible.
MAX_HEADING_OFFSET = 1.4
#: Smallest robot progress per metre of implement progress, ds_O/dσ, for a feasible stretch
#: (below it the robot would have to pivot or reverse).
MIN_PROGRESS_RATIO = 0.05
#: Channels of :attr:`RobotReference.table`, in order.
REFERENCE_CHANNELS = ("heading_offset", "robot_curvature", "robot_curvature_slope",
                      "progress_ratio")


@dataclass(frozen=True)
class RobotReference:
    """The compensated robot reference of one path and implement, tabulated along σ.

    Attributes
    ----------
    implement_forward, implement_left : float
        I_s and I_y [m].
    start : float
        σ of the first grid point [m] (< 0: the grid covers the straight extensions).
    spacing : float
        Grid step in σ [m].
    sigma : ndarray, shape (N,)
        Implement abscissae of the grid [m].
    table : ndarray, shape (N, 4)
        Per grid point, the :data:`REFERENCE_CHANNELS`: ε = θ − φ [rad], robot curvature κ_O
        [1/m], its slope along the robot's path dκ_O/ds_O [1/m²], and ds_O/dσ [−].
    robot_x, robot_y, robot_heading : ndarray, shape (N,)
        Where the rear-axle centre must be [m] and its heading [rad] (unwrapped).
    robot_s : ndarray, shape (N,)
        Arc length along the robot's path from the first grid point [m].
    feasible : ndarray of bool, shape (N,)
        False where ε left ±:data:`MAX_HEADING_OFFSET` or ds_O/dσ fell below
        :data:`MIN_PROGRESS_RATIO` (the implement cannot be held on the path there).
    """

    implement_forward: float
    implement_left: float
    start: float
    spacing: float
    sigma: np.ndarray
    table: np.ndarray
    robot_x: np.ndarray
    robot_y: np.ndarray
    robot_heading: np.ndarray
    robot_s: np.ndarray
    feasible: np.ndarray

    def at(self, sigma: float) -> tuple[float, float, float, float]:
        """The four channels at implement abscissa ``sigma`` [m], linearly interpolated."""
        return reference_at(self.table, self.start, self.spacing, float(sigma))


def _relax(previous: float, turn: float, step: float, relaxation: float) -> float:
    """One step of dε/dσ = −sin ε / I_s − κ in the stable direction.

    ``turn`` is the path's heading change φ_b − φ_a over the step (the exact integral of κ, so
    a curvature jump inside the step costs no accuracy), ``step`` the step length h > 0 and
    ``relaxation`` = |I_s| [m]: ε_b = ε_a − turn − (h/|I_s|) ∫ sin ε, the integral by the
    trapezoidal rule (second order, A-stable) when h ≤ |I_s|/2, by implicit Euler (L-stable,
    exact in the quasi-static limit) otherwise; solved by Newton from ε_a.
    """
    ratio = step / relaxation
    weight = 0.5 if ratio <= 0.5 else 1.0
    explicit = previous - turn - (1.0 - weight) * ratio * math.sin(previous)
    value = previous
    for _ in range(30):
        residual = value - explicit + weight * ratio * math.sin(value)
        slope = 1.0 + weight * ratio * math.cos(value)
        if slope < 1e-6:
            slope = 1e-6
        change = residual / slope
        value -= change
        if value > MAX_HEADING_OFFSET:
            value = MAX_HEADING_OFFSET
        elif value < -MAX_HEADING_OFFSET:
            value = -MAX_HEADING_OFFSET
        if abs(change) < 1e-13:
            break
    return value


def robot_reference(path: Path, implement_forward: float, implement_left: float, *,
                    spacing: float = DEFAULT_SPACING) -> RobotReference:
    """Integrate the compensated robot reference of ``path`` for implement (I_s, I_y).

    Parameters
    ----------
    path : Path
        The implement's reference path.
    implement_forward : float
        I_s [m], + forward of the rear-axle centre.
    implement_left : float
        I_y [m], + left.
    spacing : float
        Grid step in σ [m], in (0, 1].

    Returns
    -------
    RobotReference
        The tables on σ ∈ [−m, length + m], m = max(1, 6 |I_s|) m.

    Raises
    ------
    ValueError
        For non-finite implement coordinates or a spacing outside (0, 1] m.
    PathError
        If the grid would exceed 10⁷ points.

    Examples
    --------
    On an arc of radius 10 m, a front-left implement (2, 0.5) puts the robot on an arc of
    radius 0.5 + √(10² − 2²):

    >>> from hitchtrack.paths import Path, Straight, Arc
    >>> path = Path.from_segments([Straight(20.0), Arc(10.0, math.pi)])
    >>> ref = robot_reference(path, 2.0, 0.5)
    >>> round(float(1.0 / ref.at(50.0)[1]), 3), round(0.5 + math.sqrt(10.0**2 - 2.0**2), 3)
    (10.298, 10.298)
    """
    i_s = float(implement_forward)
    i_y = float(implement_left)
    if not (math.isfinite(i_s) and math.isfinite(i_y)):
        raise ValueError(f"implement coordinates must be finite, got ({i_s!r}, {i_y!r}) m")
    if not (isinstance(spacing, (int, float)) and 0.0 < spacing <= 1.0):
        raise ValueError(f"spacing must be in (0, 1] m, got {spacing!r}")
    margin = max(1.0, END_MARGIN_RELAXATIONS * abs(i_s))
    count = math.ceil((path.length + 2.0 * margin) / spacing) + 1
    if count > 10_000_000:
        raise PathError(f"the robot reference would need {count} grid points; use a larger "
                        "spacing")
    sigma = -margin + spacing * np.arange(count)
    curvature = np.asarray(path.curvature_at(sigma), dtype=float)
    tangent = np.unwrap(np.asarray(path.heading_at(sigma), dtype=float))
    offset = np.zeros(count)
    if i_s != 0.0:
        relaxation = abs(i_s)
        order = range(1, count) if i_s > 0.0 else range(count - 2, -1, -1)
        previous = 0.0
        previous_k = 0 if i_s > 0.0 else count - 1
        for k in order:
            previous = _relax(previous, float(tangent[k] - tangent[previous_k]), spacing,
                              relaxation)
            offset[k] = previous
            previous_k = k
        heading_rate = -np.sin(offset) / i_s
        # dε/dσ = dθ/dσ − κ, and the derivatives of dθ/dσ = −sin ε / I_s that follow.
        offset_rate = heading_rate - curvature
        heading_rate_slope = -np.cos(offset) * offset_rate / i_s
    else:
        heading_rate = curvature.copy()
        offset_rate = np.zeros(count)
        heading_rate_slope = np.gradient(curvature, spacing)
    progress = np.cos(offset) + i_y * heading_rate
    progress_slope = -np.sin(offset) * offset_rate + i_y * heading_rate_slope
    feasible = (np.abs(offset) < MAX_HEADING_OFFSET) & (progress >= MIN_PROGRESS_RATIO)
    safe_progress = np.where(progress >= MIN_PROGRESS_RATIO, progress, MIN_PROGRESS_RATIO)
    robot_curvature = heading_rate / safe_progress
    heading = tangent + offset
    implement_xy = path.position(sigma)
    robot_x, robot_y = body_point(implement_xy[:, 0], implement_xy[:, 1], np.cos(heading),
                                  np.sin(heading), -i_s, -i_y)
    # ds_O = cos ε dσ + I_y dθ: the I_y part integrated exactly (dθ has the path's jumps).
    robot_s = np.concatenate(([0.0], np.cumsum(0.5 * (np.cos(offset[1:]) + np.cos(offset[:-1]))
                                                * spacing + i_y * np.diff(heading))))
    # dκ_O/ds_O = (dκ_O/dσ) / (ds_O/dσ), with κ_O = (dθ/dσ) / (ds_O/dσ).
    slope = ((heading_rate_slope * safe_progress - heading_rate * progress_slope)
             / safe_progress**3)
    table = np.column_stack((offset, robot_curvature, slope, progress))
    return RobotReference(i_s, i_y, float(sigma[0]), float(spacing), sigma, table,
                          np.asarray(robot_x), np.asarray(robot_y), heading, robot_s, feasible)


@kernel
def reference_at(table: np.ndarray, start: float, spacing: float, sigma: float
                 ) -> tuple[float, float, float, float]:
    """The reference channels at ``sigma`` [m], linear between grid points, held beyond.

    Parameters
    ----------
    table : ndarray, shape (N, 4)
        :attr:`RobotReference.table`.
    start, spacing : float
        σ of row 0 and the grid step [m].
    sigma : float
        Implement abscissa [m].
    """
    count = table.shape[0]
    position = (sigma - start) / spacing
    if not position > 0.0:  # also NaN
        return table[0, 0], table[0, 1], table[0, 2], table[0, 3]
    if position >= count - 1:
        last = count - 1
        return table[last, 0], table[last, 1], table[last, 2], table[last, 3]
    index = int(position)
    weight = position - index
    keep = 1.0 - weight
    return (keep * table[index, 0] + weight * table[index + 1, 0],
            keep * table[index, 1] + weight * table[index + 1, 1],
            keep * table[index, 2] + weight * table[index + 1, 2],
            keep * table[index, 3] + weight * table[index + 1, 3])
