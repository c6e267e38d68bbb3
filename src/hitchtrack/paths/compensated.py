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

With a rear sideslip β_R the robot moves along its course θ + β_R and the relation becomes
dθ/dσ = −sin(ε + β_R) / (I_s cos β_R + I_y sin β_R); given the sideslip the robot will have
on its reference (a quasi-steady model, β ∝ v², ``sideslip_gains``), the table also holds how
every channel changes per (m/s)² of speed squared (``docs/preview.md`` §2b).

:func:`robot_reference` tabulates ε, κ_O, dκ_O/ds_O, ds_O/dσ, β_R, β_F on a regular grid of σ; the
preview controller (:class:`hitchtrack.controllers.Preview`) reads them at the implement's
matched abscissa, and :func:`hitchtrack.experiments.analyses.feasibility.check_path` reads where the
robot cannot follow them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._compiled import compiled
from hitchtrack.laws._numeric import kernel
from hitchtrack.models.frames import body_point
from hitchtrack.paths.path import Path
from hitchtrack.paths.segments import PathError

__all__ = ["CHANNEL_COUNT", "REFERENCE_CHANNELS", "RobotReference", "reference_at",
           "robot_reference"]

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
#: Speed at which the sideslip part of the reference is integrated [m/s]; the table stores
#: its change per (m/s)² of speed squared (the sideslip grows with v², ``docs/preview.md``).
DESIGN_SPEED = 1.0
#: Largest |dκ_O/ds_O| the sideslip prediction uses [1/m²]: where the reference curvature
#: jumps (I_s = 0) no robot follows it, and the yaw acceleration is bounded by the steering
#: rate (0.12 1/m² for the ALPO at 1 m/s).
MAX_SLIP_CURVATURE_SLOPE = 0.5
#: Fixed-point passes between the reference and the sideslip it causes.
SLIP_ITERATIONS = 3
#: Channels of :attr:`RobotReference.table` at zero speed; the table holds them, then their
#: change per (m/s)² (:func:`reference_at` combines the two).
REFERENCE_CHANNELS = ("heading_offset", "robot_curvature", "robot_curvature_slope",
                      "progress_ratio", "sideslip_rear", "sideslip_front")
#: Number of channels.
CHANNEL_COUNT = len(REFERENCE_CHANNELS)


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
    table : ndarray, shape (N, 12)
        Per grid point, the :data:`REFERENCE_CHANNELS` without sideslip (columns 0–5): ε = θ − φ
        [rad], robot curvature κ_O [1/m], its slope along the robot's path dκ_O/ds_O [1/m²],
        ds_O/dσ [−], and the predicted sideslip β_R, β_F [rad] (0 here); then (columns 6–11)
        the change of each per (m/s)² of speed squared with the sideslip predicted by
        ``sideslip_gains`` (zero without). :func:`reference_at` reads the channels at a speed.
    robot_x, robot_y, robot_heading : ndarray, shape (N,)
        Where the rear-axle centre must be [m] and its heading [rad] (unwrapped), without
        sideslip.
    robot_s : ndarray, shape (N,)
        Arc length along the robot's path from the first grid point [m], without sideslip.
    feasible : ndarray of bool, shape (N,)
        False where ε left ±:data:`MAX_HEADING_OFFSET` or ds_O/dσ fell below
        :data:`MIN_PROGRESS_RATIO` (the implement cannot be held on the path there).
    sideslip_gains : tuple of float or None
        The quasi-steady sideslip model the table's speed part was integrated with
        (:func:`hitchtrack.models.dynamic.quasi_steady_sideslip_gains`).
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
    sideslip_gains: tuple[float, ...] | None = None

    def at(self, sigma: float, speed: float = 0.0
           ) -> tuple[float, float, float, float, float, float]:
        """The six channels at implement abscissa ``sigma`` [m] and ``speed`` [m/s]."""
        return reference_at(self.table, self.start, self.spacing, float(sigma),
                            float(speed) ** 2)

    def channels(self, speed: float = 0.0) -> np.ndarray:
        """The (N, 6) channels on the grid at ``speed`` [m/s]."""
        return self.table[:, :CHANNEL_COUNT] + float(speed) ** 2 * self.table[:, CHANNEL_COUNT:]


