"""Named reference paths of the paper's studies.

The paper prints no coordinates, only the structure of its paths; the lengths and radii below
are hitchtrack's choice (``docs/choices.md``), within the paper's constraints (radii ≥ 5 m,
every transition type present, an arc-to-arc curvature reversal).
"""

from __future__ import annotations

import math

from hitchtrack.paths.path import Path
from hitchtrack.paths.segments import Arc, Straight

__all__ = [
    "FIELD_SECTIONS",
    "FIELD_SEGMENTS",
    "TRAINING_SEGMENTS",
    "VALIDATION_SEGMENTS",
    "field_path",
    "training_paths",
    "validation_path",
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
    """The agricultural scenario path of :data:`FIELD_SEGMENTS` (147.6 m), starting heading east."""
    return Path.from_segments(FIELD_SEGMENTS, start=(0.0, 0.0), start_heading=0.0)
