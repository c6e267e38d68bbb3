"""Reference paths: exact segments (straight, arc, clothoid) or sampled points.

Build a :class:`Path` with :meth:`Path.from_segments` or :meth:`Path.from_points`, then query
it by arc length s [m] (``position``, ``heading_at``, ``curvature_at``, ``segment_at``) or
project world points onto it (``project``, ``project_many``) to get Frenet coordinates
(s [m], d [m], + left). See ``docs/conventions.md`` for frames and signs.

Named paths and sets: :func:`validation_path`, :func:`field_path`, :func:`training_paths`,
:func:`evaluation_paths`, and :func:`path_set` by set name (``docs/paths.md``). Guidance
lines as autosteer terminals define them: :func:`ab_line`, :func:`a_plus_line` and their
parallel :func:`rows` (:mod:`hitchtrack.paths.ablines`, ``docs/geo.md``).
"""

from hitchtrack.paths.ablines import LatLon, a_plus_line, ab_line, rows
from hitchtrack.paths.library import (
    PATH_SETS,
    evaluation_paths,
    field_path,
    path_set,
    training_paths,
    validation_path,
)
from hitchtrack.paths.path import (
    FrenetPoint,
    Path,
    PathSamples,
    SegmentSpan,
    transition_labels,
)
from hitchtrack.paths.segments import Arc, Clothoid, PathError, Segment, Straight

__all__ = [
    "PATH_SETS",
    "Arc",
    "Clothoid",
    "FrenetPoint",
    "LatLon",
    "Path",
    "PathError",
    "PathSamples",
    "Segment",
    "SegmentSpan",
    "Straight",
    "a_plus_line",
    "ab_line",
    "evaluation_paths",
    "field_path",
    "path_set",
    "rows",
    "training_paths",
    "transition_labels",
    "validation_path",
]