@kernel
def _relax(previous: float, turn: float, step: float, ratio_previous: float,
           ratio_next: float, slip_previous: float, slip_next: float) -> float:
    """One step of dε/dσ = −sin(ε + β) / Λ − κ in the stable direction.

    ``turn`` is the path's heading change φ_b − φ_a over the step (the exact integral of κ, so
    a curvature jump inside the step costs no accuracy), ``step`` the step length h > 0,
    ``ratio_*`` = h/|Λ| at both ends (Λ = I_s cos β + I_y sin β, the relaxation length) and
    ``slip_*`` = β_R there: ε_b = ε_a − turn − ∫ sin(ε + β)/|Λ|, the integral by the
    trapezoidal rule (second order, A-stable) when h ≤ |I_s|/2, by implicit Euler (L-stable,
    exact in the quasi-static limit) otherwise; solved by Newton from ε_a.
    """
    weight = 0.5 if ratio_next <= 0.5 else 1.0
    explicit = previous - turn - (1.0 - weight) * ratio_previous * math.sin(
        previous + slip_previous)
    value = previous
    for _ in range(30):
        residual = value - explicit + weight * ratio_next * math.sin(value + slip_next)
        slope = 1.0 + weight * ratio_next * math.cos(value + slip_next)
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


@kernel
def _relax_along(tangent: np.ndarray, ratio: np.ndarray, slip: np.ndarray, spacing: float,
                 forward: bool, offset: np.ndarray) -> None:
    """ε on the whole grid by :func:`_relax`, from its first point (forward) or its last.

    ``offset`` [rad] is filled in place; ε starts at −β_R where the relaxation starts.
    """
    count = tangent.shape[0]
    first = 0 if forward else count - 1
    direction = 1 if forward else -1
    previous = -slip[first]
    offset[first] = previous
    previous_k = first
    for step in range(1, count):
        k = first + direction * step
        previous = _relax(previous, tangent[k] - tangent[previous_k], spacing,
                          ratio[previous_k], ratio[k], slip[previous_k], slip[k])
        offset[k] = previous
        previous_k = k


#: :func:`_relax_along`, compiled on first use.
_compiled_relax_along: Any = None


def _relaxed_offset(tangent: np.ndarray, ratio: np.ndarray, slip: np.ndarray, spacing: float,
                    forward: bool) -> np.ndarray:
    """:func:`_relax_along` compiled: ε [rad] on the grid."""
    global _compiled_relax_along
    if _compiled_relax_along is None:
        _compiled_relax_along = compiled(_relax_along)
    offset = np.empty(tangent.shape[0])
    _compiled_relax_along(np.ascontiguousarray(tangent, dtype=float),
                          np.ascontiguousarray(ratio, dtype=float),
                          np.ascontiguousarray(slip, dtype=float), float(spacing),
                          bool(forward), offset)
    return offset


@dataclass(frozen=True)
class _Channels:
    """The reference's channels on the grid for one sideslip profile (internal)."""

    offset: np.ndarray
    heading_rate: np.ndarray
    curvature: np.ndarray
    curvature_slope: np.ndarray
    progress: np.ndarray


