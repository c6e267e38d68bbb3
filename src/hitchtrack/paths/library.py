"""Named reference paths of the paper's studies, and named sets of them.

The paper prints no coordinates, only the structure of its paths; the lengths and radii below
are hitchtrack's choice (``docs/choices.md``, ``docs/paths.md``), within the paper's
constraints (radii ≥ 5 m, every transition type present, an arc-to-arc curvature reversal).

Sets (:data:`PATH_SETS`, :func:`path_set`): ``"evaluation"`` (the 17 paths of
:func:`evaluation_paths`), ``"training"`` (the 5 tuning paths of :func:`training_paths`),
``"validation"`` and ``"field"`` (one path each).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from itertools import pairwise
from typing import TypedDict

import numpy as np

from hitchtrack.paths.path import Path
from hitchtrack.paths.segments import Arc, Clothoid, Segment, Straight

__all__ = [
    "EVALUATION_NAMES",
    "EVALUATION_SEGMENTS",
    "FIELD_SECTIONS",
    "FIELD_SEGMENTS",
    "PATH_SETS",
    "SINE_ROW",
    "TRAINING_SEGMENTS",
    "VALIDATION_SEGMENTS",
    "evaluation_paths",
    "field_path",
    "path_set",
    "sinusoidal_row",
    "training_paths",
    "validation_path",
    "with_clothoid_ramps",
]

#: The validation path L1–C1–L2–C2–C3–L3 (paper Fig. "trajries"): three straights and three
#: arcs of different curvature. Transitions, in order: L1→C1 (line to arc), C1→L2 (arc to line),
#: L2→C2 (line to arc), C2→C3 (arc to arc, curvature reversal +1/8 → −1/12 1/m), C3→L3 (arc to
#: line): the five "t.p." of the paper's Table "quantitative_comparison_expe3".
VALIDATION_SEGMENTS = (
    Straight(20.0, name="L1"),
    Arc(radius=10.0, angle=math.pi / 2, name="C1"),
    Straight(15.0, name="L2"),
    Arc(radius=8.0, angle=math.pi / 2, name="C2"),
    Arc(radius=-12.0, angle=math.pi / 2, name="C3"),
    Straight(20.0, name="L3"),
)


def validation_path() -> Path:
    """The embedded default path L1–C1–L2–C2–C3–L3 (102.1 m), starting at the origin heading east.

    Returns
    -------
    Path
        L1 20 m; C1 left, R = 10 m, 90°; L2 15 m; C2 left, R = 8 m, 90°; C3 right, R = 12 m,
        90°; L3 20 m.
    """
    return Path.from_segments(VALIDATION_SEGMENTS, start=(0.0, 0.0), start_heading=0.0)


#: Paths for tuning (the paper tunes s_h "on a separate set of trajectories that are not used
#: for the evaluation phase"): none shares a radius with the validation path, and together they
#: cover line→arc, arc→line, arc→arc reversal and same-sign curvature jumps, left and right.
TRAINING_SEGMENTS: dict[str, tuple[Straight | Arc, ...]] = {
    "T1-left-12": (
        Straight(15.0, name="L1"),
        Arc(radius=12.0, angle=math.pi / 2, name="C1"),
        Straight(15.0, name="L2"),
    ),
    "T2-right-7": (
        Straight(15.0, name="L1"),
        Arc(radius=-7.0, angle=math.radians(75.0), name="C1"),
        Straight(15.0, name="L2"),
    ),
    "T3-s-bend-9": (
        Straight(15.0, name="L1"),
        Arc(radius=9.0, angle=math.pi / 3, name="C1"),
        Arc(radius=-9.0, angle=math.pi / 3, name="C2"),
        Straight(15.0, name="L2"),
    ),
    "T4-tightening-15-6": (
        Straight(15.0, name="L1"),
        Arc(radius=15.0, angle=math.pi / 4, name="C1"),
        Arc(radius=6.0, angle=math.pi / 3, name="C2"),
        Straight(15.0, name="L2"),
    ),
    "T5-right-left-10-14": (
        Straight(15.0, name="L1"),
        Arc(radius=-10.0, angle=math.pi / 2, name="C1"),
        Straight(10.0, name="L2"),
        Arc(radius=14.0, angle=math.pi / 2, name="C2"),
        Straight(15.0, name="L3"),
    ),
}


def training_paths() -> dict[str, Path]:
    """The tuning paths of :data:`TRAINING_SEGMENTS`, each starting at the origin heading east."""
    return {
        name: Path.from_segments(segments, start=(0.0, 0.0), start_heading=0.0)
        for name, segments in TRAINING_SEGMENTS.items()
    }


#: Radius of the arcs of an obstacle deviation [m] and the sideways shift of the row [m]; the
#: heading change of each arc follows from shift = 2 R (1 − cos θ).
_DEVIATION_RADIUS = 6.0
_DEVIATION_SHIFT = 3.0
_DEVIATION_ANGLE = math.acos(1.0 - _DEVIATION_SHIFT / (2.0 * _DEVIATION_RADIUS))

#: The agricultural scenario (paper Fig. "traj_agri_scenario"): a straight row L1, a U-turn C1
#: into the next row (R = 6 m, rows 12 m apart), that row bent around an obstacle — straight
#: L2-1, deviation D1 (an S of two R = 6 m arcs shifting the row 3 m sideways, 41.4° each),
#: straight L2-2 along the obstacle, deviation D2 back onto the row line, straight L2-3 — and a
#: U-turn C2 back to the starting direction, followed by a short straight L3 into the third row.
FIELD_SEGMENTS = (
    Straight(30.0, name="L1"),
    Arc(radius=6.0, angle=math.pi, name="C1"),
    Straight(20.0, name="L2-1"),
    Arc(radius=-_DEVIATION_RADIUS, angle=_DEVIATION_ANGLE, name="D1-in"),
    Arc(radius=_DEVIATION_RADIUS, angle=_DEVIATION_ANGLE, name="D1-out"),
    Straight(10.0, name="L2-2"),
    Arc(radius=_DEVIATION_RADIUS, angle=_DEVIATION_ANGLE, name="D2-in"),
    Arc(radius=-_DEVIATION_RADIUS, angle=_DEVIATION_ANGLE, name="D2-out"),
    Straight(20.0, name="L2-3"),
    Arc(radius=-6.0, angle=math.pi, name="C2"),
    Straight(10.0, name="L3"),
)

#: Named sections of the agricultural path made of several segments (for "max during D1/D2").
FIELD_SECTIONS: dict[str, tuple[str, ...]] = {
    "D1": ("D1-in", "D1-out"),
    "D2": ("D2-in", "D2-out"),
}


def field_path() -> Path:
    """The agricultural scenario path of :data:`FIELD_SEGMENTS` (145.0 m), starting heading east."""
    return Path.from_segments(FIELD_SEGMENTS, start=(0.0, 0.0), start_heading=0.0)


# ----------------------------------------------------------------------------------------------
# Building blocks of the evaluation set
# ----------------------------------------------------------------------------------------------


def with_clothoid_ramps(
    segments: Sequence[Straight | Arc], ramp_length: float
) -> tuple[Straight | Arc | Clothoid, ...]:
    """Insert a linear curvature ramp (clothoid) at every curvature jump of a line/arc chain.

    Each ramp of length ``ramp_length`` is centred on the junction it smooths: the segments on
    either side give up ``ramp_length / 2`` of their length there (a straight gets shorter, an
    arc sweeps ``ramp_length / (2 |R|)`` less). The ramp turns by the mean of the two
    curvatures times its length, which is exactly what the removed pieces turned, so the
    smoothed chain keeps the total length and every heading change of the original; it is
    displaced sideways by centimetres near the ramps.

    Parameters
    ----------
    segments : sequence of Straight or Arc
        The chain to smooth, in the direction of travel; names are kept.
    ramp_length : float
        Length of each clothoid ramp [m], > 0.

    Returns
    -------
    tuple of Straight, Arc or Clothoid
        The smoothed chain; the ramps are named ``"K1"``, ``"K2"``, ... in order.

    Raises
    ------
    ValueError
        If ``ramp_length`` is not > 0, a segment is neither a Straight nor an Arc, or a
        segment is too short to give up its share to the ramps at its ends.
    """
    if not (isinstance(ramp_length, (int, float)) and math.isfinite(ramp_length)
            and ramp_length > 0.0):
        raise ValueError(f"ramp_length must be a finite number > 0 [m], got {ramp_length!r}")
    items = list(segments)
    for index, segment in enumerate(items, start=1):
        if not isinstance(segment, (Straight, Arc)):
            raise ValueError(f"segment {index} must be a Straight or an Arc, got {segment!r}")

    def curvature(segment: Straight | Arc) -> float:
        return 0.0 if isinstance(segment, Straight) else 1.0 / segment.radius

    jumps = [curvature(a) != curvature(b) for a, b in pairwise(items)]
    result: list[Straight | Arc | Clothoid] = []
    for index, segment in enumerate(items):
        ramp_ends = int(index > 0 and jumps[index - 1]) + int(index < len(jumps) and jumps[index])
        remaining = segment.length - 0.5 * ramp_length * ramp_ends
        if remaining <= 0.0:
            raise ValueError(
                f"segment {segment.name or index + 1!r} ({segment.length:.6g} m) is too short "
                f"for {ramp_ends} ramp half(s) of {0.5 * ramp_length:.6g} m"
            )
        if isinstance(segment, Straight):
            result.append(Straight(remaining, name=segment.name))
        else:
            result.append(Arc(radius=segment.radius, angle=remaining / abs(segment.radius),
                              name=segment.name))
        if index < len(jumps) and jumps[index]:
            ramp_number = sum(jumps[: index + 1])
            result.append(Clothoid(ramp_length, curvature(segment), curvature(items[index + 1]),
                                   name=f"K{ramp_number}"))
    return tuple(result)


def sinusoidal_row(
    amplitude: float = 1.0,
    wavelength: float = 25.0,
    cycles: int = 3,
    *,
    lead_in: float = 20.0,
    lead_out: float = 20.0,
    spacing: float = 0.1,
) -> Path:
    """A crop row that waves sinusoidally about its axis, between two straight lines.

    In the row's own frame the centre line is Y = −A·sin(2π X / λ) for 0 ≤ X ≤ cycles·λ. The
    straights are its tangents at the two end inflection points, where the curvature is 0, so
    heading and curvature are continuous along the whole path (only the curvature's slope
    changes at the two junctions) and the path reports no transition. The whole is turned so
    that it starts at the origin heading east: the row's axis then points
    atan(2π A / λ) to the left of east (14.1° for the defaults), and the first bend is a left
    one.

    Built with :meth:`Path.from_points` (``smoothing=0``, an interpolating cubic spline) on
    points spaced uniformly in arc length, not from exact segments: a sine's curvature is not
    piecewise linear in arc length, and a chain of clothoids would report a transition at
    every one of its joints. At the default spacing the fit stays within 1e-7 m of the sine,
    its curvature within 0.1 % of the exact 4π²A/λ² at the crests and below 1e-4 1/m on the
    straights.

    Parameters
    ----------
    amplitude : float
        A, the peak lateral offset from the row's axis [m], > 0.
    wavelength : float
        λ, the period along the axis [m], > 0.
    cycles : int
        Number of whole periods, >= 1.
    lead_in : float
        Length of the straight before the waves [m], > 0.
    lead_out : float
        Length of the straight after them [m], > 0.
    spacing : float
        Arc-length spacing of the fitted points [m], > 0.

    Returns
    -------
    Path
        One segment of kind ``"sampled"``, named ``"W1"``.

    Raises
    ------
    ValueError
        If a parameter is out of range.
    """
    for label, value in (("amplitude", amplitude), ("wavelength", wavelength),
                         ("lead_in", lead_in), ("lead_out", lead_out), ("spacing", spacing)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise ValueError(f"{label} must be a finite number > 0 [m], got {value!r}")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise ValueError(f"cycles must be an integer >= 1, got {cycles!r}")
    wavenumber = 2.0 * math.pi / wavelength
    tilt = math.atan(amplitude * wavenumber)  # heading of the sine at X = 0, to the right
    # Arc length of the sine along X, from a dense table (chord sums; relative error ~1e-10).
    axis = np.linspace(0.0, cycles * wavelength, 4000 * cycles + 1)
    chords = np.hypot(np.diff(axis), np.diff(amplitude * np.sin(wavenumber * axis)))
    wave_s = np.concatenate(([0.0], np.cumsum(chords)))
    wave_length = float(wave_s[-1])
    total = lead_in + wave_length + lead_out
    s = np.linspace(0.0, total, math.ceil(total / spacing) + 1) - lead_in
    big_x = np.interp(np.clip(s, 0.0, wave_length), wave_s, axis)
    big_y = -amplitude * np.sin(wavenumber * big_x)
    # Beyond the waves the row runs along the end tangents, at heading −tilt in this frame.
    outside = np.minimum(s, 0.0) + np.maximum(s - wave_length, 0.0)
    big_x = big_x + outside * math.cos(tilt)
    big_y = big_y - outside * math.sin(tilt)
    cos_t, sin_t = math.cos(tilt), math.sin(tilt)
    x = cos_t * big_x - sin_t * big_y
    y = sin_t * big_x + cos_t * big_y
    points = np.column_stack((x - x[0], y - y[0]))
    return Path.from_points(points, smoothing=0.0, name="W1")


class _SineRowParameters(TypedDict):
    amplitude: float
    wavelength: float
    cycles: int
    lead_in: float
    lead_out: float


#: Parameters of the sinusoidal crop row E15 (:func:`sinusoidal_row`): 1 m amplitude, 25 m
#: wavelength, three periods between 20 m straights; smallest radius λ²/(4π²A) = 15.8 m.
SINE_ROW: _SineRowParameters = {
    "amplitude": 1.0,
    "wavelength": 25.0,
    "cycles": 3,
    "lead_in": 20.0,
    "lead_out": 20.0,
}

#: Obstacle bypass of E13: S-arcs of this radius [m] shift the row this far sideways [m]; each
#: arc turns by acos(1 − shift / (2 R)) = 35.7°.
_BYPASS_RADIUS = 8.0
_BYPASS_SHIFT = 3.0
_BYPASS_ANGLE = math.acos(1.0 - _BYPASS_SHIFT / (2.0 * _BYPASS_RADIUS))

#: Bulb (Ω) turn of E12 between rows closer than 2R: right arc α, left arc π + 2α, right arc
#: α, all of radius R, with cos α = (spacing + 2R) / (4R) (the three centres form an isosceles
#: triangle of sides 2R, 2R and spacing + 2R).
_BULB_RADIUS = 5.0
_BULB_SPACING = 3.0
_BULB_ANGLE = math.acos((_BULB_SPACING + 2.0 * _BULB_RADIUS) / (4.0 * _BULB_RADIUS))

#: The evaluation paths built from exact segments (all but E15, see :data:`SINE_ROW`). Every
#: path starts with a straight of at least 15 m (the runs start on it) and ends with one of at
#: least 10 m (the studies measure up to the end); every radius is at least 5 m, so hypothesis
#: H5 (|c|·√(I_s² + I_y²) < 1) holds for implement lever arms up to 4.24 m = √(3² + 3²).
#: Segments are named L1, L2, ... (straights), C1, C2, ... (arcs) and K1, K2, ... (clothoid
#: ramps) in order, so a transition reads e.g. "L1→C1".
EVALUATION_SEGMENTS: dict[str, tuple[Segment, ...]] = {
    "E01-straight": (Straight(50.0, name="L1"),),
    "E02-left-10": (
        Straight(20.0, name="L1"),
        Arc(radius=10.0, angle=math.pi / 2, name="C1"),
        Straight(20.0, name="L2"),
    ),
    "E03-right-10": (
        Straight(20.0, name="L1"),
        Arc(radius=-10.0, angle=math.pi / 2, name="C1"),
        Straight(20.0, name="L2"),
    ),
    "E04-left-5": (
        Straight(20.0, name="L1"),
        Arc(radius=5.0, angle=math.pi / 2, name="C1"),
        Straight(20.0, name="L2"),
    ),
    "E05-right-20": (
        Straight(20.0, name="L1"),
        Arc(radius=-20.0, angle=math.pi / 3, name="C1"),
        Straight(20.0, name="L2"),
    ),
    "E06-s-bend-10": (
        Straight(20.0, name="L1"),
        Arc(radius=10.0, angle=math.pi / 4, name="C1"),
        Arc(radius=-10.0, angle=math.pi / 4, name="C2"),
        Straight(20.0, name="L2"),
    ),
    "E07-s-bend-6": (
        Straight(20.0, name="L1"),
        Arc(radius=6.0, angle=math.pi / 4, name="C1"),
        Arc(radius=-6.0, angle=math.pi / 4, name="C2"),
        Straight(20.0, name="L2"),
    ),
    "E08-tightening-20-7": (
        Straight(20.0, name="L1"),
        Arc(radius=20.0, angle=math.pi / 4, name="C1"),
        Arc(radius=7.0, angle=math.pi / 2, name="C2"),
        Straight(20.0, name="L2"),
    ),
    "E09-validation": VALIDATION_SEGMENTS,
    "E10-u-turn-5": (
        Straight(20.0, name="L1"),
        Arc(radius=5.0, angle=math.pi, name="C1"),
        Straight(20.0, name="L2"),
    ),
    "E11-flat-u-turn-5": (
        Straight(20.0, name="L1"),
        Arc(radius=5.0, angle=math.pi / 2, name="C1"),
        Straight(5.0, name="L2"),
        Arc(radius=5.0, angle=math.pi / 2, name="C2"),
        Straight(20.0, name="L3"),
    ),
    "E12-bulb-turn-5": (
        Straight(20.0, name="L1"),
        Arc(radius=-_BULB_RADIUS, angle=_BULB_ANGLE, name="C1"),
        Arc(radius=_BULB_RADIUS, angle=math.pi + 2.0 * _BULB_ANGLE, name="C2"),
        Arc(radius=-_BULB_RADIUS, angle=_BULB_ANGLE, name="C3"),
        Straight(20.0, name="L2"),
    ),
    "E13-obstacle-bypass-8": (
        Straight(20.0, name="L1"),
        Arc(radius=_BYPASS_RADIUS, angle=_BYPASS_ANGLE, name="C1"),
        Arc(radius=-_BYPASS_RADIUS, angle=_BYPASS_ANGLE, name="C2"),
        Straight(10.0, name="L2"),
        Arc(radius=-_BYPASS_RADIUS, angle=_BYPASS_ANGLE, name="C3"),
        Arc(radius=_BYPASS_RADIUS, angle=_BYPASS_ANGLE, name="C4"),
        Straight(20.0, name="L3"),
    ),
    "E14-boustrophedon-5": (
        Straight(40.0, name="L1"),
        Arc(radius=5.0, angle=math.pi, name="C1"),
        Straight(40.0, name="L2"),
        Arc(radius=-5.0, angle=math.pi, name="C2"),
        Straight(40.0, name="L3"),
    ),
    "E16-circle-15": (
        Straight(20.0, name="L1"),
        Arc(radius=15.0, angle=2.0 * math.pi, name="C1"),
        Straight(20.0, name="L2"),
    ),
    "E17-validation-clothoid": with_clothoid_ramps(VALIDATION_SEGMENTS, 3.0),
}

#: Name of the one evaluation path that is sampled rather than built from segments.
_SINE_ROW_NAME = "E15-sine-row"

#: The 17 evaluation paths, in order.
EVALUATION_NAMES: tuple[str, ...] = tuple(sorted((*EVALUATION_SEGMENTS, _SINE_ROW_NAME)))


def evaluation_paths() -> dict[str, Path]:
    """The 17 evaluation paths (the paper's "17 representative trajectories"), in order.

    The paper cites AgriEngineering 4(4) 75 for its evaluation set, which could not be found;
    these are hitchtrack's own, following the paper's description ("varying curvatures,
    lengths, and shapes"): E01 a straight row; E02–E05 line → arc → line, left and right,
    R = 5–20 m; E06–E07 S-bends (arc → arc reversal); E08 a tightening turn (same-sign
    curvature jump); E09 the validation path; E10–E12 headland turns (U-turn, U-turn with a
    straight middle, bulb turn); E13 an obstacle bypass; E14 three rows with two headland
    turns; E15 a sinusoidal row (:func:`sinusoidal_row`, the only sampled path); E16 a full
    circle; E17 the validation path with 3 m clothoid ramps (:func:`with_clothoid_ramps`).
    Table in ``docs/paths.md``. None of them is a training path (:func:`training_paths`).

    Returns
    -------
    dict of str to Path
        Keyed ``"E01-straight"`` … ``"E17-validation-clothoid"``, each starting at the
        origin heading east; segment paths from :data:`EVALUATION_SEGMENTS`.
    """
    paths = {}
    for name in EVALUATION_NAMES:
        if name == _SINE_ROW_NAME:
            paths[name] = sinusoidal_row(**SINE_ROW)
        else:
            paths[name] = Path.from_segments(EVALUATION_SEGMENTS[name], start=(0.0, 0.0),
                                             start_heading=0.0)
    return paths


#: Named path sets: each entry builds a fresh dict of paths keyed by path name.
PATH_SETS: dict[str, Callable[[], dict[str, Path]]] = {
    "evaluation": evaluation_paths,
    "training": training_paths,
    "validation": lambda: {"validation": validation_path()},
    "field": lambda: {"field": field_path()},
}


def path_set(name: str) -> dict[str, Path]:
    """The paths of the set called ``name``.

    Parameters
    ----------
    name : str
        One of :data:`PATH_SETS`: ``"evaluation"`` (17 paths), ``"training"`` (5),
        ``"validation"`` or ``"field"`` (1 each).

    Returns
    -------
    dict of str to Path
        The paths keyed by name, in the set's order.

    Raises
    ------
    ValueError
        If ``name`` is not a known set; the message lists the choices.
    """
    try:
        build = PATH_SETS[name]
    except (KeyError, TypeError):
        choices = ", ".join(repr(choice) for choice in PATH_SETS)
        raise ValueError(f"unknown path set {name!r}; choose one of {choices}") from None
    return build()