def _integrate(tangent: np.ndarray, curvature: np.ndarray, i_s: float, i_y: float,
               spacing: float, slip: np.ndarray) -> _Channels:
    """ε(σ) and what follows from it, for the rear sideslip profile β_R(σ) on the grid."""
    count = tangent.shape[0]
    offset = np.empty(count)
    slip_rate = np.gradient(slip, spacing) if count > 1 else np.zeros(count)
    if i_s != 0.0:
        # Λ = I_s cos β + I_y sin β, kept at ≥ |I_s|/2 in magnitude (only a sideslip of the
        # order of I_s/I_y could shrink it further).
        lever = i_s * np.cos(slip) + i_y * np.sin(slip)
        lever = np.where(lever * i_s > 0.25 * i_s * i_s, lever, 0.5 * i_s)
        ratio = spacing / np.abs(lever)
        offset = _relaxed_offset(tangent, ratio, slip, spacing, i_s > 0.0)
        course = offset + slip
        heading_rate = -np.sin(course) / lever
        # dε/dσ = dθ/dσ − κ, and the derivative of dθ/dσ = −sin(ε + β)/Λ that follows.
        offset_rate = heading_rate - curvature
        lever_rate = (-i_s * np.sin(slip) + i_y * np.cos(slip)) * slip_rate
        heading_rate_slope = (-np.cos(course) * (offset_rate + slip_rate) / lever
                              + np.sin(course) * lever_rate / lever**2)
    else:
        # The quasi-static limit: the course holds the path tangent, ε = −β_R.
        offset[:] = -slip
        offset_rate = -slip_rate
        heading_rate = curvature + offset_rate
        heading_rate_slope = np.gradient(heading_rate, spacing) if count > 1 else np.zeros(count)
    course = offset + slip
    # ds_O/dσ = (1 + θ_σ (I_s sin ε + I_y cos ε)) / cos(ε + β) (docs/preview.md).
    arm = i_s * np.sin(offset) + i_y * np.cos(offset)
    arm_rate = (i_s * np.cos(offset) - i_y * np.sin(offset)) * offset_rate
    numerator = 1.0 + heading_rate * arm
    numerator_rate = heading_rate_slope * arm + heading_rate * arm_rate
    denominator = np.cos(course)
    denominator_rate = -np.sin(course) * (offset_rate + slip_rate)
    progress = numerator / denominator
    progress_slope = (numerator_rate * denominator - numerator * denominator_rate) \
        / denominator**2
    safe_progress = np.where(progress >= MIN_PROGRESS_RATIO, progress, MIN_PROGRESS_RATIO)
    robot_curvature = heading_rate / safe_progress
    # dκ_O/ds_O = (dκ_O/dσ) / (ds_O/dσ), with κ_O = (dθ/dσ) / (ds_O/dσ).
    slope = ((heading_rate_slope * safe_progress - heading_rate * progress_slope)
             / safe_progress**3)
    return _Channels(offset, heading_rate, robot_curvature, slope, progress)


def _sideslip(gains: tuple[float, ...], speed: float, channels: _Channels
              ) -> tuple[np.ndarray, np.ndarray]:
    """β_R, β_F [rad] the quasi-steady model predicts on the reference at ``speed`` [m/s]."""
    slope = np.clip(channels.curvature_slope, -MAX_SLIP_CURVATURE_SLOPE,
                    MAX_SLIP_CURVATURE_SLOPE)
    square = speed * speed
    rear = square * (gains[0] * channels.curvature + gains[1] * slope)
    front = square * (gains[2] * channels.curvature + gains[3] * slope)
    return rear, front


def robot_reference(path: Path, implement_forward: float, implement_left: float, *,
                    spacing: float = DEFAULT_SPACING,
                    sideslip_gains: tuple[float, float, float, float] | None = None
                    ) -> RobotReference:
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
    sideslip_gains : tuple of float, optional
        (g_Rκ [rad s²/m], g_Rκ' [rad s²], g_Fκ, g_Fκ'): the sideslip the robot will have on its
        reference, β = v² (g_κ κ_O + g_κ' dκ_O/ds_O) per axle
        (:func:`hitchtrack.models.dynamic.quasi_steady_sideslip_gains`). With them the table's
        speed part holds how the reference changes with v² when the robot's course, not its
        heading, must keep the implement on the path; without, that part is zero.

    Returns
    -------
    RobotReference
        The tables on σ ∈ [−m, length + m], m = max(1, 6 |I_s|) m.

    Raises
    ------
    ValueError
        For non-finite implement coordinates or gains, or a spacing outside (0, 1] m.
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
    gains: tuple[float, ...] | None = None
    if sideslip_gains is not None:
        gains = tuple(float(value) for value in sideslip_gains)
        if len(gains) != 4 or not all(math.isfinite(value) for value in gains):
            raise ValueError(f"sideslip_gains must be four finite numbers, got "
                             f"{sideslip_gains!r}")
    margin = max(1.0, END_MARGIN_RELAXATIONS * abs(i_s))
    count = math.ceil((path.length + 2.0 * margin) / spacing) + 1
    if count > 10_000_000:
        raise PathError(f"the robot reference would need {count} grid points; use a larger "
                        "spacing")
    sigma = -margin + spacing * np.arange(count)
    curvature = np.asarray(path.curvature_at(sigma), dtype=float)
    tangent = np.unwrap(np.asarray(path.heading_at(sigma), dtype=float))
    zero = np.zeros(count)
    base = _integrate(tangent, curvature, i_s, i_y, spacing, zero)
    table = np.zeros((count, 2 * CHANNEL_COUNT))
    table[:, :4] = np.column_stack((base.offset, base.curvature, base.curvature_slope,
                                    base.progress))
    if gains is not None and any(gains):
        slipped = base
        for _ in range(SLIP_ITERATIONS):
            rear, front = _sideslip(gains, DESIGN_SPEED, slipped)
            slipped = _integrate(tangent, curvature, i_s, i_y, spacing, rear)
        rear, front = _sideslip(gains, DESIGN_SPEED, slipped)
        square = DESIGN_SPEED * DESIGN_SPEED
        table[:, 6:] = np.column_stack((
            slipped.offset - base.offset, slipped.curvature - base.curvature,
            slipped.curvature_slope - base.curvature_slope, slipped.progress - base.progress,
            rear, front)) / square
    feasible = (np.abs(base.offset) < MAX_HEADING_OFFSET) & (base.progress >= MIN_PROGRESS_RATIO)
    heading = tangent + base.offset
    implement_xy = path.position(sigma)
    robot_x, robot_y = body_point(implement_xy[:, 0], implement_xy[:, 1], np.cos(heading),
                                  np.sin(heading), -i_s, -i_y)
    # ds_O = cos ε dσ + I_y dθ: the I_y part integrated exactly (dθ has the path's jumps).
    robot_s = np.concatenate(([0.0], np.cumsum(
        0.5 * (np.cos(base.offset[1:]) + np.cos(base.offset[:-1])) * spacing
        + i_y * np.diff(heading))))
    return RobotReference(i_s, i_y, float(sigma[0]), float(spacing), sigma, table,
                          np.asarray(robot_x), np.asarray(robot_y), heading, robot_s, feasible,
                          gains)


@kernel
def reference_at(table: np.ndarray, start: float, spacing: float, sigma: float,
                 speed_squared: float) -> tuple[float, float, float, float, float, float]:
    """The six reference channels at ``sigma`` [m] and v² [m²/s²], linear in σ, held beyond.

    Parameters
    ----------
    table : ndarray, shape (N, 12)
        :attr:`RobotReference.table`: the channels at zero speed, then their change per v².
    start, spacing : float
        σ of row 0 and the grid step [m].
    sigma : float
        Implement abscissa [m].
    speed_squared : float
        v² [m²/s²].

    Returns
    -------
    tuple of float
        ε_ref [rad], κ_O [1/m], dκ_O/ds_O [1/m²], ds_O/dσ [−], β_R, β_F [rad].
    """
    count = table.shape[0]
    position = (sigma - start) / spacing
    if not position > 0.0:  # also NaN
        index = 0
        weight = 0.0
    elif position >= count - 1:
        index = count - 1
        weight = 0.0
    else:
        index = int(position)
        weight = position - index
    upper = index + 1 if index + 1 < count else index
    keep = 1.0 - weight
    w = speed_squared
    row = table[index]
    nxt = table[upper]
    return (keep * (row[0] + w * row[6]) + weight * (nxt[0] + w * nxt[6]),
            keep * (row[1] + w * row[7]) + weight * (nxt[1] + w * nxt[7]),
            keep * (row[2] + w * row[8]) + weight * (nxt[2] + w * nxt[8]),
            keep * (row[3] + w * row[9]) + weight * (nxt[3] + w * nxt[9]),
            keep * (row[4] + w * row[10]) + weight * (nxt[4] + w * nxt[10]),
            keep * (row[5] + w * row[11]) + weight * (nxt[5] + w * nxt[11]))
